"""The document kinds of the spec language, as pydantic models.

Every model is frozen and rejects unknown keys. Expressions, units and quantities are
kept as strings here; `rpllearn.spec.check` parses and dimension-checks them so that
their errors can point into the string. A closed set of values (an activation, a failure
handler, ...) is a `Literal` of :mod:`rpllearn.catalog`, so the JSON Schema lists it.
"""

from __future__ import annotations

import builtins
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from rpllearn import catalog
from rpllearn.catalog import CommandMode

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

Ident = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=64)]
Expr = Annotated[str, Field(min_length=1, max_length=4000)]
Unit = Annotated[str, Field(max_length=64)]
QuantityText = Annotated[str, Field(min_length=1, max_length=64)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _exactly_one(model: BaseModel, fields: tuple[str, ...]) -> None:
    given = [f for f in fields if getattr(model, f) is not None]
    if len(given) != 1:
        names = ", ".join(f"'{f}'" for f in fields)
        have = ", ".join(f"'{f}'" for f in given) or "none"
        raise ValueError(f"give exactly one of {names} (got {have})")


# --- state variables (paper 3.1) -------------------------------------------------------


class StateVariable(_Model):
    """A program variable with a physical meaning: `declare state vars`."""

    name: Ident
    meaning: str = Field(description="physical meaning, e.g. position(robot)")
    dim: str | None = Field(None, description="dimension/orientation: x, y, translational, ...")
    unit: Unit
    observable: bool = False
    controllable: bool = False
    bounds: tuple[float, float] | None = None
    description: str | None = None


class CompositeVariable(_Model):
    """A named tuple of scalar state variables, such as a 2-D position or a pose."""

    name: Ident
    meaning: str | None = None
    of: list[Ident] = Field(min_length=2)


class StateVariables(_Model):
    """The state variables with the percept and control signal vectors."""

    kind: Literal["StateVariables"]
    name: Ident
    description: str | None = None
    variables: list[StateVariable] = Field(min_length=1)
    composites: list[CompositeVariable] = []
    percept_vector: list[Ident] = Field(min_length=1)
    control_vector: list[Ident] = Field(min_length=1)


# --- feature language (3.2) ------------------------------------------------------------


class Feature(_Model):
    """A named feature: an expression over state variables, parameters and earlier features."""

    name: Ident
    expr: Expr
    unit: Unit
    description: str | None = None


class FeatureLanguage(_Model):
    """`define feature language`."""

    kind: Literal["FeatureLanguage"]
    name: Ident
    description: str | None = None
    features: list[Feature] = Field(min_length=1)


# --- experience classes (3.2) ----------------------------------------------------------


class Reflect(_Model):
    """The reflection factor: when `when` holds, the elements in `negate` change sign."""

    when: Expr
    negate: list[Ident] = Field(min_length=1)


class Abstraction(_Model):
    """A tuple, or a mapping `inputs -> outputs`, of state variables and features."""

    name: Ident
    inputs: list[Ident] = Field(min_length=1)
    outputs: list[Ident] = []
    keep: list[Ident] = Field(default=[], description="extra elements stored, e.g. time taken")
    reflect: Reflect | None = None


class Failure(_Model):
    """A failure condition of the detect method and its handler."""

    name: Ident
    when: Expr
    handler: catalog.FailureHandler


class RestartPolicy(_Model):
    """How a `restart` handler retries a lane: bounded attempts, perturbed start."""

    max_attempts: int = Field(3, ge=1, le=100)
    perturb: dict[Ident, QuantityText] = Field(
        default={}, description="parameter -> standard deviation of its perturbation"
    )


class DetectMethod(_Model):
    """The critic's part that recognises an episode: start, end, failures, informative."""

    parameters: list[Ident] = []
    start: Expr
    end: Expr
    failures: list[Failure] = []
    informative: Expr | None = None
    restart: RestartPolicy = RestartPolicy()


class GoToStep(_Model):
    """Reach a pose: in the simulator by teleport, or by driving there."""

    pose: dict[Ident, Expr] = Field(min_length=1)
    via: catalog.GoToVia = "teleport"
    tolerance: QuantityText = "0.05 m"


class PlanNode(_Model):
    """A node of a collect plan: exactly one of seq, go_to, drive, wait; or `until` alone.

    `until` ends a `drive` (its commands hold until the condition holds) or a `wait` (it ends
    at the condition or the duration, whichever comes first); alone, it waits for it.
    """

    seq: list[PlanNode] | None = None
    go_to: GoToStep | None = None
    drive: dict[Ident, Expr] | None = None
    wait: Expr | None = None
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


class ExperienceClass(_Model):
    """`def-experience-class`."""

    kind: Literal["ExperienceClass"]
    name: Ident
    description: str | None = None
    learning_tasks: list[Ident] = Field(min_length=1)
    feature_language: Ident
    parameters: Ident = Field(description="the DistributionParameters of this class")
    distribution: Ident = Field(description="the default distribution")
    abstractions: list[Abstraction] = Field(min_length=1)
    detect: DetectMethod
    collect: CollectMethod


# --- distributions ---------------------------------------------------------------------


class ParameterSpec(_Model):
    """A parameter of a distribution: a constant value or a range, with its unit."""

    constant: float | None = None
    range: tuple[float, float] | None = None
    unit: Unit = ""

    @model_validator(mode="after")
    def _constant_or_range(self) -> ParameterSpec:
        _exactly_one(self, ("constant", "range"))
        return self


class DistributionParameters(_Model):
    """`specify distribution parameters`."""

    kind: Literal["DistributionParameters"]
    name: Ident
    description: str | None = None
    parameters: dict[Ident, ParameterSpec] = Field(min_length=1)


class Systematic(_Model):
    """A grid over a range (the parameter's own range when omitted)."""

    range: tuple[float, float] | None = None
    step: float


class RandomValues(_Model):
    """`n` uniform samples in a range, reproducible through `seed`."""

    n: int
    seed: int | None = None
    range: tuple[float, float] | None = None


class ValueSpec(_Model):
    """How one parameter takes its values: systematic, random or a list."""

    systematic: Systematic | None = None
    random: RandomValues | None = None
    list: Annotated[builtins.list[float], Field(min_length=1)] | None = None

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
    name: Ident
    description: str | None = None
    of: Ident
    values: dict[Ident, ValueSpec] = {}
    joint: list[list[Ident]] = []
    from_log: FromLog | None = None

    @model_validator(mode="after")
    def _values_or_log(self) -> Distribution:
        if bool(self.values) == (self.from_log is not None):
            raise ValueError("give 'values' or 'from_log', one of them")
        if self.from_log is not None and self.joint:
            raise ValueError("the values of a log's episodes vary together: no 'joint' with it")
        return self


# --- control tasks, learning elements and problems (3.3) -------------------------------


class GoalVariable(_Model):
    """A goal parameter of a control task, bound to the state variable it fixes."""

    binds: Ident
    unit: Unit


class TaskCondition(_Model):
    """A named success or failure condition of a control task."""

    name: Ident
    when: Expr


class _RoutineBody(_Model):
    """What a routine is: exactly one of programmed, learned_from, outputs, sequence."""

    programmed: Ident | None = Field(
        None,
        description="a programmed routine rpllearn ships: "
        + ", ".join(catalog.PROGRAMMED_ROUTINES),
    )
    learned_from: list[Ident] | None = Field(
        None, description="learning problems whose learned routines realise the task"
    )
    outputs: dict[Ident, Expr] | None = Field(
        None,
        description="a routine written as expressions: command -> expression over the percepts, "
        "the goal, t and the routine's parameters (e.g. a proportional controller)",
    )
    sequence: list[RoutineStep] | None = Field(
        None, description="routines run one after the other, each until its `until` holds"
    )
    subtask: Ident | None = Field(
        None, description="the control task whose routines a programmed routine calls"
    )
    parameters: dict[Ident, QuantityText | float] = Field(
        default={},
        description="parameters of a programmed or expression routine, e.g. lookahead: 0.5 m",
    )

    @model_validator(mode="after")
    def _one_kind(self) -> _RoutineBody:
        _exactly_one(self, ("programmed", "learned_from", "outputs", "sequence"))
        return self


class RoutineStep(_RoutineBody):
    """A step of a sequence: a routine and the condition that ends it."""

    until: Expr | None = Field(
        None,
        description="condition over the percepts, the goal and t that ends this step; the "
        "step also ends when its routine is done (a turn at its heading, a curve at its end)",
    )


class Routine(_RoutineBody):
    """A routine realising a control task: programmed, learned, expressions or a sequence."""

    name: Ident


class Uniform(_Model):
    """Values drawn uniformly from [low, high]."""

    uniform: tuple[QuantityText | float, QuantityText | float]


class Normal(_Model):
    """Values drawn from a normal distribution: [mean, standard deviation]."""

    normal: tuple[QuantityText | float, QuantityText | float]


class Choice(_Model):
    """Values drawn with equal probability from a list."""

    choice: list[QuantityText | float] = Field(min_length=1)


#: How a test-task value is drawn: at random, or computed by an expression over the values
#: drawn before it (a quantity such as `0 m/s` is an expression too).
DrawSpec = Uniform | Normal | Choice | Expr


class Metric(_Model):
    """A number reported per test task: an expression over its final state and its goal."""

    name: Ident
    expr: Expr = Field(
        description="over the final state (state variables), initial(x), the goal, t, t_start, "
        "time_limit and the robot limits"
    )
    unit: Unit
    on_failure: Expr | None = Field(
        None,
        description="the value a failed task scores instead (e.g. time_limit for a time); by "
        "default a failed task scores `expr` at the state where it failed",
    )
    lower_bound: Expr | None = Field(
        None,
        description="a physical lower bound of the metric per task, over initial(x), the goal "
        "and the robot limits; the report shows each routine's ratio to it",
    )


class Evaluation(_Model):
    """How a control task is tested: the test tasks and what is measured of each."""

    tasks: int = Field(100, ge=1, le=100_000, description="number of test tasks")
    seed: int = Field(0, ge=0, description="seed of the test tasks and the simulator noise")
    time_limit: QuantityText = Field(description="a task not done by then counts as failed")
    draw: dict[Ident, DrawSpec] = Field(
        default={}, description="auxiliary values, drawn first (e.g. a distance and a bearing)"
    )
    initial: dict[Ident, DrawSpec] = Field(
        default={},
        description="initial state: settable state variable -> its values (pose, velocities); "
        "the others start at 0",
    )
    goal: dict[Ident, DrawSpec] = Field(
        default={}, description="goal parameter -> its values; every goal parameter needs one"
    )
    require: list[Expr] = Field(
        default=[],
        description="conditions every task must meet; a task that does not is drawn anew",
    )
    metrics: list[Metric] = Field(min_length=1)


class ControlTask(_Model):
    """`control task`: goal, control process, success and failure, routines, evaluation."""

    kind: Literal["ControlTask"]
    name: Ident
    description: str | None = None
    goal: dict[Ident, GoalVariable] = Field(min_length=1)
    percepts: list[Ident] = Field(
        default=[], description="control process: what its routines observe [default: all]"
    )
    controls: list[Ident] = Field(
        default=[], description="control process: what its routines command [default: all]"
    )
    success: list[TaskCondition] = Field(min_length=1)
    failure: list[TaskCondition] = []
    routines: list[Routine] = Field(min_length=1)
    evaluation: Evaluation | None = Field(
        None, description="how the task is tested by `rpllearn evaluate`"
    )


class LearningFunction(_Model):
    """The learning function and its parameters (SNNS Rprop by default)."""

    name: catalog.LearningFunctionName = "rprop"
    delta0: float = Field(0.1, gt=0)
    delta_max: float = Field(50.0, gt=0)
    delta_min: float = Field(1e-6, gt=0)
    eta_minus: float = Field(0.5, gt=0, lt=1)
    eta_plus: float = Field(1.2, gt=1)
    alpha: float = Field(0.0, ge=0, description="SNNS weight-decay exponent; 0 is off")
    learning_rate: float = Field(0.01, gt=0, description="for adam and sgd")


class LearningElement(_Model):
    """`learning element ... use system SNNS with parameters`."""

    kind: Literal["LearningElement"]
    name: Ident
    description: str | None = None
    system: catalog.LearningSystem = "torch"
    hidden_units: int | list[int] = 5
    cycles: int = Field(50, ge=1, le=1_000_000)
    activation: catalog.Activation = "logistic"
    learning_function: LearningFunction = LearningFunction()
    validation_fraction: float = Field(0.2, ge=0, lt=1)
    inputs: int | None = Field(None, description="if given, checked against the abstraction")
    outputs: int | None = None
    seed: int = 0


class MostEfficient(_Model):
    """Keep per cell of the abstract input space the experience minimising `by`."""

    by: Ident
    cells: dict[Ident, QuantityText] = Field(min_length=1)


class Selection(_Model):
    """Which stored abstract experiences a learning problem learns from."""

    where: Expr | None = None
    most_efficient: MostEfficient | None = None


class ExperienceSet(_Model):
    """The experiences of a learning problem: class, abstraction, distribution, selection."""

    experience_class: Ident = Field(alias="class")
    abstraction: Ident
    distribution: Ident | None = None
    selection: Selection = Selection()

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class LearningProblem(_Model):
    """`learning problem`: experiences and a learning element, for a control task."""

    kind: Literal["LearningProblem"]
    name: Ident
    description: str | None = None
    control_task: Ident
    experiences: ExperienceSet
    learning_element: Ident


# --- simulator -------------------------------------------------------------------------


class Robot(_Model):
    """Simulator parameters of a differential-drive robot (Pioneer I defaults)."""

    kind: Literal["Robot"]
    name: Ident
    description: str | None = None
    control_cycle: QuantityText = "0.1 s"
    wheel_base: QuantityText = "0.33 m"
    max_wheel_speed: QuantityText = "1.2 m/s"
    max_trans_accel: QuantityText = "1.5 m/s**2"
    max_rot_accel: QuantityText = "6 rad/s**2"
    command_latency: QuantityText = "0.1 s"
    actuation_noise: float = Field(0.02, ge=0, le=1)
    perception_noise_xy: QuantityText = "0.005 m"
    perception_noise_theta: QuantityText = "0.1 deg"
    perception_noise_v: QuantityText = "0.005 m/s"
    perception_noise_omega: QuantityText = "0.3 deg/s"
    trans_command: CommandMode = Field(
        "velocity",
        description="the translational command is a velocity set-point (under the acceleration "
        "limit) or an acceleration",
    )
    rot_command: CommandMode = Field(
        "velocity", description="the rotational command: a velocity set-point or an acceleration"
    )
    robot_radius: QuantityText = Field("0.25 m", description="the robot's extent, for the ball")
    kick_reach: QuantityText = Field(
        "0.12 m", description="a kick reaches a ball this far in front of the robot's edge"
    )
    kick_angle: QuantityText = Field(
        "30 deg", description="a kick reaches a ball within this bearing from the heading"
    )
    max_kick_speed: QuantityText = Field("3 m/s", description="the fastest kick")


class Ball(_Model):
    """The ball on the field: it rolls with friction, bounces off the field's edges, is
    pushed by the robot and kicked."""

    radius: QuantityText = "0.11 m"
    rolling_friction: QuantityText = Field("0.4 m/s**2", description="its deceleration")
    wall_restitution: float = Field(0.5, ge=0, le=1)
    perception_noise: QuantityText = Field(
        "0.02 m",
        description="standard deviation of its perceived position (and of its velocity, in m/s)",
    )


class World(_Model):
    """The field the robots drive on, and the ball on it (if any)."""

    kind: Literal["World"]
    name: Ident
    description: str | None = None
    x_range: tuple[QuantityText, QuantityText] = ("-6 m", "6 m")
    y_range: tuple[QuantityText, QuantityText] = ("-4 m", "4 m")
    ball: Ball | None = None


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
