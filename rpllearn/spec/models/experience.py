"""The experience classes and the distributions of their parameters."""

from __future__ import annotations

import builtins
from typing import Annotated, Literal

from pydantic import Field, StrictFloat, StrictInt, model_validator

from rpllearn import catalog
from rpllearn.spec.models.base import Expr, Ident, QuantityText, Unit, _exactly_one, _Model

__all__ = [
    "Abstraction",
    "CollectMethod",
    "DetectMethod",
    "Distribution",
    "DistributionParameters",
    "ExperienceClass",
    "Failure",
    "FromLog",
    "GoToStep",
    "ParameterSpec",
    "PlanNode",
    "RandomValues",
    "Reflect",
    "RestartPolicy",
    "Systematic",
    "ValueSpec",
]


# --- experience classes (3.2) ----------------------------------------------------------


class Reflect(_Model):
    """The reflection factor: when `when` holds, the elements in `negate` change sign."""

    when: Expr
    """the condition under which the experience is reflected"""
    negate: list[Ident] = Field(min_length=1)
    """the elements of the abstraction that change sign"""


class Abstraction(_Model):
    """A tuple, or a mapping `inputs -> outputs`, of state variables and features."""

    name: Ident
    """the abstraction's name, unique in its class"""
    inputs: list[Ident] = Field(min_length=1)
    """state variables and features the learned function reads"""
    outputs: list[Ident] = Field(default=[])
    """state variables and features it predicts (empty: a tuple, not a mapping)"""
    keep: list[Ident] = Field(default=[], description="extra elements stored, e.g. time taken")
    reflect: Reflect | None = None
    """the reflection factor, if the abstraction has a symmetry"""


class Failure(_Model):
    """A failure condition of the detect method and its handler."""

    name: Ident
    """the failure's name, stored with a failed episode"""
    when: Expr
    """the condition that makes the episode fail"""
    handler: catalog.FailureHandler
    """restart the episode from a perturbed start, or abort it"""


class RestartPolicy(_Model):
    """How a `restart` handler retries a lane: bounded attempts, perturbed start."""

    max_attempts: StrictInt = Field(3, ge=1, le=100)
    """how often a lane is restarted before the episode counts as failed"""
    perturb: dict[Ident, QuantityText] = Field(
        default={}, description="parameter -> standard deviation of its perturbation"
    )


class DetectMethod(_Model):
    """The critic's part that recognises an episode: start, end, failures, informative."""

    parameters: list[Ident] = Field(default=[])
    """the distribution parameters the conditions read"""
    start: Expr
    """the condition that starts an episode"""
    end: Expr
    """the condition that ends it successfully"""
    failures: list[Failure] = Field(default=[])
    """the conditions that end it as failed, with their handlers"""
    informative: Expr | None = None
    """a condition over the final state: only the episodes for which it holds are
    abstracted and learned from [default: every episode that succeeded]"""
    restart: RestartPolicy = RestartPolicy()
    """how a `restart` handler retries"""


class GoToStep(_Model):
    """Reach a pose: in the simulator by teleport, or by driving there."""

    pose: dict[Ident, Expr] = Field(min_length=1)
    """state variable -> the expression of its target value"""
    via: catalog.GoToVia = "teleport"
    """teleport the robot there (simulator only), or drive there with a routine (it steers
    by velocity commands: a robot commanded by accelerations is teleported)"""
    tolerance: QuantityText = "0.05 m"
    """how close driving there must come"""


class PlanNode(_Model):
    """A node of a collect plan: exactly one of seq, go_to, drive, wait; or `until` alone.

    `until` ends a `drive` (its commands hold until the condition holds) or a `wait` (it ends
    at the condition or the duration, whichever comes first); alone, it waits for it.
    """

    seq: list[PlanNode] | None = None
    """steps run one after the other"""
    go_to: GoToStep | None = None
    """reach a pose"""
    drive: dict[Ident, Expr] | None = None
    """controllable variable -> expression of its command, held until the step ends"""
    wait: Expr | None = None
    """a duration to wait: it ends at the first control cycle at or after it (a duration
    between two cycles is waited up to the next)"""
    until: Expr | None = Field(
        None, description="a condition over the state, the parameters and t that ends the step"
    )

    @model_validator(mode="after")
    def _one_step(self) -> PlanNode:
        if self.until is not None and self.seq is None and self.go_to is None:
            if self.drive is not None and self.wait is not None:
                raise ValueError("give 'drive' or 'wait' with 'until', not both")
            return self
        _exactly_one(self, ("seq", "go_to", "drive", "wait"))
        if self.until is not None:
            raise ValueError("'until' ends a 'drive' or a 'wait' (or waits alone)")
        return self


class CollectMethod(_Model):
    """The performance element's plan that makes one experience."""

    plan: PlanNode
    """the plan's root step"""


class ExperienceClass(_Model):
    """`def-experience-class`."""

    kind: Literal["ExperienceClass"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    learning_tasks: list[Ident] = Field(min_length=1)
    """the control tasks its experiences are collected for"""
    feature_language: Ident
    """the FeatureLanguage its abstractions read"""
    parameters: Ident = Field(description="the DistributionParameters of this class")
    distribution: Ident = Field(description="the default distribution")
    abstractions: list[Abstraction] = Field(min_length=1)
    """the abstractions of every informative episode (computed from its raw steps)"""
    detect: DetectMethod
    """how an episode is recognised"""
    collect: CollectMethod
    """how an episode is made"""


# --- distributions ---------------------------------------------------------------------


class ParameterSpec(_Model):
    """A parameter of a distribution: a constant value or a range, with its unit."""

    constant: StrictFloat | None = None
    """the parameter's one value, in `unit`"""
    range: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in `unit`: the values a distribution may give it"""
    unit: Unit = ""
    """the unit of `constant` and `range` (empty: a plain number)"""

    @model_validator(mode="after")
    def _constant_or_range(self) -> ParameterSpec:
        _exactly_one(self, ("constant", "range"))
        return self


class DistributionParameters(_Model):
    """`specify distribution parameters`."""

    kind: Literal["DistributionParameters"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    parameters: dict[Ident, ParameterSpec] = Field(min_length=1)
    """parameter name -> its constant value or range"""


class Systematic(_Model):
    """A grid over a range (the parameter's own range when omitted): low, low + step, ...,
    every value up to high; where the step does not divide the range, the grid ends below
    high (`[-60, 60]` by 7 ends at 59)."""

    range: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in the parameter's unit [default: the parameter's range]"""
    step: StrictFloat
    """the grid spacing, in the parameter's unit"""


class RandomValues(_Model):
    """`n` uniform samples in a range, reproducible through `seed`."""

    n: StrictInt
    """how many values"""
    # Optional to pydantic so that the checker says where a seed is missing (E052).
    seed: StrictInt | None = Field(None, json_schema_extra={"x-required": True})
    """the seed the values are drawn with"""
    range: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in the parameter's unit [default: the parameter's range]"""


class ValueSpec(_Model):
    """How one parameter takes its values: systematic, random or a list."""

    systematic: Systematic | None = None
    """a grid"""
    random: RandomValues | None = None
    """uniform random values"""
    list: Annotated[builtins.list[StrictFloat], Field(min_length=1)] | None = None
    """the values, in the parameter's unit"""

    @model_validator(mode="after")
    def _one_kind(self) -> ValueSpec:
        _exactly_one(self, ("systematic", "random", "list"))
        return self


class FromLog(_Model):
    """Parameterizations taken from a recorded stream: one per logged episode."""

    file: str = Field(
        min_length=1,
        description="a log (JSON Lines, or the paper's format), relative to this spec file",
    )
    values: dict[Ident, Expr] = Field(
        min_length=1,
        description="parameter -> expression over initial(x) and final(x) of the logged "
        "variables, e.g. x_s: initial(x)",
    )


class Distribution(_Model):
    """`declare distribution ... of type ...`: cross product, with joint groups zipped; or
    the parameterizations of logged episodes (`from_log`)."""

    kind: Literal["Distribution"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    of: Ident
    """the DistributionParameters it gives values"""
    values: dict[Ident, ValueSpec] = Field(default={})
    """ranged parameter -> its values; the distribution is their cross product"""
    joint: list[list[Ident]] = Field(default=[])
    """groups of parameters whose values are zipped instead of crossed"""
    from_log: FromLog | None = None
    """take the parameterizations from a log instead"""

    @model_validator(mode="after")
    def _values_or_log(self) -> Distribution:
        if bool(self.values) == (self.from_log is not None):
            raise ValueError("give 'values' or 'from_log', one of them")
        if self.from_log is not None and self.joint:
            raise ValueError("the values of a log's episodes vary together: no 'joint' with it")
        return self
