"""The learning elements and the learning problems."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Final, Literal

from pydantic import ConfigDict, Field, StrictBool, StrictFloat, StrictInt

from rpllearn import catalog
from rpllearn.spec.models.base import Expr, Ident, QuantityText, _Model

__all__ = [
    "SNNS_ACT_FUNCS",
    "SNNS_LEARNING_FUNCTIONS",
    "ExperienceSet",
    "LearningElement",
    "LearningFunction",
    "LearningProblem",
    "MostEfficient",
    "Selection",
]


# --- learning elements and problems (3.3) ----------------------------------------------

#: The SNNS activation function of each hidden-layer activation SNNS has (system SNNS).
SNNS_ACT_FUNCS: Final[Mapping[catalog.Activation, str]] = MappingProxyType(
    {"logistic": "Act_Logistic", "tanh": "Act_TanH"}
)
#: The SNNS learning function of each learning function SNNS has (system SNNS).
SNNS_LEARNING_FUNCTIONS: Final[Mapping[catalog.LearningFunctionName, str]] = MappingProxyType(
    {"rprop": "Rprop", "sgd": "Std_Backpropagation"}
)


class LearningFunction(_Model):
    """The learning function and its parameters (SNNS Rprop by default)."""

    name: catalog.LearningFunctionName = "rprop"
    """the learning function"""
    delta0: StrictFloat = Field(0.1, gt=0)
    """Rprop's initial step size"""
    delta_max: StrictFloat = Field(50.0, gt=0)
    """Rprop's largest step size"""
    delta_min: StrictFloat = Field(1e-6, gt=0)
    """Rprop's smallest step size"""
    eta_minus: StrictFloat = Field(0.5, gt=0, lt=1)
    """Rprop's step decrease factor"""
    eta_plus: StrictFloat = Field(1.2, gt=1)
    """Rprop's step increase factor"""
    alpha: StrictFloat = Field(0.0, ge=0, description="SNNS weight-decay exponent; 0 is off")
    learning_rate: StrictFloat = Field(0.01, gt=0, description="for adam and sgd")


class LearningElement(_Model):
    """`learning element ... use system SNNS with parameters`."""

    kind: Literal["LearningElement"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    system: catalog.LearningSystem = "torch"
    """the paper's name for the trainer: `torch` and `SNNS` both train with rpllearn's
    trainer, which follows SNNS (its weight initialisation, Rprop and weight decay), and
    each model's artifact records it; with `SNNS`, `rpllearn learn` also writes the net as
    an SNNS network file `<problem>.net` (SNNS and JavaNNS load it) with its input and
    output normalisation in `<problem>.norm.json`, so the activation must be logistic or
    tanh and the learning function rprop or sgd"""
    hidden_units: StrictInt | list[StrictInt] = 5
    """the hidden layer's size, or the sizes of several hidden layers"""
    cycles: StrictInt = Field(50, ge=1, le=1_000_000)
    """training epochs"""
    activation: catalog.Activation = "logistic"
    """the hidden layers' activation function"""
    learning_function: LearningFunction = LearningFunction()
    """the learning function and its parameters"""
    validation_fraction: StrictFloat = Field(0.2, ge=0, lt=1)
    """the part of the experiences held out to validate the net"""
    inputs: StrictInt | None = Field(None, description="if given, checked against the abstraction")
    outputs: StrictInt | None = None
    """if given, checked against the abstraction"""
    seed: StrictInt = 0
    """the seed of the initial weights and the validation split"""


class MostEfficient(_Model):
    """Keep per cell of the abstract input space the experience minimising `by`."""

    by: Ident
    """the element of the abstraction to minimise (e.g. the time taken)"""
    cells: dict[Ident, QuantityText] = Field(min_length=1)
    """input element -> the cell size along it"""


class Selection(_Model):
    """Which abstract experiences a learning problem learns from."""

    where: Expr | None = None
    """a condition over the elements of the abstraction"""
    most_efficient: MostEfficient | None = None
    """keep the best experience per cell of the input space"""


class ExperienceSet(_Model):
    """The experiences of a learning problem: class, abstraction, distribution, selection."""

    experience_class: Ident = Field(alias="class")
    """the ExperienceClass the experiences come from"""
    abstraction: Ident
    """the abstraction of that class to learn from"""
    distribution: Ident | None = None
    """the Distribution whose experiences are used [default: the class's]"""
    passive: StrictBool = False
    """also learn from the class's passive runs: the episodes its critic recognised in
    recorded streams (`rpllearn collect --passive`), which are of no distribution"""
    selection: Selection = Selection()
    """which of the stored experiences to use"""

    model_config = ConfigDict(
        extra="forbid", frozen=True, populate_by_name=True, use_attribute_docstrings=True
    )


class LearningProblem(_Model):
    """`learning problem`: experiences and a learning element, for a control task."""

    kind: Literal["LearningProblem"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    control_task: Ident
    """the ControlTask the learned routine realises"""
    experiences: ExperienceSet
    """what it learns from"""
    learning_element: Ident
    """the LearningElement that learns"""
