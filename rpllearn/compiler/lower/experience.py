"""Lowering an ExperienceClass: its abstractions, how episodes are detected and the plan that
collects them."""

from __future__ import annotations

from rpllearn.compiler.ir import (
    AbstractionIR,
    DetectIR,
    ElementIR,
    ExperienceClassIR,
    FailureIR,
    PlanIR,
)
from rpllearn.compiler.lower.context import LowerContext, name_map
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked, PathT, parse_quantity
from rpllearn.spec.units import UnitEnv, si_factor

__all__ = ["lower_class", "lower_plan"]


def lower_class(ctx: LowerContext, doc: Checked[m.ExperienceClass]) -> ExperienceClassIR:
    """The class; its parameters' units are those of the DistributionParameters it names."""
    cls = doc.model
    features = ctx.feature_units(cls.feature_language)
    punits = ctx.param_units(cls.parameters)
    abstractions = tuple(
        _abstraction(ctx, doc, i, ab, features) for i, ab in enumerate(cls.abstractions)
    )
    return ExperienceClassIR(
        name=cls.name,
        learning_tasks=tuple(cls.learning_tasks),
        language=cls.feature_language,
        parameters=cls.parameters,
        distribution=cls.distribution,
        abstractions=abstractions,
        detect=_detect(ctx, doc, punits),
        plan=lower_plan(ctx, doc, cls.collect.plan, ("collect", "plan"), punits),
    )


def _abstraction(
    ctx: LowerContext,
    doc: Checked[m.ExperienceClass],
    i: int,
    ab: m.Abstraction,
    features: UnitEnv,
) -> AbstractionIR:
    """One abstraction; its reflection condition reads the state and the features."""
    elements = tuple(_element(ctx, e, features) for e in (*ab.inputs, *ab.outputs, *ab.keep))
    reflect = None
    if ab.reflect is not None:
        env = {**ctx.units, **features}
        names = name_map(ctx.state_names, features=list(features))
        reflect = ctx.expr(doc, ("abstractions", i, "reflect", "when"), env, names)
    return AbstractionIR(
        ab.name,
        tuple(ab.inputs),
        tuple(ab.outputs),
        tuple(ab.keep),
        elements,
        reflect,
        tuple(ab.reflect.negate) if ab.reflect else (),
    )


def _element(ctx: LowerContext, name: str, features: UnitEnv) -> ElementIR:
    """An abstraction element: a feature of the class's language, or a state variable."""
    if name in features:
        u = features[name]
        text = ctx.feature_unit_text(name)
        return ElementIR(name, text, si_factor(u), "feature")
    var = next(v for v in ctx.state.model.variables if v.name == name)
    return ElementIR(name, var.unit, si_factor(ctx.units[name]), "state")


def _detect(ctx: LowerContext, doc: Checked[m.ExperienceClass], punits: UnitEnv) -> DetectIR:
    """Episode start, end, failures and informativeness: conditions over the state and the
    detection's own parameters."""
    det = doc.model.detect
    env = {**ctx.units, **{n: punits[n] for n in det.parameters}}
    names = name_map(ctx.state_names, params=det.parameters)
    failures = tuple(
        FailureIR(f.name, ctx.expr(doc, ("detect", "failures", j, "when"), env, names), f.handler)
        for j, f in enumerate(det.failures)
    )
    return DetectIR(
        parameters=tuple(det.parameters),
        start=ctx.expr(doc, ("detect", "start"), env, names),
        end=ctx.expr(doc, ("detect", "end"), env, names),
        failures=failures,
        informative=(
            ctx.expr(doc, ("detect", "informative"), env, names)
            if det.informative is not None
            else None
        ),
        max_attempts=det.restart.max_attempts,
        perturb_si=tuple((n, parse_quantity(q).si) for n, q in det.restart.perturb.items()),
    )


def lower_plan(
    ctx: LowerContext,
    doc: Checked[m.ExperienceClass],
    node: m.PlanNode,
    path: PathT,
    punits: UnitEnv,
) -> PlanIR:
    """A collect plan node; bindings and durations read only the parameters, `until` also
    the state."""
    names = name_map((), params=list(punits))
    env = dict(punits)
    if node.seq is not None:
        children = tuple(
            lower_plan(ctx, doc, c, (*path, "seq", i), punits) for i, c in enumerate(node.seq)
        )
        return PlanIR("seq", children=children)
    if node.go_to is not None:
        bindings = tuple(
            (var, ctx.expr(doc, (*path, "go_to", "pose", var), env, names))
            for var in node.go_to.pose
        )
        return PlanIR(
            "go_to",
            bindings=bindings,
            via=node.go_to.via,
            tolerance_si=parse_quantity(node.go_to.tolerance).si,
        )
    until = None
    if node.until is not None:
        uenv = {**ctx.units, **punits}
        unames = name_map(ctx.state_names, params=list(punits))
        until = ctx.expr(doc, (*path, "until"), uenv, unames)
    if node.drive is not None:
        bindings = tuple(
            (var, ctx.expr(doc, (*path, "drive", var), env, names)) for var in node.drive
        )
        return PlanIR("drive", bindings=bindings, until=until)
    duration = None
    if node.wait is not None:
        duration = ctx.expr(doc, (*path, "wait"), env, names)
    return PlanIR("wait", duration=duration, until=until)
