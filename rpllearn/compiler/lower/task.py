"""Lowering a ControlTask: its goal, success and failure conditions, routines and evaluation.

A control task's expressions run when the task is evaluated, never on recorded experiences.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from rpllearn import catalog
from rpllearn.compiler.ir import ControlTaskIR, ExprIR, GoalIR, RoutineIR
from rpllearn.compiler.lower.context import LowerContext, name_map
from rpllearn.compiler.lower.evaluation import lower_evaluation
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked, PathT, parse_quantity
from rpllearn.spec.units import UnitEnv, parse_unit, si_factor

__all__ = ["lower_routine", "lower_task"]


def lower_task(ctx: LowerContext, doc: Checked[m.ControlTask]) -> ControlTaskIR:
    """The task; its conditions and routines read the state (`s`) and the goal (`g`)."""
    task = doc.model
    goal = tuple(
        GoalIR(n, g.unit, si_factor(parse_unit(g.unit)), g.binds) for n, g in task.goal.items()
    )
    goal_units = {g.name: parse_unit(g.unit) for g in goal}
    env = {**ctx.units, **goal_units}
    names = name_map(ctx.state_names, goal=[g.name for g in goal])
    routines = tuple(
        lower_routine(ctx, doc, r, ("routines", j), f"{task.name}__r{j}", env, names, r.name)
        for j, r in enumerate(task.routines)
    )
    evaluation = lower_evaluation(ctx, doc, goal_units)
    return ControlTaskIR(
        task.name,
        goal,
        tuple(task.percepts),
        tuple(task.controls),
        _conditions(ctx, doc, "success", task.success, env, names),
        _conditions(ctx, doc, "failure", task.failure, env, names),
        routines,
        evaluation,
    )


def _conditions(
    ctx: LowerContext,
    doc: Checked[m.ControlTask],
    part: str,
    conditions: Sequence[m.TaskCondition],
    env: UnitEnv,
    names: Mapping[str, str],
) -> tuple[tuple[str, ExprIR], ...]:
    """The named conditions at `part` of the task (its success or its failure)."""
    return tuple(
        (c.name, ctx.expr(doc, (part, j, "when"), env, names)) for j, c in enumerate(conditions)
    )


def lower_routine(
    ctx: LowerContext,
    doc: Checked[m.ControlTask],
    r: m.Routine | m.RoutineStep,
    path: PathT,
    fn: str,
    env: UnitEnv,
    names: Mapping[str, str],
    name: str,
) -> RoutineIR:
    """One routine; expressions read the state (`s`), the goal (`g`) and parameters."""
    until = None
    if isinstance(r, m.RoutineStep) and r.until is not None:
        until = ctx.expr(doc, (*path, "until"), env, names)
    if r.programmed is not None:
        params = catalog.PROGRAMMED_ROUTINES[r.programmed].defaults()
        params.update({k: parse_quantity(q).si for k, q in r.parameters.items()})
        return RoutineIR(
            name,
            "programmed",
            fn,
            programmed=r.programmed,
            subtask=r.subtask,
            parameters_si=tuple(params.items()),
            until=until,
        )
    if r.learned_from is not None:
        return RoutineIR(name, "learned", fn, learned_from=tuple(r.learned_from), until=until)
    if r.outputs is not None:
        quantities = {k: parse_quantity(q) for k, q in r.parameters.items()}
        penv = {**env, **{k: q.unit for k, q in quantities.items()}}
        pnames = {**names, **{k: f"{fn}__p_{k}" for k in quantities}}
        outputs = tuple(
            (var, ctx.expr(doc, (*path, "outputs", var), penv, pnames)) for var in r.outputs
        )
        return RoutineIR(
            name,
            "expression",
            fn,
            parameters_si=tuple((k, q.si) for k, q in quantities.items()),
            outputs=outputs,
            until=until,
        )
    assert r.sequence is not None
    steps = tuple(
        lower_routine(
            ctx, doc, step, (*path, "sequence", i), f"{fn}_s{i}", env, names, f"{name}.{i}"
        )
        for i, step in enumerate(r.sequence)
    )
    return RoutineIR(name, "sequence", fn, steps=steps, until=until)
