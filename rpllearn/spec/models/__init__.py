"""The document kinds of the spec language, as pydantic models.

Every model is frozen and rejects unknown keys. Numbers, integers and booleans are strict,
as in the JSON Schema: a YAML string such as `"3"` is refused where a number is expected
(an integer is a number, not a boolean or `3.0`). Expressions, units and quantities are
kept as strings here; `rpllearn.spec.check` parses and dimension-checks them so that
their errors can point into the string. A closed set of values (an activation, a failure
handler, ...) is a `Literal` of :mod:`rpllearn.catalog`, so the JSON Schema lists it.
"""

from __future__ import annotations

from rpllearn.catalog import CommandMode
from rpllearn.spec.models.base import Expr as Expr
from rpllearn.spec.models.base import Ident as Ident
from rpllearn.spec.models.base import QuantityText as QuantityText
from rpllearn.spec.models.base import Unit as Unit
from rpllearn.spec.models.base import _Model
from rpllearn.spec.models.experience import (
    Abstraction,
    CollectMethod,
    DetectMethod,
    Distribution,
    DistributionParameters,
    ExperienceClass,
    Failure,
    FromLog,
    GoToStep,
    ParameterSpec,
    PlanNode,
    RandomValues,
    Reflect,
    RestartPolicy,
    Systematic,
    ValueSpec,
)
from rpllearn.spec.models.learning import (
    ExperienceSet,
    LearningElement,
    LearningFunction,
    LearningProblem,
    MostEfficient,
    Selection,
)
from rpllearn.spec.models.state import (
    CompositeVariable,
    Feature,
    FeatureLanguage,
    StateVariable,
    StateVariables,
)
from rpllearn.spec.models.task import (
    Choice,
    ControlTask,
    DrawSpec,
    Evaluation,
    GoalVariable,
    Metric,
    Normal,
    Routine,
    RoutineStep,
    TaskCondition,
    Uniform,
)
from rpllearn.spec.models.world import Ball, Robot, World

__all__ = [
    "DOCUMENT_KINDS",
    "Abstraction",
    "Ball",
    "Choice",
    "CollectMethod",
    "CommandMode",
    "CompositeVariable",
    "ControlTask",
    "DetectMethod",
    "Distribution",
    "DistributionParameters",
    "Document",
    "DrawSpec",
    "Evaluation",
    "ExperienceClass",
    "ExperienceSet",
    "Failure",
    "Feature",
    "FeatureLanguage",
    "FromLog",
    "GoToStep",
    "GoalVariable",
    "LearningElement",
    "LearningFunction",
    "LearningProblem",
    "Metric",
    "MostEfficient",
    "Normal",
    "ParameterSpec",
    "PlanNode",
    "RandomValues",
    "Reflect",
    "RestartPolicy",
    "Robot",
    "Routine",
    "RoutineStep",
    "Selection",
    "StateVariable",
    "StateVariables",
    "Systematic",
    "TaskCondition",
    "Uniform",
    "ValueSpec",
    "World",
]

Document = (
    StateVariables
    | FeatureLanguage
    | ExperienceClass
    | DistributionParameters
    | Distribution
    | ControlTask
    | LearningElement
    | LearningProblem
    | Robot
    | World
)

DOCUMENT_KINDS: dict[str, type[_Model]] = {
    m.__name__: m
    for m in (
        StateVariables,
        FeatureLanguage,
        ExperienceClass,
        DistributionParameters,
        Distribution,
        ControlTask,
        LearningElement,
        LearningProblem,
        Robot,
        World,
    )
}
