"""Checks of `ControlTask` documents: goal, conditions, routines and the evaluation.

Routines are checked against the catalog of programmed routines (:mod:`rpllearn.catalog`):
their parameters and dimensions, the goal roles they need and the subtask they call. An
evaluation is checked as far as it can be without running a robot: every initial value is
one the simulator can set, every goal parameter gets values, every expression fits its
scope and unit; then the test tasks are drawn once, with the declared count and seed, so
that tasks that cannot be drawn or do not fit the field are spec errors here, not failures of
`rpllearn evaluate` later.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pint

from rpllearn import catalog
from rpllearn.errors import ExprError
from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.expr import Call, Expr, Name, parse_expr
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.sampling import Draw, DrawError, DrawKind, Target, draw_tasks
from rpllearn.spec.units import ureg

__all__ = ["BALL_FIELDS", "ROBOT_FIELDS", "check_control_task", "robot_si", "variable_role"]

#: The quantities of a `Robot` document with their dimensions.
ROBOT_FIELDS: dict[str, str] = {
    "control_cycle": "time",
    "wheel_base": "length",
    "max_wheel_speed": "length/time",
    "max_trans_accel": "length/time**2",
    "max_rot_accel": "angle/time**2",
    "command_latency": "time",
    "perception_noise_xy": "length",
    "perception_noise_theta": "angle",
    "perception_noise_v": "length/time",
    "perception_noise_omega": "angle/time",
    "robot_radius": "length",
    "kick_reach": "length",
    "kick_angle": "angle",
    "max_kick_speed": "length/time",
}
#: The quantities of a `World`'s ball with their dimensions.
BALL_FIELDS: dict[str, str] = {
    "radius": "length",
    "rolling_friction": "length/time**2",
    "perception_noise": "length",
}
_SECOND = ureg.parse_units("s")
_DIMENSIONLESS = ureg.parse_units("dimensionless")


def variable_role(var: m.StateVariable) -> catalog.Quantity | None:
    """The simulated quantity a state variable denotes, if any."""
    parts = catalog.parse_meaning(var.meaning)
    return catalog.role_of(parts[0], parts[1], var.dim) if parts else None


def robot_si(robot: m.Robot | None) -> dict[str, float] | None:
    """The `Robot` document's quantities in SI (defaults if none); None if one is malformed."""
    from rpllearn.spec.project import parse_quantity

    r = robot or m.Robot(kind="Robot", name="pioneer_default")
    try:
        return {f: parse_quantity(getattr(r, f)).si for f in ROBOT_FIELDS}
    except ExprError:
        return None


def check_control_task(ctx: CheckContext, doc: Checked[m.ControlTask]) -> None:
    """Every check of one control task; diagnostics go to `ctx`."""
    _TaskChecker(ctx, doc).run()


class _TaskChecker:
    def __init__(self, ctx: CheckContext, doc: Checked[m.ControlTask]) -> None:
        self.ctx = ctx
        self.doc = doc
        self.task = doc.model
        self.goal_units: dict[str, pint.Unit] = {}

    def err(self, code: str, msg: str, path: PathT, **kw: Any) -> None:
        self.ctx.err(self.doc, code, msg, path, **kw)

    # --- goal, control process, conditions ------------------------------------------------

    def run(self) -> None:
        ctx, task = self.ctx, self.task
        env = ctx.base_env()
        for name, goal in task.goal.items():
            path: PathT = ("goal", name)
            if name in env:
                self.err(
                    "E020", f"goal parameter '{name}' shadows a state variable", path, key=True
                )
            var = ctx.state.get(goal.binds)
            unit = ctx.unit(self.doc, goal.unit, (*path, "unit"))
            if var is None:
                hint = did_you_mean(goal.binds, ctx.state)
                self.err(
                    "E064",
                    f"goal binds '{goal.binds}', which is not a state variable{hint}",
                    (*path, "binds"),
                )
            elif unit is not None and not ctx._fits(unit, ctx.units[goal.binds]):
                self.err(
                    "E045",
                    f"goal unit '{goal.unit}' does not fit '{goal.binds}' ({var.unit})",
                    (*path, "unit"),
                )
            if unit is not None:
                env[name] = unit
                self.goal_units[name] = unit
        for j, name in enumerate(task.percepts):
            pvar = ctx.var_ref(self.doc, ("percepts", j), name)
            if pvar is not None and not pvar.observable:
                self.err("E032", f"'{name}' is not observable", ("percepts", j))
        for j, name in enumerate(task.controls):
            cvar = ctx.var_ref(self.doc, ("controls", j), name)
            if cvar is not None and not cvar.controllable:
                self.err("E033", f"'{name}' is not controllable", ("controls", j))
        for part in ("success", "failure"):
            for j, cond in enumerate(getattr(task, part)):
                ctx.expression(self.doc, (part, j, "when"), cond.when, env, condition=True)
        for j, routine in enumerate(task.routines):
            self.routine(routine, ("routines", j), top=True)
        self.subtask_cycle()
        if task.evaluation is not None:
            _EvaluationChecker(self).run(task.evaluation)

    # --- routines -------------------------------------------------------------------------

    def goal_roles(self, task: m.ControlTask) -> dict[str, str]:
        """Role -> goal parameter of a task, for goals binding simulated quantities."""
        out: dict[str, str] = {}
        for gname, goal in task.goal.items():
            var = self.ctx.state.get(goal.binds)
            q = variable_role(var) if var is not None else None
            if q is not None:
                out.setdefault(q.role, gname)
        return out

    def percept_env(self) -> dict[str, pint.Unit]:
        """What a routine of this task reads: its percepts (default: every observable)."""
        names = self.task.percepts or [v for v, s in self.ctx.state.items() if s.observable]
        env = {n: self.ctx.units[n] for n in names if n in self.ctx.units}
        env["t"] = _SECOND
        env["t_start"] = _SECOND
        env.update(self.goal_units)
        return env

    def routine(self, r: m.Routine | m.RoutineStep, path: PathT, *, top: bool) -> bool:
        """Check one routine; returns whether it finishes by itself (for sequence steps)."""
        if r.programmed is not None:
            return self.programmed(r, path)
        if r.subtask is not None:
            self.err(
                "E066",
                "only a programmed routine that calls one takes a 'subtask' (those that do: "
                + ", ".join(n for n, d in catalog.PROGRAMMED_ROUTINES.items() if d.calls_subtask)
                + ")",
                (*path, "subtask"),
                key=True,
            )
        if r.learned_from is not None:
            if r.parameters:
                self.err("E065", "a learned routine takes no parameters", (*path, "parameters"))
            for k, name in enumerate(r.learned_from):
                lp = self.ctx.ref(self.doc, (*path, "learned_from", k), name, m.LearningProblem)
                if lp is not None and lp.model.control_task != self.task.name:
                    self.err(
                        "E067",
                        f"learning problem '{name}' learns '{lp.model.control_task}', not "
                        f"'{self.task.name}'",
                        (*path, "learned_from", k),
                    )
            return False
        if r.outputs is not None:
            self.expression_routine(r, r.outputs, path)
            return False
        assert r.sequence is not None
        if r.parameters:
            self.err("E065", "a sequence takes no parameters; give them to its steps", path)
        if not r.sequence:
            self.err("E069", "an empty sequence", (*path, "sequence"))
        finishes = True
        for i, step in enumerate(r.sequence):
            spath: PathT = (*path, "sequence", i)
            finishes = self.routine(step, spath, top=False)
            if step.until is not None:
                env = {**self.percept_env(), **self.params_env(step, spath)}
                self.ctx.expression(self.doc, (*spath, "until"), step.until, env, condition=True)
                finishes = True
            elif not finishes and i < len(r.sequence) - 1:
                self.err(
                    "E069",
                    f"step {i + 1} of the sequence never ends, so the steps after it never run: "
                    "give it 'until: <condition>'",
                    spath,
                )
        return finishes

    def params_env(self, r: m.Routine | m.RoutineStep, path: PathT) -> dict[str, pint.Unit]:
        """The parameters of an expression routine, as names with their units."""
        if r.outputs is None:
            return {}
        env: dict[str, pint.Unit] = {}
        taken = self.percept_env()
        for name, text in r.parameters.items():
            ppath: PathT = (*path, "parameters", name)
            if name in taken or name in self.ctx.state:
                self.err("E020", f"parameter '{name}' shadows a name of the task", ppath, key=True)
                continue
            q = self.ctx.quantity(self.doc, text, ppath, None)
            if q is not None:
                env[name] = q.unit
        return env

    def expression_routine(
        self, r: m.Routine | m.RoutineStep, outputs: Mapping[str, str], path: PathT
    ) -> None:
        controls = set(self.task.controls) or {
            v for v, s in self.ctx.state.items() if s.controllable
        }
        env = {**self.percept_env(), **self.params_env(r, path)}
        for var, source in outputs.items():
            opath: PathT = (*path, "outputs", var)
            if var not in controls:
                listed = ", ".join(sorted(controls)) or "none"
                self.err(
                    "E068",
                    f"'{var}' is not a command of '{self.task.name}' (commands: {listed})",
                    opath,
                    key=True,
                )
                continue
            self.ctx.expression(
                self.doc,
                opath,
                source,
                env,
                unit=self.ctx.units.get(var),
                allowed=env,
                unknown_msg="'{name}' is not a percept, goal parameter or parameter of this "
                "routine",
            )

    def programmed(self, r: m.Routine | m.RoutineStep, path: PathT) -> bool:
        decl = catalog.PROGRAMMED_ROUTINES.get(r.programmed or "")
        if decl is None:
            names = list(catalog.PROGRAMMED_ROUTINES)
            hint = did_you_mean(str(r.programmed), names)
            self.err(
                "E063",
                f"no programmed routine '{r.programmed}'{hint} (available: {', '.join(names)})",
                (*path, "programmed"),
            )
            return False
        known = {p.name: p.dimension for p in decl.parameters}
        for pname, text in r.parameters.items():
            ppath: PathT = (*path, "parameters", pname)
            if pname not in known:
                hint = did_you_mean(pname, known)
                self.err(
                    "E065",
                    f"routine '{decl.name}' takes no parameter '{pname}'{hint} "
                    f"(it takes: {', '.join(known) or 'none'})",
                    ppath,
                    key=True,
                )
            else:
                self.ctx.quantity(self.doc, text, ppath, known[pname])
        have = self.goal_roles(self.task)
        bound = all(g.binds in self.ctx.state for g in self.task.goal.values())
        for role in decl.goal_roles if bound else ():  # an unbound goal is reported as E064
            if role not in have:
                q = catalog.BY_ROLE[role]
                self.err(
                    "E066",
                    f"routine '{decl.name}' needs a goal for {q.quantity}({q.entity})"
                    f"{' ' + str(q.dims[0]) if q.dims[0] else ''}; control task "
                    f"'{self.task.name}' binds none",
                    (*path, "programmed"),
                )
        if decl.subtask_goal_roles is None:
            if r.subtask is not None:
                self.err(
                    "E066",
                    f"routine '{decl.name}' calls no subtask",
                    (*path, "subtask"),
                    key=True,
                )
            return decl.finishes
        if r.subtask is None:
            self.err(
                "E066",
                f"routine '{decl.name}' calls a routine of a subtask each cycle: name the task "
                "with 'subtask:'",
                path,
            )
            return decl.finishes
        sub = self.ctx.ref(self.doc, (*path, "subtask"), r.subtask, m.ControlTask)
        if sub is None:
            return decl.finishes
        sets = set(decl.subtask_goal_roles)
        for gname, goal in sub.model.goal.items():
            var = self.ctx.state.get(goal.binds)
            if var is None:
                continue  # reported as E064 with the subtask
            denotes = variable_role(var)
            if denotes is None or denotes.role not in sets:
                self.err(
                    "E066",
                    f"'{decl.name}' sets the subtask's goal for "
                    f"{_roles_text(decl.subtask_goal_roles)} only, but '{sub.name}' has goal "
                    f"'{gname}' binding '{goal.binds}'",
                    (*path, "subtask"),
                )
        return decl.finishes

    def subtask_cycle(self) -> None:
        """A task may not reach itself through the subtasks its routines call."""
        tasks = self.ctx.p.of_kind(m.ControlTask)
        seen: set[str] = set()
        todo = list(_subtasks(self.task.routines))
        while todo:
            name = todo.pop()
            if name == self.task.name:
                self.err("E066", f"'{self.task.name}' calls itself through its subtasks", ("name",))
                return
            if name in seen or name not in tasks:
                continue
            seen.add(name)
            todo.extend(_subtasks(tasks[name].model.routines))


def _names(tree: Expr | None, initial: Call | None = None) -> Iterable[tuple[Name, Call | None]]:
    """Every name of an expression tree, with the initial() call it is read through."""
    if tree is None:
        return
    if isinstance(tree, Name):
        yield tree, initial
        return
    if initial is None and isinstance(tree, Call) and tree.func == "initial":
        initial = tree
    for f in dataclasses.fields(tree):
        value = getattr(tree, f.name)
        for child in value if isinstance(value, tuple) else (value,):
            if dataclasses.is_dataclass(child) and not isinstance(child, type):
                yield from _names(child, initial)  # type: ignore[arg-type]


def _subtasks(routines: Iterable[m.Routine | m.RoutineStep]) -> Iterable[str]:
    for r in routines:
        if r.subtask is not None:
            yield r.subtask
        yield from _subtasks(r.sequence or [])


def _roles_text(roles: Iterable[str]) -> str:
    parts = []
    for role in roles:
        q = catalog.BY_ROLE[role]
        parts.append(f"{q.quantity}({q.entity}){' ' + str(q.dims[0]) if q.dims[0] else ''}")
    return ", ".join(parts)


class _EvaluationChecker:
    """The `evaluation:` of a control task."""

    def __init__(self, task: _TaskChecker) -> None:
        self.t = task
        self.ctx = task.ctx
        self.doc = task.doc
        self.path: PathT = ("evaluation",)
        self.settable: dict[str, catalog.Quantity] = {}
        for name, var in self.ctx.state.items():
            q = variable_role(var)
            if q is not None and q.settable and var.observable:
                self.settable[name] = q
        robot = self.ctx.p.one(m.Robot)
        self.robot = robot_si(robot.model if robot else None)
        self.broken: set[str] = set()  # names whose declaration has an error (reported)
        taken = set(self.ctx.state) | set(task.task.goal)
        self.limits = {
            lim.name: ureg.parse_units(lim.unit)
            for lim in catalog.ROBOT_LIMITS
            if lim.name not in taken
        }

    def run(self, ev: m.Evaluation) -> None:
        ctx, path = self.ctx, self.path
        before = len(ctx.diags)
        tl = ctx.quantity(self.doc, ev.time_limit, (*path, "time_limit"), "time")
        if tl is not None and not tl.si > 0:
            self.t.err("E045", "time_limit must be positive", (*path, "time_limit"))
        draws: list[Draw] = []
        known: dict[str, pint.Unit] = dict(self.limits)
        # Values are drawn in order: a draw reads the initial value of a variable drawn before
        # it, or of one never drawn (it starts at 0), not of one drawn after it.
        pending = set(ev.initial)
        initial_ok = set(self.settable) - pending
        for name, spec in ev.draw.items():
            dpath: PathT = (*path, "draw", name)
            if name in ctx.state or name in self.t.task.goal or name in known:
                self.t.err("E020", f"'{name}' is already a name of the task", dpath, key=True)
                continue
            unit, d = self.value(name, "draw", spec, dpath, None, known, initial_ok)
            if unit is not None:
                known[name] = unit
            else:
                self.broken.add(name)
            if d is not None:
                draws.append(d)
        for name, spec in ev.initial.items():
            ipath: PathT = (*path, "initial", name)
            var = ctx.state.get(name)
            if var is None:
                hint = did_you_mean(name, ctx.state)
                self.t.err("E021", f"no state variable named '{name}'{hint}", ipath, key=True)
                continue
            if name not in self.settable:
                can = ", ".join(self.settable) or "none"
                self.t.err(
                    "E070",
                    f"the simulator cannot set '{name}' ({var.meaning}"
                    f"{' ' + var.dim if var.dim else ''}) at the start of a test task "
                    f"(settable: {can})",
                    ipath,
                    key=True,
                )
                continue
            _, d = self.value(name, "initial", spec, ipath, ctx.units[name], known, initial_ok)
            if d is not None:
                draws.append(d)
            initial_ok.add(name)
        for name, spec in ev.goal.items():
            gpath: PathT = (*path, "goal", name)
            if name not in self.t.task.goal:
                hint = did_you_mean(name, self.t.task.goal)
                self.t.err(
                    "E071",
                    f"'{name}' is not a goal parameter of '{self.t.task.name}'{hint}",
                    gpath,
                    key=True,
                )
                continue
            unit = self.t.goal_units.get(name)
            got, d = self.value(name, "goal", spec, gpath, unit, known, initial_ok)
            if unit is not None:  # declared by the goal: later values read it even after an error
                known[name] = unit
            elif got is None:
                self.broken.add(name)
            if d is not None:
                draws.append(d)
        for name in self.t.task.goal:
            if name not in ev.goal:
                self.t.err(
                    "E071",
                    f"goal parameter '{name}' has no test values: give it values under "
                    "'evaluation.goal'",
                    (*path, "goal") if ev.goal else path,
                    key=bool(ev.goal),
                )
        require = []
        for j, source in enumerate(ev.require):
            rpath: PathT = (*path, "require", j)
            if self.scoped(rpath, source, known, set(known), initial_ok, condition=True):
                require.append((ctx.p.expr(self.doc, rpath), rpath))
        self.metrics(ev)
        if len(ctx.diags) == before and self.robot is not None:
            self.dry_run(ev, draws, require)

    def value(
        self,
        name: str,
        target: Target,
        spec: m.DrawSpec,
        path: PathT,
        unit: pint.Unit | None,
        known: Mapping[str, pint.Unit],
        initial_ok: set[str],
    ) -> tuple[pint.Unit | None, Draw | None]:
        """Check one drawn value against `unit` (any unit if None); its unit and draw."""
        ctx = self.ctx
        expect = unit
        if isinstance(spec, str):
            got = self.scoped(path, spec, known, set(known), initial_ok, unit=unit)
            if got is None:
                return None, None
            tree = ctx.p.expr(self.doc, path)
            return got, Draw(name, target, "expr", (), tree, path)
        kind: DrawKind
        if isinstance(spec, m.Uniform):
            kind, items = "uniform", list(spec.uniform)
        elif isinstance(spec, m.Normal):
            kind, items = "normal", list(spec.normal)
        else:
            kind, items = "choice", list(spec.choice)
        sub = kind
        qs = []
        for j, text in enumerate(items):
            q = ctx.quantity(self.doc, text, (*path, sub, j), expect)
            if q is None:
                return None, None
            if expect is None:
                expect = q.unit
            qs.append(q)
        values = tuple(q.si for q in qs)
        if kind == "uniform" and not values[0] < values[1]:
            self.t.err("E056", f"range {list(items)} is empty or inverted", (*path, sub))
            return None, None
        if kind == "normal" and values[1] < 0:
            self.t.err("E056", "the standard deviation must not be negative", (*path, sub, 1))
            return None, None
        return qs[0].unit, Draw(name, target, kind, values, None, path)

    def scoped(
        self,
        path: PathT,
        source: str,
        env: Mapping[str, pint.Unit],
        bare: set[str],
        initial: set[str],
        *,
        unit: pint.Unit | None = None,
        condition: bool = False,
        final: bool = False,
    ) -> pint.Unit | None:
        """An expression that reads the names in `bare` and `initial(x)` of `initial` only
        (and `final(x)` of a state variable where `final`).

        Returns its unit (dimensionless for a condition) or None after an error.
        """
        ctx = self.ctx
        try:
            tree = parse_expr(source)
        except ExprError:
            tree = None  # reported by ctx.expression below
        if tree is not None and any(n.id in self.broken for n, _ in _names(tree)):
            return None  # it reads a name whose own error is reported already
        for node, call in _names(tree):
            used = node.id
            inside_initial = call is not None
            shown = call if call is not None else node
            at = {"offset": shown.offset, "length": shown.length}
            if inside_initial and used not in initial:
                known = ", ".join(sorted(initial)) or "no variable"
                self.t.err(
                    "E107",
                    f"initial({used}) is not known here: only the initial values of {known} are",
                    path,
                    **at,
                )
                return None
            if not inside_initial and used not in bare:
                hint = did_you_mean(used, bare)
                what = (
                    f"'{used}' is read only as initial({used}) here"
                    if used in ctx.state
                    else f"'{used}' is not available here"
                )
                names = ", ".join(sorted(bare)) or "none"
                self.t.err("E107", f"{what}{hint} (names: {names})", path, **at)
                return None
        full = {**ctx.units, **env, "t": _SECOND, "t_start": _SECOND}
        before = len(ctx.diags)
        got = ctx.expression(
            self.doc, path, source, full, condition=condition, unit=unit, final=final
        )
        if len(ctx.diags) > before:
            return None
        return got if got is not None else _DIMENSIONLESS

    def metrics(self, ev: m.Evaluation) -> None:
        ctx = self.ctx
        names: set[str] = set()
        final = {
            **{n: u for n, u in ctx.units.items()},
            **self.t.goal_units,
            "t": _SECOND,
            "t_start": _SECOND,
            **self.limits,
        }
        if "time_limit" not in final:
            final["time_limit"] = _SECOND
        static = {**self.t.goal_units, **self.limits}
        every = set(ctx.state)
        for j, metric in enumerate(ev.metrics):
            mpath: PathT = ("evaluation", "metrics", j)
            if metric.name in names:
                self.t.err("E020", f"metric '{metric.name}' is defined twice", (*mpath, "name"))
            names.add(metric.name)
            unit = ctx.unit(self.doc, metric.unit, (*mpath, "unit"))
            if unit is None:
                continue
            # over the final state: x and final(x) are the same
            self.scoped(
                (*mpath, "expr"), metric.expr, final, set(final), every, unit=unit, final=True
            )
            if metric.on_failure is not None:
                self.scoped(
                    (*mpath, "on_failure"),
                    metric.on_failure,
                    final,
                    set(final),
                    every,
                    unit=unit,
                    final=True,
                )
            if metric.lower_bound is not None:
                self.scoped(
                    (*mpath, "lower_bound"),
                    metric.lower_bound,
                    static,
                    set(static),
                    every,
                    unit=unit,
                )

    def dry_run(
        self,
        ev: m.Evaluation,
        draws: list[Draw],
        require: list[tuple[Any, PathT]],
    ) -> None:
        """Draw the declared test tasks once; report tasks that cannot be drawn or placed."""
        assert self.robot is not None
        constants = {
            lim.name: lim.derive(self.robot)
            for lim in catalog.ROBOT_LIMITS
            if lim.name in self.limits
        }
        try:
            tasks = draw_tasks(
                draws, require, ev.tasks, ev.seed, settable=list(self.settable), constants=constants
            )
        except DrawError as exc:
            self.t.err("E072", exc.message, exc.where)
            return
        field = _field(self.ctx)
        if field is None:
            return
        for d in draws:
            if d.target == "draw":
                continue
            var = d.name if d.target == "initial" else self.t.task.goal[d.name].binds
            q = self.settable.get(var) or (
                variable_role(self.ctx.state[var]) if var in self.ctx.state else None
            )
            if q is None or q.role not in ("x", "y"):
                continue
            values = (tasks.initial if d.target == "initial" else tasks.goal)[d.name]
            lo, hi = field[q.role]
            outside = np.flatnonzero((values < lo) | (values > hi))
            if len(outside):
                k = int(outside[0])
                factor = float((1.0 * self.ctx.units[var]).to_root_units().magnitude)
                unit = self.ctx.state[var].unit
                what = "initial" if d.target == "initial" else "goal"
                self.t.err(
                    "E073",
                    f"{len(outside)} of {ev.tasks} test tasks have {what} '{d.name}' outside the "
                    f"field [{lo / factor:g}, {hi / factor:g}] {unit} (task {k + 1}: "
                    f"{values[k] / factor:g} {unit}); narrow the values or add a 'require'",
                    d.where,
                )


def _field(ctx: CheckContext) -> dict[str, tuple[float, float]] | None:
    """The World's field in SI by role, or None if it is malformed (reported elsewhere)."""
    from rpllearn.spec.project import parse_quantity

    world = ctx.p.one(m.World)
    w = world.model if world else m.World(kind="World", name="field_default")
    try:
        x = tuple(parse_quantity(v).si for v in w.x_range)
        y = tuple(parse_quantity(v).si for v in w.y_range)
    except ExprError:
        return None
    return {"x": (x[0], x[1]), "y": (y[0], y[1])}
