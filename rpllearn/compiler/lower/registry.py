"""The lowerer of each document kind, by the model type it lowers.

A project holds any number of documents of these kinds, and each is lowered on its own into
one record of a tuple field of :class:`~rpllearn.compiler.ir.ProjectIR`. The other kinds are
lowered with what they belong to: the one StateVariables document first (its units are the
context of every expression, :mod:`.state`), a DistributionParameters document with each
distribution of it (:mod:`.distributions`), and Robot and World together (:mod:`.robot`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, Generic, TypeVar

from pydantic import BaseModel

from rpllearn.compiler.lower.context import LowerContext
from rpllearn.compiler.lower.distributions import lower_distribution
from rpllearn.compiler.lower.experience import lower_class
from rpllearn.compiler.lower.features import lower_language
from rpllearn.compiler.lower.learning import lower_element, lower_problem
from rpllearn.compiler.lower.task import lower_task
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked

__all__ = ["LOWERERS", "DocumentLowerer", "lower_documents"]

M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class DocumentLowerer(Generic[M]):
    """How the documents of one kind are lowered, and where their records go."""

    field: str  # the ProjectIR field holding the records, in spec order
    lower: Callable[[LowerContext, Checked[M]], object]
    # False for documents whose expressions never run on recorded experiences, so that
    # they do not make abstraction gather initial or final values.
    on_experiences: bool = True


#: The lowerer of each kind, in lowering order.
LOWERERS: Final[Mapping[type[BaseModel], DocumentLowerer[Any]]] = MappingProxyType(
    {
        m.FeatureLanguage: DocumentLowerer("languages", lower_language),
        m.ExperienceClass: DocumentLowerer("classes", lower_class),
        m.Distribution: DocumentLowerer("distributions", lower_distribution),
        m.ControlTask: DocumentLowerer("tasks", lower_task, on_experiences=False),
        m.LearningElement: DocumentLowerer("elements", lower_element),
        m.LearningProblem: DocumentLowerer("problems", lower_problem),
    }
)


def lower_documents(ctx: LowerContext) -> dict[str, Any]:
    """The records of every document of a registered kind, by the ProjectIR field they fill.

    Typed loosely because each field holds the records of its own kind: the values are
    passed on as the keyword arguments of ProjectIR.
    """
    fields: dict[str, Any] = {}
    for kind, lowerer in LOWERERS.items():
        with ctx.evaluated_on_experiences(lowerer.on_experiences):
            docs = ctx.project.of_kind(kind).values()
            fields[lowerer.field] = tuple(lowerer.lower(ctx, doc) for doc in docs)
    return fields
