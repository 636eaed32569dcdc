"""The document kinds of the spec language, as pydantic models.

Every model is frozen and rejects unknown keys. Numbers, integers and booleans are strict,
as in the JSON Schema: a YAML string such as `"3"` is refused where a number is expected
(an integer is a number, not a boolean or `3.0`). Expressions, units and quantities are
kept as strings here; `rpllearn.spec.check` parses and dimension-checks them so that
their errors can point into the string. A closed set of values (an activation, a failure
handler, ...) is a `Literal` of :mod:`rpllearn.catalog`, so the JSON Schema lists it.
"""

from __future__ import annotations

import builtins
from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    model_validator,
)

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
    # A field's docstring is its description (in the JSON Schema and the reference).
    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)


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
    """the variable's name, used in every expression"""
    meaning: str = Field(description="physical meaning, e.g. position(robot)")
    dim: str | None = Field(None, description="dimension/orientation: x, y, translational, ...")
    unit: Unit
    """the unit the spec writes the variable's values in (any unit of the meaning's dimension)"""
    observable: StrictBool = False
    """the routines and the critic perceive it"""
    controllable: StrictBool = False
    """the routines command it"""
    bounds: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in `unit`: the values a learned routine's commands are clipped to"""
    description: str | None = None
    """free text"""


class CompositeVariable(_Model):
    """A named tuple of scalar state variables, such as a 2-D position or a pose."""

    name: Ident
    """the composite's name"""
    meaning: str | None = None
    """its physical meaning, e.g. pose(robot)"""
    of: list[Ident] = Field(min_length=2)
    """the scalar state variables it is made of, in order"""


class StateVariables(_Model):
    """The state variables with the percept and control signal vectors."""

    kind: Literal["StateVariables"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    variables: list[StateVariable] = Field(min_length=1)
    """the state variables"""
    composites: list[CompositeVariable] = []
    """named tuples of state variables (a 2-D position, a pose): their names are taken and
    their parts must be state variables; no other document reads them"""
    percept_vector: list[Ident] = Field(min_length=1)
    """the observable variables the simulator reports each control cycle"""
    control_vector: list[Ident] = Field(min_length=1)
    """the controllable variables a routine sets each control cycle"""


# --- feature language (3.2) ------------------------------------------------------------


class Feature(_Model):
    """A named feature: an expression over state variables, parameters and earlier features."""

    name: Ident
    """the feature's name"""
    expr: Expr
    """an expression over the state variables, the parameters, t, t_start and earlier features"""
    unit: Unit
    """the unit the feature is stored in; it must fit the expression's dimension"""
    description: str | None = None
    """free text"""


class FeatureLanguage(_Model):
    """`define feature language`."""

    kind: Literal["FeatureLanguage"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    features: list[Feature] = Field(min_length=1)
    """the features, each may read the ones before it"""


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
    outputs: list[Ident] = []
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

    parameters: list[Ident] = []
    """the distribution parameters the conditions read"""
    start: Expr
    """the condition that starts an episode"""
    end: Expr
    """the condition that ends it successfully"""
    failures: list[Failure] = []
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
    """teleport the robot there (simulator only), or drive there with a routine"""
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
    """a duration to wait"""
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
    """the abstractions stored of every informative episode"""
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
    """A grid over a range (the parameter's own range when omitted)."""

    range: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in the parameter's unit [default: the parameter's range]"""
    step: StrictFloat
    """the grid spacing, in the parameter's unit"""


class RandomValues(_Model):
    """`n` uniform samples in a range, reproducible through `seed`."""

    n: StrictInt
    """how many values"""
    seed: StrictInt | None = None
    """the seed the values are drawn with (required)"""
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
    values: dict[Ident, ValueSpec] = {}
    """ranged parameter -> its values; the distribution is their cross product"""
    joint: list[list[Ident]] = []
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


# --- control tasks, learning elements and problems (3.3) -------------------------------


class GoalVariable(_Model):
    """A goal parameter of a control task, bound to the state variable it fixes."""

    binds: Ident
    """the state variable the goal parameter fixes"""
    unit: Unit
    """the goal's unit (any unit of the variable's dimension)"""


class TaskCondition(_Model):
    """A named success or failure condition of a control task."""

    name: Ident
    """the condition's name, reported with the result"""
    when: Expr
    """a condition over the percepts, the goal, t and t_start"""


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
    parameters: dict[Ident, QuantityText | StrictFloat] = Field(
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
    """the routine's name, unique in its task"""


class Uniform(_Model):
    """Values drawn uniformly from [low, high]."""

    uniform: tuple[QuantityText | StrictFloat, QuantityText | StrictFloat]
    """[low, high], quantities or plain numbers"""


class Normal(_Model):
    """Values drawn from a normal distribution: [mean, standard deviation]."""

    normal: tuple[QuantityText | StrictFloat, QuantityText | StrictFloat]
    """[mean, standard deviation]"""


class Choice(_Model):
    """Values drawn with equal probability from a list."""

    choice: list[QuantityText | StrictFloat] = Field(min_length=1)
    """the values to choose from"""


#: How a test-task value is drawn: at random, or computed by an expression over the values
#: drawn before it (a quantity such as `0 m/s` is an expression too).
DrawSpec = Uniform | Normal | Choice | Expr


class Metric(_Model):
    """A number reported per test task: an expression over its final state and its goal."""

    name: Ident
    """the metric's name, a column of the report"""
    expr: Expr = Field(
        description="over the final state (state variables), initial(x), the goal, t, t_start, "
        "time_limit and the robot limits"
    )
    unit: Unit
    """the unit the metric is reported in"""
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

    tasks: StrictInt = Field(100, ge=1, le=100_000, description="number of test tasks")
    seed: StrictInt = Field(0, ge=0, description="seed of the test tasks and the simulator noise")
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
    """what is measured of each test task"""


class ControlTask(_Model):
    """`control task`: goal, control process, success and failure, routines, evaluation."""

    kind: Literal["ControlTask"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    goal: dict[Ident, GoalVariable] = Field(min_length=1)
    """goal parameter -> the state variable it binds"""
    percepts: list[Ident] = Field(
        default=[],
        description="control process: the observable state variables its expression routines "
        "and `until` conditions may read [default: every observable variable]",
    )
    controls: list[Ident] = Field(
        default=[],
        description="control process: the controllable state variables its expression "
        "routines may command [default: every controllable variable]",
    )
    success: list[TaskCondition] = Field(min_length=1)
    """conditions that end a run as done"""
    failure: list[TaskCondition] = []
    """conditions that end a run as failed"""
    routines: list[Routine] = Field(min_length=1)
    """the routines that realise the task"""
    evaluation: Evaluation | None = Field(
        None, description="how the task is tested by `rpllearn evaluate`"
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
    trainer, which follows SNNS (its weight initialisation, Rprop and weight decay)"""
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
    """Which stored abstract experiences a learning problem learns from."""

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


# --- simulator -------------------------------------------------------------------------


class Robot(_Model):
    """Simulator parameters of a differential-drive robot (Pioneer I defaults)."""

    kind: Literal["Robot"]
    """the document kind"""
    name: Ident
    """the document's name"""
    description: str | None = None
    """free text"""
    control_cycle: QuantityText = "0.1 s"
    """the period of the control loop"""
    wheel_base: QuantityText = "0.33 m"
    """the distance between the wheels"""
    max_wheel_speed: QuantityText = "1.2 m/s"
    """the fastest a wheel turns"""
    max_trans_accel: QuantityText = "1.5 m/s**2"
    """the translational acceleration limit"""
    max_rot_accel: QuantityText = "6 rad/s**2"
    """the rotational acceleration limit"""
    command_latency: QuantityText = "0.1 s"
    """the delay before a command takes effect"""
    actuation_noise: StrictFloat = Field(0.02, ge=0, le=1)
    """relative standard deviation of the executed commands"""
    perception_noise_xy: QuantityText = "0.005 m"
    """standard deviation of the perceived position"""
    perception_noise_theta: QuantityText = "0.1 deg"
    """standard deviation of the perceived orientation"""
    perception_noise_v: QuantityText = "0.005 m/s"
    """standard deviation of the perceived translational velocity"""
    perception_noise_omega: QuantityText = "0.3 deg/s"
    """standard deviation of the perceived rotational velocity"""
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
    """the ball's radius"""
    rolling_friction: QuantityText = Field("0.4 m/s**2", description="its deceleration")
    wall_restitution: StrictFloat = Field(0.5, ge=0, le=1)
    """the fraction of its speed the ball keeps when it bounces off an edge"""
    perception_noise: QuantityText = Field(
        "0.02 m",
        description="standard deviation of its perceived position (and of its velocity, in m/s)",
    )


class World(_Model):
    """The field the robots drive on, and the ball on it (if any)."""

    kind: Literal["World"]
    """the document kind"""
    name: Ident
    """the document's name"""
    description: str | None = None
    """free text"""
    x_range: tuple[QuantityText, QuantityText] = ("-6 m", "6 m")
    """the field's extent along x"""
    y_range: tuple[QuantityText, QuantityText] = ("-4 m", "4 m")
    """the field's extent along y"""
    ball: Ball | None = None
    """the ball, if the field has one"""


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
