"""Lowering a control task's evaluation: how its test tasks are drawn (interpreted by the
sampler), the conditions they must meet and the metrics generated code computes.
"""

from __future__ import annotations

from collections.abc import Mapping

import pint

from rpllearn import catalog
from rpllearn.compiler.ir import EvaluationIR, ExprIR, MetricIR
from rpllearn.compiler.lower.context import SECOND, LowerContext, name_map
from rpllearn.diagnostics import SourcePos
from rpllearn.spec import models as m
from rpllearn.spec.expr import check_expr
from rpllearn.spec.project import Checked, PathT, SpecProject, parse_quantity, variable_role
from rpllearn.spec.sampling import Draw, DrawKind, Target
from rpllearn.spec.units import UnitEnv, parse_unit, si_factor, ureg

__all__ = ["lower_evaluation"]


def lower_evaluation(
    ctx: LowerContext, doc: Checked[m.ControlTask], goal_units: UnitEnv
) -> EvaluationIR | None:
    """The declared test tasks (draws interpreted by the sampler) and generated metrics;
    None when the task declares no evaluation."""
    ev = doc.model.evaluation
    if ev is None:
        return None
    limits = {lim.name: ureg.parse_units(lim.unit) for lim in catalog.ROBOT_LIMITS}
    limits = {k: u for k, u in limits.items() if k not in ctx.units and k not in goal_units}
    positions: dict[PathT, SourcePos] = {}
    draws = _draws(ctx.project, doc, ev, positions)
    base = {**ctx.units, **goal_units, **limits}
    aux_units: dict[str, pint.Unit] = {}
    for d in draws:
        if d.target == "draw":
            aux_units[d.name] = _draw_unit(ev.draw[d.name], d, {**base, **aux_units})
    require = _requirements(ctx, doc, ev, {**base, **aux_units}, positions)
    names = name_map(ctx.state_names, goal=list(goal_units))
    names.update({k: f"LIMITS.{k}" for k in limits})
    names.update({f"final({v})": f"s.{v}" for v in ctx.state_names})  # s is the end
    names["final(t)"] = "t"
    names["time_limit"] = "time_limit"
    metric_env = {**base, "time_limit": SECOND}
    metrics = tuple(
        _metric(ctx, doc, ("evaluation", "metrics", j), metric, metric_env, names)
        for j, metric in enumerate(ev.metrics)
    )
    settable = tuple(
        v.name
        for v in ctx.state.model.variables
        if v.observable and (q := variable_role(v)) is not None and q.settable
    )
    return EvaluationIR(
        tasks=ev.tasks,
        seed=ev.seed,
        time_limit=parse_quantity(ev.time_limit).si,
        draws=draws,
        require=require,
        metrics=metrics,
        settable=settable,
        positions=positions,
    )


def _draws(
    project: SpecProject,
    doc: Checked[m.ControlTask],
    ev: m.Evaluation,
    positions: dict[PathT, SourcePos],
) -> tuple[Draw, ...]:
    """Every draw of the auxiliary values, the initial state and the goal, in that order;
    each one's position is added to `positions`."""
    draws: list[Draw] = []
    sections: tuple[tuple[Target, dict[str, m.DrawSpec]], ...] = (
        ("draw", ev.draw),
        ("initial", ev.initial),
        ("goal", ev.goal),
    )
    for target, values in sections:
        for name, spec in values.items():
            path: PathT = ("evaluation", target, name)
            positions[path] = doc.raw.pos(path)
            draws.append(_draw(project, doc, name, target, spec, path))
    return tuple(draws)


def _draw(
    project: SpecProject,
    doc: Checked[m.ControlTask],
    name: str,
    target: Target,
    spec: m.DrawSpec,
    path: PathT,
) -> Draw:
    """One draw: an expression, or a uniform, normal or choice distribution in SI."""
    if isinstance(spec, str):
        return Draw(name, target, "expr", (), project.expr(doc, path), path)
    kind: DrawKind
    items: tuple[str | float, ...]
    if isinstance(spec, m.Uniform):
        kind, items = "uniform", spec.uniform
    elif isinstance(spec, m.Normal):
        kind, items = "normal", spec.normal
    else:
        kind, items = "choice", tuple(spec.choice)
    values = tuple(parse_quantity(q).si for q in items)
    return Draw(name, target, kind, values, None, path)


def _draw_unit(spec: m.DrawSpec, d: Draw, env: UnitEnv) -> pint.Unit:
    """The unit of an auxiliary draw: of its first value, or of its expression."""
    if isinstance(spec, m.Uniform):
        return parse_quantity(spec.uniform[0]).unit
    if isinstance(spec, m.Normal):
        return parse_quantity(spec.normal[0]).unit
    if isinstance(spec, m.Choice):
        return parse_quantity(spec.choice[0]).unit
    assert d.expr is not None
    unit = check_expr(d.expr, env).unit
    return unit if unit is not None else ureg.parse_units("dimensionless")


def _requirements(
    ctx: LowerContext,
    doc: Checked[m.ControlTask],
    ev: m.Evaluation,
    env: UnitEnv,
    positions: dict[PathT, SourcePos],
) -> tuple[ExprIR, ...]:
    """The conditions a drawn test task must meet, over the drawn values under their own
    names; each one's position is added to `positions`."""
    require = []
    for j in range(len(ev.require)):
        path: PathT = ("evaluation", "require", j)
        positions[path] = doc.raw.pos(path)
        names = {k: k for k in env}
        names.update({f"initial({v})": f"s0.{v}" for v in ctx.state_names})
        require.append(ctx.expr(doc, path, env, names))
    return tuple(require)


def _metric(
    ctx: LowerContext,
    doc: Checked[m.ControlTask],
    path: PathT,
    metric: m.Metric,
    env: UnitEnv,
    names: Mapping[str, str],
) -> MetricIR:
    """One metric: its value, and its optional value on failure and lower bound."""

    def part(key: str, given: str | None) -> ExprIR | None:
        if given is None:
            return None
        return ctx.expr(doc, (*path, key), env, names)

    expr = part("expr", metric.expr)
    assert expr is not None
    return MetricIR(
        metric.name,
        metric.unit,
        si_factor(parse_unit(metric.unit)),
        expr,
        part("on_failure", metric.on_failure),
        part("lower_bound", metric.lower_bound),
    )
