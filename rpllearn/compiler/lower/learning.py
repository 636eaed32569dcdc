"""Lowering a LearningElement (the network and its training) and a LearningProblem (which
experiences train which element, and how they are selected)."""

from __future__ import annotations

from rpllearn.compiler.ir import LearningElementIR, LearningProblemIR, SelectionIR
from rpllearn.compiler.lower.context import LowerContext
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked, parse_quantity

__all__ = ["lower_element", "lower_problem"]


def lower_element(ctx: LowerContext, doc: Checked[m.LearningElement]) -> LearningElementIR:
    """The element with its learning function's settings spread out; one hidden layer's size
    may be written as a number."""
    le = doc.model
    lf = le.learning_function
    hidden = le.hidden_units if isinstance(le.hidden_units, list) else [le.hidden_units]
    return LearningElementIR(
        le.name,
        le.system,
        tuple(hidden),
        le.cycles,
        le.activation,
        lf.name,
        lf.delta0,
        lf.delta_max,
        lf.delta_min,
        lf.eta_minus,
        lf.eta_plus,
        lf.alpha,
        lf.learning_rate,
        le.validation_fraction,
        le.seed,
    )


def lower_problem(ctx: LowerContext, doc: Checked[m.LearningProblem]) -> LearningProblemIR:
    """The problem; its selection condition reads the abstraction's elements by name."""
    lp = doc.model
    exp = lp.experiences
    cls = ctx.project.get(m.ExperienceClass, exp.experience_class).model
    ab = next(a for a in cls.abstractions if a.name == exp.abstraction)
    features = ctx.feature_units(cls.feature_language)
    elements = [*ab.inputs, *ab.outputs, *ab.keep]
    env = {e: features.get(e, ctx.units.get(e)) for e in elements}
    env_units = {k: v for k, v in env.items() if v is not None}
    where = None
    if exp.selection.where is not None:
        names = {e: e for e in elements}
        where = ctx.expr(doc, ("experiences", "selection", "where"), env_units, names)
    me = exp.selection.most_efficient
    return LearningProblemIR(
        name=lp.name,
        control_task=lp.control_task,
        experience_class=exp.experience_class,
        abstraction=exp.abstraction,
        distribution=exp.distribution or cls.distribution,
        selection=SelectionIR(
            where=where,
            by=me.by if me else None,
            cells_si=tuple((n, parse_quantity(q).si) for n, q in me.cells.items()) if me else (),
        ),
        learning_element=lp.learning_element,
        passive=exp.passive,
    )
