"""Checks of `LearningElement` and `LearningProblem` documents.

A learning element's system, activation and learning function are closed sets of the
models (a value outside them is reported when the document is validated); here its
hidden layers are positive, and with system SNNS its activation and learning function are
ones SNNS has (its net is written as an SNNS network file). A learning problem learns a
mapping `inputs -> outputs` of an abstraction of its experience class, with a distribution
of the class's parameters, a selection over the abstraction's elements, a learning element
of matching sizes, and inputs the learned routine can compute from the state and its task's
goal.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.expr import names_used
from rpllearn.spec.models.learning import SNNS_ACT_FUNCS, SNNS_LEARNING_FUNCTIONS
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.units import UnitEnv

__all__ = ["check_learning_element", "check_learning_problem"]

_SELECTION: PathT = ("experiences", "selection")


def check_learning_element(ctx: CheckContext, doc: Checked[m.LearningElement]) -> None:
    """The hidden layers of a learning element have units."""
    le = doc.model
    hidden = le.hidden_units if isinstance(le.hidden_units, list) else [le.hidden_units]
    if not hidden or any(h < 1 for h in hidden):
        ctx.err(doc, "E060", "hidden units must be positive", ("hidden_units",))
    if le.system == "SNNS":
        _snns(ctx, doc)


def _snns(ctx: CheckContext, doc: Checked[m.LearningElement]) -> None:
    """System SNNS writes the net as an SNNS network file: its activation and learning
    function must be ones SNNS has."""
    le = doc.model
    if le.activation not in SNNS_ACT_FUNCS:
        ctx.err(
            doc,
            "E061",
            f"system SNNS has no activation '{le.activation}' "
            f"(one of: {', '.join(SNNS_ACT_FUNCS)}); use one of them or system torch",
            ("activation",),
        )
    function = le.learning_function.name
    if function not in SNNS_LEARNING_FUNCTIONS:
        ctx.err(
            doc,
            "E061",
            f"system SNNS has no learning function '{function}' "
            f"(one of: {', '.join(SNNS_LEARNING_FUNCTIONS)}); use one of them or system torch",
            ("learning_function", "name"),
        )


def check_learning_problem(ctx: CheckContext, doc: Checked[m.LearningProblem]) -> None:
    """Every check of one learning problem."""
    lp = doc.model
    task = ctx.ref(doc, ("control_task",), lp.control_task, m.ControlTask)
    le = ctx.ref(doc, ("learning_element",), lp.learning_element, m.LearningElement)
    exp = lp.experiences
    cls = ctx.ref(doc, ("experiences", "class"), exp.experience_class, m.ExperienceClass)
    if cls is None:
        return
    abstractions = {a.name: a for a in cls.model.abstractions}
    ab = abstractions.get(exp.abstraction)
    if ab is None:
        hint = did_you_mean(exp.abstraction, abstractions)
        ctx.err(
            doc,
            "E021",
            f"'{cls.name}' has no abstraction '{exp.abstraction}'{hint}",
            ("experiences", "abstraction"),
        )
        return
    if exp.distribution is not None:
        _distribution(ctx, doc, exp.distribution, cls)
    _sizes(ctx, doc, ab, le)
    if cls.model.feature_language not in ctx.features:
        return  # the class's unresolved feature language is reported already
    _selection(ctx, doc, ab, ctx.features[cls.model.feature_language])
    if task is not None:
        _routine_inputs(ctx, doc, task.model, ab, cls.model.feature_language)


def _distribution(
    ctx: CheckContext, doc: Checked[Any], name: str, cls: Checked[m.ExperienceClass]
) -> None:
    """The problem's distribution is one of the class's parameters."""
    dist = ctx.ref(doc, ("experiences", "distribution"), name, m.Distribution)
    if dist is not None and dist.model.of != cls.model.parameters:
        ctx.err(
            doc,
            "E022",
            f"distribution '{dist.name}' is of '{dist.model.of}', but '{cls.name}' "
            f"is parameterized by '{cls.model.parameters}'",
            ("experiences", "distribution"),
        )


def _sizes(
    ctx: CheckContext,
    doc: Checked[Any],
    ab: m.Abstraction,
    le: Checked[m.LearningElement] | None,
) -> None:
    """The abstraction has outputs, and as many inputs and outputs as the element says."""
    if not ab.outputs:
        ctx.err(
            doc,
            "E060",
            f"abstraction '{ab.name}' is a tuple; learning needs inputs -> outputs",
            ("experiences", "abstraction"),
        )
    if le is None:
        return
    for attr, got in (("inputs", len(ab.inputs)), ("outputs", len(ab.outputs))):
        declared = getattr(le.model, attr)
        if declared is not None and declared != got:
            ctx.err(
                doc,
                "E060",
                f"learning element '{le.name}' declares {declared} {attr}, but abstraction "
                f"'{ab.name}' gives {got}",
                ("learning_element",),
            )


def _selection(
    ctx: CheckContext,
    doc: Checked[m.LearningProblem],
    ab: m.Abstraction,
    features: UnitEnv,
) -> None:
    """The selection reads the abstraction's elements; its cells divide the inputs."""
    elements = [*ab.inputs, *ab.outputs, *ab.keep]
    eunits = {e: features.get(e, ctx.units.get(e)) for e in elements}
    env = {k: v for k, v in eunits.items() if v is not None}
    sel = doc.model.experiences.selection
    not_element = f"'{{name}}' is not an element of abstraction '{ab.name}'"
    if sel.where is not None:
        ctx.expression(
            doc,
            (*_SELECTION, "where"),
            sel.where,
            env,
            condition=True,
            allowed=elements,
            unknown_code="E062",
            unknown_msg=not_element,
        )
    if sel.most_efficient is None:
        return
    me = sel.most_efficient
    if me.by not in elements:
        ctx.err(
            doc,
            "E062",
            not_element.format(name=me.by),
            (*_SELECTION, "most_efficient", "by"),
        )
    for name, text in me.cells.items():
        cpath: PathT = (*_SELECTION, "most_efficient", "cells", name)
        if name not in ab.inputs:
            ctx.err(
                doc,
                "E062",
                f"cells divide the inputs of '{ab.name}'; '{name}' is not one",
                cpath,
                key=True,
            )
        elif env.get(name) is not None:
            q = ctx.quantity(doc, text, cpath, env[name])
            if q is not None and q.value <= 0:
                ctx.err(doc, "E051", f"cell size '{text}' must be positive", cpath)


def _routine_inputs(
    ctx: CheckContext, doc: Checked[Any], task: m.ControlTask, ab: m.Abstraction, language: str
) -> None:
    """A learned routine computes its inputs from the current state and the task's goal."""
    bound = {g.binds for g in task.goal.values()}
    lang = ctx.p.of_kind(m.FeatureLanguage).get(language)
    if lang is None or not bound <= set(ctx.state):
        return  # an unknown language or goal variable is reported already
    feats = {f.name: i for i, f in enumerate(lang.model.features)}
    for el in ab.inputs:
        if el not in feats:
            continue
        missing = sorted(_goal_needs(ctx, lang, el, feats) - bound)
        if missing:
            ctx.err(
                doc,
                "E060",
                f"input '{el}' of abstraction '{ab.name}' needs {', '.join(missing)} at the "
                f"goal, which control task '{task.name}' does not bind",
                ("control_task",),
            )


def _goal_needs(
    ctx: CheckContext, lang: Checked[m.FeatureLanguage], name: str, feats: Mapping[str, int]
) -> set[str]:
    """The state variables (and t, t_start) a feature reads, through the features it reads."""
    expr = ctx.p.exprs.get((lang.name, ("features", feats[name], "expr")))
    if expr is None:
        return set()
    needs: set[str] = set()
    for used in names_used(expr):
        if used in feats:
            needs |= _goal_needs(ctx, lang, used, feats)
        elif used in ctx.units or used in ("t", "t_start"):
            needs.add(used)
    return needs
