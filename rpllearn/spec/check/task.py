"""Checks of `ControlTask` documents: goal, control process, conditions and routines.

Routines are checked against the catalog of programmed routines (:mod:`rpllearn.catalog`):
their parameters and dimensions, the goal roles they need and the subtask they call (no task
reaches itself through its subtasks). A learned routine names learning problems of its own
task; an expression routine commands the task's controls from its percepts, goal and
parameters; a sequence's steps each end. The evaluation is checked by :mod:`.evaluation`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import pint

from rpllearn import catalog
from rpllearn.spec import models as m
from rpllearn.spec.check.evaluation import check_evaluation
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.project import Checked, PathT, variable_role
from rpllearn.spec.units import ureg

__all__ = ["check_control_task"]

_SECOND = ureg.parse_units("s")
RoutineLike = m.Routine | m.RoutineStep


def check_control_task(ctx: CheckContext, doc: Checked[m.ControlTask]) -> None:
    """Every check of one control task; diagnostics go to `ctx`."""
    _TaskChecker(ctx, doc).run()


class _TaskChecker:
    """The checks of one control task, sharing its goal parameters' units."""

    def __init__(self, ctx: CheckContext, doc: Checked[m.ControlTask]) -> None:
        self.ctx = ctx
        self.doc = doc
        self.task = doc.model
        self.goal_units: dict[str, pint.Unit] = {}

    def err(self, code: str, msg: str, path: PathT, **kw: object) -> None:
        """Report an error of this task."""
        self.ctx.err(self.doc, code, msg, path, **kw)

    # --- goal, control process, conditions ------------------------------------------------

    def run(self) -> None:
        """Goal, process, conditions, routines, subtask cycle, then the evaluation."""
        ctx, task = self.ctx, self.task
        env = ctx.base_env()
        self.goal(env)
        self.process()
        for part in ("success", "failure"):
            for j, cond in enumerate(getattr(task, part)):
                ctx.expression(self.doc, (part, j, "when"), cond.when, env, condition=True)
        for j, routine in enumerate(task.routines):
            self.routine(routine, ("routines", j))
        self.subtask_cycle()
        if task.evaluation is not None:
            check_evaluation(ctx, self.doc, self.goal_units, task.evaluation)

    def goal(self, env: dict[str, pint.Unit]) -> None:
        """Each goal parameter binds a state variable in a unit that fits it; the goal's
        units are added to `env` (the conditions' names), the variable's for a goal whose
        unit does not fit it."""
        ctx = self.ctx
        for name, goal in self.task.goal.items():
            path: PathT = ("goal", name)
            what = "a state variable" if name in env else ctx.taken(name)
            if what is not None:
                self.err("E020", f"goal parameter '{name}' shadows {what}", path, key=True)
            var = ctx.state.get(goal.binds)
            unit = ctx.unit(self.doc, goal.unit, (*path, "unit"))
            if var is None:
                hint = did_you_mean(goal.binds, ctx.state)
                self.err(
                    "E064",
                    f"goal binds '{goal.binds}', which is not a state variable{hint}",
                    (*path, "binds"),
                )
            elif unit is not None and not ctx.fits(unit, ctx.units[goal.binds]):
                self.err(
                    "E045",
                    f"goal unit '{goal.unit}' does not fit '{goal.binds}' ({var.unit})",
                    (*path, "unit"),
                )
                # its uses are checked in the variable's unit: the one error is said once
                unit = ctx.units[goal.binds]
            if unit is not None:
                env[name] = unit
                self.goal_units[name] = unit

    def process(self) -> None:
        """The control process observes observable and commands controllable variables."""
        for j, name in enumerate(self.task.percepts):
            pvar = self.ctx.var_ref(self.doc, ("percepts", j), name)
            if pvar is not None and not pvar.observable:
                self.err("E032", f"'{name}' is not observable", ("percepts", j))
        for j, name in enumerate(self.task.controls):
            cvar = self.ctx.var_ref(self.doc, ("controls", j), name)
            if cvar is not None and not cvar.controllable:
                self.err("E033", f"'{name}' is not controllable", ("controls", j))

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

    def routine(self, r: RoutineLike, path: PathT) -> bool:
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
            self.learned(r, r.learned_from, path)
            return False
        if r.outputs is not None:
            self.expression_routine(r, r.outputs, path)
            return False
        assert r.sequence is not None
        return self.sequence(r, r.sequence, path)

    def learned(self, r: RoutineLike, problems: list[str], path: PathT) -> None:
        """A learned routine takes no parameters and learns this task."""
        if r.parameters:
            self.err("E065", "a learned routine takes no parameters", (*path, "parameters"))
        for k, name in enumerate(problems):
            lp = self.ctx.ref(self.doc, (*path, "learned_from", k), name, m.LearningProblem)
            if lp is not None and lp.model.control_task != self.task.name:
                self.err(
                    "E067",
                    f"learning problem '{name}' learns '{lp.model.control_task}', not "
                    f"'{self.task.name}'",
                    (*path, "learned_from", k),
                )
            elif lp is not None:
                self.learned_outputs(lp.model, (*path, "learned_from", k))

    def learned_outputs(self, lp: m.LearningProblem, path: PathT) -> None:
        """A routine runs what its model predicts: the abstraction's outputs must be
        commands of the task (a model of, say, the time to go is no routine)."""
        exp = lp.experiences
        cls = self.ctx.p.of_kind(m.ExperienceClass).get(exp.experience_class)
        abstractions = cls.model.abstractions if cls is not None else []
        ab = next((a for a in abstractions if a.name == exp.abstraction), None)
        if ab is None:
            return  # the learning problem's own check says what is missing
        controls = self._controls()
        other = [o for o in ab.outputs if o not in controls]
        if other:
            listed = ", ".join(sorted(controls)) or "none"
            self.err(
                "E068",
                f"learning problem '{lp.name}' predicts {', '.join(repr(o) for o in other)}, "
                f"which is not a command of '{self.task.name}' (commands: {listed}): a learned "
                "routine gives the outputs of its abstraction as its commands",
                path,
            )

    def _controls(self) -> set[str]:
        """The task's commands: its `controls`, else every controllable variable."""
        return set(self.task.controls) or {v for v, s in self.ctx.state.items() if s.controllable}

    def sequence(self, r: RoutineLike, steps: list[m.RoutineStep], path: PathT) -> bool:
        """A sequence's steps each end (by themselves or by `until`) before the next."""
        if r.parameters:
            self.err("E065", "a sequence takes no parameters; give them to its steps", path)
        if not steps:
            self.err("E069", "an empty sequence", (*path, "sequence"))
        finishes = True
        for i, step in enumerate(steps):
            spath: PathT = (*path, "sequence", i)
            finishes = self.routine(step, spath)
            if step.until is not None:
                env = {**self.percept_env(), **self.params_env(step, spath)}
                self.ctx.expression(self.doc, (*spath, "until"), step.until, env, condition=True)
                finishes = True
            elif not finishes and i < len(steps) - 1:
                self.err(
                    "E069",
                    f"step {i + 1} of the sequence never ends, so the steps after it never run: "
                    "give it 'until: <condition>'",
                    spath,
                )
        return finishes

    def params_env(self, r: RoutineLike, path: PathT) -> dict[str, pint.Unit]:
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

    def expression_routine(self, r: RoutineLike, outputs: Mapping[str, str], path: PathT) -> None:
        """Each output is a command of the task, computed in its unit from what it reads."""
        controls = self._controls()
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

    # --- programmed routines --------------------------------------------------------------

    def programmed(self, r: RoutineLike, path: PathT) -> bool:
        """A programmed routine of the catalog, its parameters, the goal it needs and the
        subtask it calls; returns whether it finishes by itself."""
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
        self.programmed_parameters(r, decl, path)
        self.needed_goal(decl, path)
        self.called_subtask(r, decl, path)
        return decl.finishes

    def programmed_parameters(self, r: RoutineLike, decl: catalog.RoutineDecl, path: PathT) -> None:
        """The parameters are the routine's, each of its dimension."""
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

    def needed_goal(self, decl: catalog.RoutineDecl, path: PathT) -> None:
        """The task binds a goal for every role the routine needs."""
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

    def called_subtask(self, r: RoutineLike, decl: catalog.RoutineDecl, path: PathT) -> None:
        """A routine that calls a subtask names one whose goal it can set; no other does."""
        if decl.subtask_goal_roles is None:
            if r.subtask is not None:
                msg = f"routine '{decl.name}' calls no subtask"
                self.err("E066", msg, (*path, "subtask"), key=True)
            return
        if r.subtask is None:
            self.err(
                "E066",
                f"routine '{decl.name}' calls a routine of a subtask each cycle: name the task "
                "with 'subtask:'",
                path,
            )
            return
        sub = self.ctx.ref(self.doc, (*path, "subtask"), r.subtask, m.ControlTask)
        if sub is None:
            return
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


def _subtasks(routines: Iterable[RoutineLike]) -> Iterable[str]:
    """The subtasks the routines call, in sequences too."""
    for r in routines:
        if r.subtask is not None:
            yield r.subtask
        yield from _subtasks(r.sequence or [])


def _roles_text(roles: Iterable[str]) -> str:
    """Roles as a spec writes their quantities: `position(robot) x, position(robot) y`."""
    parts = []
    for role in roles:
        q = catalog.BY_ROLE[role]
        parts.append(f"{q.quantity}({q.entity}){' ' + str(q.dims[0]) if q.dims[0] else ''}")
    return ", ".join(parts)
