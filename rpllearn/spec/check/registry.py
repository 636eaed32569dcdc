"""The checker of each document kind, by the model type it checks.

Each kind's checker (:mod:`.state`, :mod:`.features`, :mod:`.distributions`,
:mod:`.experience`, :mod:`.task`, :mod:`.learning`, :mod:`.robot`) checks one document at a
time against the shared :class:`~rpllearn.spec.context.CheckContext`. The order of
:data:`CHECKERS` is the order of checking: a kind is checked after the kinds whose units it
reads (the state's units are the context of every expression; experience classes read
feature languages and parameter sets).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, Generic, TypeVar

from pydantic import BaseModel

from rpllearn.diagnostics import Diagnostic
from rpllearn.spec import models as m
from rpllearn.spec.check.distributions import check_distribution, check_parameters
from rpllearn.spec.check.experience import check_experience_class
from rpllearn.spec.check.features import check_language
from rpllearn.spec.check.learning import check_learning_element, check_learning_problem
from rpllearn.spec.check.names import check_names, check_singletons
from rpllearn.spec.check.robot import check_robot, check_world
from rpllearn.spec.check.state import check_state
from rpllearn.spec.check.task import check_control_task
from rpllearn.spec.context import CheckContext
from rpllearn.spec.project import Checked

__all__ = ["CHECKERS", "DocumentChecker", "check_documents"]

M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class DocumentChecker(Generic[M]):
    """How the documents of one kind are checked."""

    check: Callable[[CheckContext, Checked[M]], None]
    # A kind the project holds one document of: only the first is checked (the others are
    # reported as E023).
    first_only: bool = False


#: The checker of each kind, in checking order.
CHECKERS: Final[Mapping[type[BaseModel], DocumentChecker[Any]]] = MappingProxyType(
    {
        m.StateVariables: DocumentChecker(check_state, first_only=True),
        m.FeatureLanguage: DocumentChecker(check_language),
        m.DistributionParameters: DocumentChecker(check_parameters),
        m.Distribution: DocumentChecker(check_distribution),
        m.ExperienceClass: DocumentChecker(check_experience_class),
        m.ControlTask: DocumentChecker(check_control_task),
        m.LearningElement: DocumentChecker(check_learning_element),
        m.LearningProblem: DocumentChecker(check_learning_problem),
        m.Robot: DocumentChecker(check_robot),
        m.World: DocumentChecker(check_world),
    }
)


def check_documents(ctx: CheckContext) -> list[Diagnostic]:
    """Check the project as a whole, then every document with the checker of its kind."""
    check_names(ctx)
    check_singletons(ctx)
    for kind, checker in CHECKERS.items():
        docs = list(ctx.p.of_kind(kind).values())
        for doc in docs[:1] if checker.first_only else docs:
            checker.check(ctx, doc)
    return ctx.diags
