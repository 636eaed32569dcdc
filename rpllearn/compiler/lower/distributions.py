"""Lowering a Distribution, with the DistributionParameters it draws: SI values and the groups
of parameters that vary together.

A DistributionParameters document is lowered as part of each distribution of it.
"""

from __future__ import annotations

from rpllearn.compiler.ir import DistributionIR, ParameterIR, ValuesIR
from rpllearn.compiler.lower.context import LowerContext
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked
from rpllearn.spec.units import parse_unit, si_factor

__all__ = ["lower_distribution", "lower_parameters"]


def lower_parameters(ctx: LowerContext, name: str) -> tuple[ParameterIR, ...]:
    """The parameters of the DistributionParameters document `name`, in SI."""
    doc = ctx.project.get(m.DistributionParameters, name)
    out = []
    for n, spec in doc.model.parameters.items():
        f = si_factor(parse_unit(spec.unit))
        out.append(
            ParameterIR(
                name=n,
                unit=spec.unit,
                si_factor=f,
                constant_si=None if spec.constant is None else spec.constant * f,
                range_si=None if spec.range is None else (spec.range[0] * f, spec.range[1] * f),
            )
        )
    return tuple(out)


def lower_distribution(ctx: LowerContext, doc: Checked[m.Distribution]) -> DistributionIR:
    """A distribution declared value by value, or taken from a log."""
    params = lower_parameters(ctx, doc.model.of)
    factors = {p.name: p.si_factor for p in params}
    if doc.model.from_log is not None:
        # one parameterization per logged episode: lists that vary together
        logged = ctx.project.log_values[doc.name]
        values = [
            ValuesIR(
                name,
                "list",
                values=tuple(v * factors[name] for v in vs),
                declared=vs,
                factor=factors[name],
            )
            for name, vs in logged.items()
        ]
        group = tuple(logged)
        return DistributionIR(doc.name, doc.model.of, params, tuple(values), (group,))
    declared = ctx.project.get(m.DistributionParameters, doc.model.of).model.parameters
    values = [
        # the parameter's own range is the default range of systematic and random values
        _values(name, spec, factors[name], declared[name].range)
        for name, spec in doc.model.values.items()
    ]
    return DistributionIR(doc.name, doc.model.of, params, tuple(values), _groups(doc.model))


def _values(name: str, spec: m.ValueSpec, f: float, own: tuple[float, float] | None) -> ValuesIR:
    """How one parameter varies: systematically, at random or through a list."""
    if spec.systematic is not None:
        r = spec.systematic.range or own
        assert r is not None  # the checker requires a range
        step = spec.systematic.step
        return ValuesIR(
            name,
            "systematic",
            lo=r[0] * f,
            hi=r[1] * f,
            step=step * f,
            declared=(r[0], r[1], step),
            factor=f,
        )
    if spec.random is not None:
        r = spec.random.range or own
        assert r is not None
        return ValuesIR(
            name,
            "random",
            lo=r[0] * f,
            hi=r[1] * f,
            n=spec.random.n,
            seed=spec.random.seed or 0,  # the checker requires a seed
            declared=(r[0], r[1]),
            factor=f,
        )
    assert spec.list is not None
    return ValuesIR(
        name,
        "list",
        values=tuple(v * f for v in spec.list),
        declared=tuple(spec.list),
        factor=f,
    )


def _groups(dist: m.Distribution) -> tuple[tuple[str, ...], ...]:
    """The groups of parameters that vary together (`joint`), each other one alone."""
    joint = {n: tuple(g) for g in dist.joint for n in g}
    groups: list[tuple[str, ...]] = []
    for name in dist.values:
        group = joint.get(name, (name,))
        if group not in groups:
            groups.append(group)
    return tuple(groups)
