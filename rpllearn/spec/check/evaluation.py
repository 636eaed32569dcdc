"""Checks of a control task's `evaluation:`: the test tasks and what is measured of each.

An evaluation is checked as far as it can be without running a robot: every initial value is
one the simulator can set, every goal parameter gets values, every expression fits its
scope and unit; then the test tasks are drawn once, with the declared count and seed, so
that tasks that cannot be drawn or do not fit the field are spec errors here, not failures
of `rpllearn evaluate` later.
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
from rpllearn.spec.project import Checked, PathT, parse_quantity, robot_si, variable_role
from rpllearn.spec.sampling import Draw, DrawError, DrawKind, Target, TaskDraw, draw_tasks
from rpllearn.spec.units import UnitEnv, ureg

__all__ = ["check_evaluation"]

_SECOND = ureg.parse_units("s")
_DIMENSIONLESS = ureg.parse_units("dimensionless")
_PATH: PathT = ("evaluation",)


def check_evaluation(
    ctx: CheckContext,
    doc: Checked[m.ControlTask],
    goal_units: UnitEnv,
    ev: m.Evaluation,
) -> None:
    """Every check of one task's evaluation (`goal_units`: its goal parameters' units)."""
    _EvaluationChecker(ctx, doc, goal_units).run(ev)


class _EvaluationChecker:
    """The checks of one evaluation, sharing the names known so far and the draws."""

    def __init__(self, ctx: CheckContext, doc: Checked[m.ControlTask], goal_units: UnitEnv) -> None:
        self.ctx = ctx
        self.doc = doc
        self.task = doc.model
        self.goal_units = dict(goal_units)
        self.settable: dict[str, catalog.Quantity] = {}
        for name, var in ctx.state.items():
            q = variable_role(var)
            if q is not None and q.settable and var.observable:
                self.settable[name] = q
        robot = ctx.p.one(m.Robot)
        self.robot = robot_si(robot.model if robot else None)
        self.broken: set[str] = set()  # names whose declaration has an error (reported)
        taken = set(ctx.state) | set(self.task.goal)
        self.limits = {
            lim.name: ureg.parse_units(lim.unit)
            for lim in catalog.ROBOT_LIMITS
            if lim.name not in taken
        }
        self.known: dict[str, pint.Unit] = dict(self.limits)  # names a later value reads
        self.draws: list[Draw] = []
        # Values are drawn in order: a draw reads the initial value of a variable drawn
        # before it, or of one never drawn (it starts at 0), not of one drawn after it.
        self.initial_ok: set[str] = set()

    def err(self, code: str, msg: str, path: PathT, **kw: Any) -> None:
        """Report an error of the evaluation."""
        self.ctx.err(self.doc, code, msg, path, **kw)

    def run(self, ev: m.Evaluation) -> None:
        """Time limit, drawn values, requirements and metrics; then draw the tasks once."""
        ctx = self.ctx
        before = len(ctx.diags)
        tl = ctx.quantity(self.doc, ev.time_limit, (*_PATH, "time_limit"), "time")
        if tl is not None and not tl.si > 0:
            self.err("E045", "time_limit must be positive", (*_PATH, "time_limit"))
        self.initial_ok = set(self.settable) - set(ev.initial)
        self.auxiliary(ev)
        self.initial(ev)
        self.goal(ev)
        require = []
        for j, source in enumerate(ev.require):
            rpath: PathT = (*_PATH, "require", j)
            known = self.known
            if self.scoped(rpath, source, known, set(known), self.initial_ok, condition=True):
                require.append((ctx.p.expr(self.doc, rpath), rpath))
        self.metrics(ev)
        if len(ctx.diags) == before and self.robot is not None:
            self.dry_run(ev, self.draws, require)

    def auxiliary(self, ev: m.Evaluation) -> None:
        """The auxiliary values (`draw:`), each a new name later values may read."""
        for name, spec in ev.draw.items():
            dpath: PathT = (*_PATH, "draw", name)
            if name in self.ctx.state or name in self.task.goal or name in self.known:
                self.err("E020", f"'{name}' is already a name of the task", dpath, key=True)
                continue
            unit, d = self.value(name, "draw", spec, dpath, None)
            if unit is not None:
                self.known[name] = unit
            else:
                self.broken.add(name)
            if d is not None:
                self.draws.append(d)

    def initial(self, ev: m.Evaluation) -> None:
        """The initial values: of state variables the simulator can set, in their units."""
        ctx = self.ctx
        for name, spec in ev.initial.items():
            ipath: PathT = (*_PATH, "initial", name)
            var = ctx.state.get(name)
            if var is None:
                hint = did_you_mean(name, ctx.state)
                self.err("E021", f"no state variable named '{name}'{hint}", ipath, key=True)
                continue
            if name not in self.settable:
                can = ", ".join(self.settable) or "none"
                self.err(
                    "E070",
                    f"the simulator cannot set '{name}' ({var.meaning}"
                    f"{' ' + var.dim if var.dim else ''}) at the start of a test task "
                    f"(settable: {can})",
                    ipath,
                    key=True,
                )
                continue
            _, d = self.value(name, "initial", spec, ipath, ctx.units[name])
            if d is not None:
                self.draws.append(d)
            self.initial_ok.add(name)

    def goal(self, ev: m.Evaluation) -> None:
        """The goal's values: of the task's goal parameters, every one of them."""
        for name, spec in ev.goal.items():
            gpath: PathT = (*_PATH, "goal", name)
            if name not in self.task.goal:
                hint = did_you_mean(name, self.task.goal)
                self.err(
                    "E071",
                    f"'{name}' is not a goal parameter of '{self.task.name}'{hint}",
                    gpath,
                    key=True,
                )
                continue
            unit = self.goal_units.get(name)
            got, d = self.value(name, "goal", spec, gpath, unit)
            if unit is not None:  # declared by the goal: later values read it even after an error
                self.known[name] = unit
            elif got is None:
                self.broken.add(name)
            if d is not None:
                self.draws.append(d)
        for name in self.task.goal:
            if name not in ev.goal:
                self.err(
                    "E071",
                    f"goal parameter '{name}' has no test values: give it values under "
                    "'evaluation.goal'",
                    (*_PATH, "goal") if ev.goal else _PATH,
                    key=bool(ev.goal),
                )

    def value(
        self, name: str, target: Target, spec: m.DrawSpec, path: PathT, unit: pint.Unit | None
    ) -> tuple[pint.Unit | None, Draw | None]:
        """Check one drawn value against `unit` (any unit if None); its unit and draw."""
        ctx = self.ctx
        if isinstance(spec, str):
            known = self.known
            got = self.scoped(path, spec, known, set(known), self.initial_ok, unit=unit)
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
        expect = unit
        qs = []
        for j, text in enumerate(items):
            q = ctx.quantity(self.doc, text, (*path, kind, j), expect)
            if q is None:
                return None, None
            if expect is None:
                expect = q.unit
            qs.append(q)
        values = tuple(q.si for q in qs)
        if kind == "uniform" and not values[0] < values[1]:
            self.err("E056", f"range {list(items)} is empty or inverted", (*path, kind))
            return None, None
        if kind == "normal" and values[1] < 0:
            self.err("E056", "the standard deviation must not be negative", (*path, kind, 1))
            return None, None
        return qs[0].unit, Draw(name, target, kind, values, None, path)

    def scoped(
        self,
        path: PathT,
        source: str,
        env: UnitEnv,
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
        if not self.in_scope(path, tree, bare, initial):
            return None
        full = {**ctx.units, **env, "t": _SECOND, "t_start": _SECOND}
        before = len(ctx.diags)
        got = ctx.expression(
            self.doc, path, source, full, condition=condition, unit=unit, final=final
        )
        if len(ctx.diags) > before:
            return None
        return got if got is not None else _DIMENSIONLESS

    def in_scope(self, path: PathT, tree: Expr | None, bare: set[str], initial: set[str]) -> bool:
        """Whether the expression reads only names of `bare` and `initial(x)` of `initial`;
        the first name it should not read is reported."""
        for node, call in _names(tree):
            used = node.id
            shown = call if call is not None else node
            at = {"offset": shown.offset, "length": shown.length}
            if call is not None and used not in initial:
                known = ", ".join(sorted(initial)) or "no variable"
                self.err(
                    "E107",
                    f"initial({used}) is not known here: only the initial values of {known} are",
                    path,
                    **at,
                )
                return False
            if call is None and used not in bare:
                hint = did_you_mean(used, bare)
                what = (
                    f"'{used}' is read only as initial({used}) here"
                    if used in self.ctx.state
                    else f"'{used}' is not available here"
                )
                names = ", ".join(sorted(bare)) or "none"
                self.err("E107", f"{what}{hint} (names: {names})", path, **at)
                return False
        return True

    def metrics(self, ev: m.Evaluation) -> None:
        """Each metric: a new name, over the final state (its lower bound over the goal and
        the robot limits), in its unit."""
        ctx = self.ctx
        names: set[str] = set()
        final = {**ctx.units, **self.goal_units, "t": _SECOND, "t_start": _SECOND, **self.limits}
        if "time_limit" not in final:
            final["time_limit"] = _SECOND
        static = {**self.goal_units, **self.limits}
        every = set(ctx.state)
        for j, metric in enumerate(ev.metrics):
            mpath: PathT = ("evaluation", "metrics", j)
            if metric.name in names:
                self.err("E020", f"metric '{metric.name}' is defined twice", (*mpath, "name"))
            names.add(metric.name)
            unit = ctx.unit(self.doc, metric.unit, (*mpath, "unit"))
            if unit is None:
                continue
            # over the final state: x and final(x) are the same
            for part in ("expr", "on_failure"):
                source = getattr(metric, part)
                if source is not None:
                    self.scoped(
                        (*mpath, part), source, final, set(final), every, unit=unit, final=True
                    )
            if metric.lower_bound is not None:
                lpath: PathT = (*mpath, "lower_bound")
                self.scoped(lpath, metric.lower_bound, static, set(static), every, unit=unit)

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
            self.err("E072", exc.message, exc.where)
            return
        field = _field(self.ctx)
        if field is None:
            return
        for d in draws:
            if d.target != "draw":
                self.inside_field(ev, d, tasks, field)

    def inside_field(
        self, ev: m.Evaluation, d: Draw, tasks: TaskDraw, field: Mapping[str, tuple[float, float]]
    ) -> None:
        """The drawn positions (initial or goal) of every test task lie on the field."""
        var = d.name if d.target == "initial" else self.task.goal[d.name].binds
        q = self.settable.get(var) or (
            variable_role(self.ctx.state[var]) if var in self.ctx.state else None
        )
        if q is None or q.role not in ("x", "y"):
            return
        values = (tasks.initial if d.target == "initial" else tasks.goal)[d.name]
        lo, hi = field[q.role]
        outside = np.flatnonzero((values < lo) | (values > hi))
        if len(outside):
            k = int(outside[0])
            factor = float((1.0 * self.ctx.units[var]).to_root_units().magnitude)
            unit = self.ctx.state[var].unit
            what = "initial" if d.target == "initial" else "goal"
            self.err(
                "E073",
                f"{len(outside)} of {ev.tasks} test tasks have {what} '{d.name}' outside the "
                f"field [{lo / factor:g}, {hi / factor:g}] {unit} (task {k + 1}: "
                f"{values[k] / factor:g} {unit}); narrow the values or add a 'require'",
                d.where,
            )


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


def _field(ctx: CheckContext) -> dict[str, tuple[float, float]] | None:
    """The World's field in SI by role, or None if it is malformed (reported elsewhere)."""
    world = ctx.p.one(m.World)
    w = world.model if world else m.World(kind="World", name="field_default")
    try:
        x = tuple(parse_quantity(v).si for v in w.x_range)
        y = tuple(parse_quantity(v).si for v in w.y_range)
    except ExprError:
        return None
    return {"x": (x[0], x[1]), "y": (y[0], y[1])}
