"""The control tasks, their routines and their evaluation."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictFloat, StrictInt, model_validator

from rpllearn import catalog
from rpllearn.spec.models.base import Expr, Ident, QuantityText, Unit, _exactly_one, _Model

__all__ = [
    "Choice",
    "ControlTask",
    "DrawSpec",
    "Evaluation",
    "GoalVariable",
    "Metric",
    "Normal",
    "Routine",
    "RoutineStep",
    "TaskCondition",
    "Uniform",
]


# --- control tasks (3.3) ---------------------------------------------------------------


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
    """a condition over the percepts (the state as the robot perceives it, its noise
    included), the goal, t and t_start"""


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
        description="over the final state (the state variables as they are, not as "
        "perceived: a task judged done by its noisy percepts is measured by where the robot "
        "stands), initial(x), the goal, t, t_start, time_limit and the robot limits"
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
    failure: list[TaskCondition] = Field(default=[])
    """conditions that end a run as failed"""
    routines: list[Routine] = Field(min_length=1)
    """the routines that realise the task"""
    evaluation: Evaluation | None = Field(
        None, description="how the task is tested by `rpllearn evaluate`"
    )
