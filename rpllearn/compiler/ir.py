"""The resolved intermediate representation: every name bound, every quantity in SI.

The IR is what code generation, the runtime and the learner read; none of them looks at
YAML or pydantic models again. All values are SI (metres, radians, seconds); the declared
unit of each element is kept, with the factor that converts it to SI, for the edges
(database columns, logs, reports).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, TypeVar

from rpllearn.catalog import (
    Activation,
    CommandMode,
    FailureHandler,
    GoToVia,
    LearningFunctionName,
    LearningSystem,
)
from rpllearn.diagnostics import SourcePos
from rpllearn.errors import CompileError
from rpllearn.planlib import Measured
from rpllearn.spec.expr import Expr
from rpllearn.spec.sampling import Draw

__all__ = [
    "AbstractionIR",
    "BallIR",
    "CommandMode",
    "CompositeIR",
    "ControlTaskIR",
    "DetectIR",
    "DistributionIR",
    "ElementIR",
    "ElementSource",
    "EvaluationIR",
    "ExperienceClassIR",
    "ExprIR",
    "FailureIR",
    "FeatureIR",
    "GoalIR",
    "LanguageIR",
    "LearningElementIR",
    "LearningProblemIR",
    "MetricIR",
    "ParameterIR",
    "PlanIR",
    "PlanOp",
    "ProjectIR",
    "RobotIR",
    "RoutineIR",
    "RoutineKind",
    "SelectionIR",
    "ValuesIR",
    "ValuesKind",
    "VariableIR",
]


@dataclass(frozen=True)
class ExprIR:
    """A checked expression: its source, the names it reads and its numpy form."""

    source: str
    python: str  # numpy source over SI values; names spelled as in `names`
    names: tuple[str, ...]
    initial_names: tuple[str, ...]
    unit: str  # result unit as declared/inferred; "" for conditions
    is_bool: bool
    file: str
    line: int
    tree: Expr | None = field(default=None, compare=False, repr=False)  # the checked tree
    final_names: tuple[str, ...] = ()  # the names it reads as final()


@dataclass(frozen=True)
class VariableIR:
    """A scalar state variable."""

    name: str
    quantity: str  # position, orientation, velocity, command, ...
    entity: str  # robot, ball, ...
    dim: str | None
    unit: str
    si_factor: float  # value_si = value * si_factor
    observable: bool
    controllable: bool
    bounds_si: tuple[float, float] | None
    role: str | None  # the simulator quantity it denotes (x, y, theta, v, omega, cmd_v, cmd_omega)


@dataclass(frozen=True)
class CompositeIR:
    """A composite state variable: a named tuple of scalar state variables (a pose)."""

    name: str
    meaning: str | None  # e.g. pose(robot), as the spec writes it
    parts: tuple[str, ...]  # the scalar state variables, in order


@dataclass(frozen=True)
class FeatureIR(Measured):
    expr: ExprIR


@dataclass(frozen=True)
class LanguageIR:
    name: str
    features: tuple[FeatureIR, ...]


#: What an abstraction's element is: a state variable or a feature of the language.
ElementSource = Literal["state", "feature"]


@dataclass(frozen=True)
class ElementIR(Measured):
    """A column of an abstract experience: a state variable or a feature."""

    source: ElementSource


@dataclass(frozen=True)
class AbstractionIR:
    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    keep: tuple[str, ...]
    elements: tuple[ElementIR, ...]  # inputs, outputs, keep, in that order
    reflect_when: ExprIR | None
    negate: tuple[str, ...]

    def element(self, name: str) -> ElementIR:
        return next(e for e in self.elements if e.name == name)


@dataclass(frozen=True)
class ParameterIR(Measured):
    constant_si: float | None
    range_si: tuple[float, float] | None


#: How a distribution's parameter takes its values.
ValuesKind = Literal["systematic", "random", "list"]


@dataclass(frozen=True)
class ValuesIR:
    """How one varied parameter takes its values (all SI)."""

    param: str
    kind: ValuesKind
    lo: float = 0.0
    hi: float = 0.0
    step: float = 0.0
    n: int = 0
    seed: int = 0
    values: tuple[float, ...] = ()
    # The same in the parameter's declared unit (value_si = value * factor): (lo, hi, step)
    # for systematic, (lo, hi) for random, the values for list. Generated code enumerates in
    # declared units and converts once, so `20 deg/s + k * 1 deg/s` is `radians(20 + k)`.
    declared: tuple[float, ...] = ()
    factor: float = 1.0

    @property
    def count(self) -> int:
        if self.kind == "systematic":
            lo, hi, step = self.declared or (self.lo, self.hi, self.step)
            return int((hi - lo) / step + 1e-9) + 1
        if self.kind == "random":
            return self.n
        return len(self.values)


@dataclass(frozen=True)
class DistributionIR:
    """A distribution of parameterizations: groups of values, crossed; joint groups zipped."""

    name: str
    of: str
    parameters: tuple[ParameterIR, ...]
    values: tuple[ValuesIR, ...]
    groups: tuple[tuple[str, ...], ...]  # each group varies together; groups are crossed

    def parameter(self, name: str) -> ParameterIR:
        return _find(self.parameters, name, "parameter")

    @property
    def size(self) -> int:
        n = 1
        by_name = {v.param: v for v in self.values}
        for g in self.groups:
            n *= by_name[g[0]].count
        return n


@dataclass(frozen=True)
class FailureIR:
    name: str
    when: ExprIR
    handler: FailureHandler


@dataclass(frozen=True)
class DetectIR:
    parameters: tuple[str, ...]
    start: ExprIR
    end: ExprIR
    failures: tuple[FailureIR, ...]
    informative: ExprIR | None
    max_attempts: int
    perturb_si: tuple[tuple[str, float], ...]


#: The steps of a collect plan.
PlanOp = Literal["seq", "go_to", "drive", "wait"]


@dataclass(frozen=True)
class PlanIR:
    """A collect plan node: seq, go_to, drive or wait (a wait may have only `until`)."""

    op: PlanOp
    children: tuple[PlanIR, ...] = ()
    bindings: tuple[tuple[str, ExprIR], ...] = ()  # variable -> value (go_to, drive)
    duration: ExprIR | None = None  # wait
    via: GoToVia = "teleport"
    tolerance_si: float = 0.0
    until: ExprIR | None = None  # drive, wait: a condition over the state, parameters and t


@dataclass(frozen=True)
class ExperienceClassIR:
    name: str
    learning_tasks: tuple[str, ...]
    language: str
    parameters: str
    distribution: str
    abstractions: tuple[AbstractionIR, ...]
    detect: DetectIR
    plan: PlanIR

    def abstraction(self, name: str) -> AbstractionIR:
        return next(a for a in self.abstractions if a.name == name)

    def abstract_table(self, abstraction: str) -> str:
        return f"abstract_{self.name}__{abstraction}"


@dataclass(frozen=True)
class GoalIR(Measured):
    binds: str  # the state variable the goal parameter binds


RoutineKind = Literal["programmed", "learned", "expression", "sequence"]


@dataclass(frozen=True)
class RoutineIR:
    """A routine of a control task; a sequence holds its steps, each with `until`.

    `fn` prefixes the generated names of its expressions (outputs, until, parameters).
    A programmed routine's `parameters_si` holds every parameter: the catalog's defaults
    with the spec's values over them.
    """

    name: str
    kind: RoutineKind
    fn: str
    programmed: str | None = None
    learned_from: tuple[str, ...] = ()
    subtask: str | None = None
    parameters_si: tuple[tuple[str, float], ...] = ()
    outputs: tuple[tuple[str, ExprIR], ...] = ()
    steps: tuple[RoutineIR, ...] = ()
    until: ExprIR | None = None


@dataclass(frozen=True)
class MetricIR(Measured):
    """A metric of an evaluation, reported in its declared unit."""

    expr: ExprIR
    on_failure: ExprIR | None
    lower_bound: ExprIR | None


@dataclass(frozen=True)
class EvaluationIR:
    """The declared evaluation of a control task: how its test tasks are drawn, and metrics.

    `settable` are the state variables a test task sets (the others start at 0);
    `positions` locates each draw and `require` condition (key path -> file:line:col).
    """

    tasks: int
    seed: int
    time_limit: float
    draws: tuple[Draw, ...]
    require: tuple[ExprIR, ...]
    metrics: tuple[MetricIR, ...]
    settable: tuple[str, ...]
    positions: dict[tuple[str | int, ...], SourcePos] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class ControlTaskIR:
    name: str
    goal: tuple[GoalIR, ...]
    percepts: tuple[str, ...]
    controls: tuple[str, ...]
    success: tuple[tuple[str, ExprIR], ...]
    failure: tuple[tuple[str, ExprIR], ...]
    routines: tuple[RoutineIR, ...]
    evaluation: EvaluationIR | None = None

    def routine(self, name: str) -> RoutineIR:
        return _find(self.routines, name, "routine")


@dataclass(frozen=True)
class LearningElementIR:
    name: str
    system: LearningSystem
    hidden_units: tuple[int, ...]
    cycles: int
    activation: Activation
    function: LearningFunctionName
    delta0: float
    delta_max: float
    delta_min: float
    eta_minus: float
    eta_plus: float
    alpha: float
    learning_rate: float
    validation_fraction: float
    seed: int


@dataclass(frozen=True)
class SelectionIR:
    where: ExprIR | None
    by: str | None
    cells_si: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class LearningProblemIR:
    name: str
    control_task: str
    experience_class: str
    abstraction: str
    distribution: str
    selection: SelectionIR
    learning_element: str
    passive: bool = False  # also the class's passive runs (distribution "-")

    @property
    def distributions(self) -> tuple[str, ...]:
        """The `runs.distribution` values it learns from: its own, and "-" with passive."""
        return (self.distribution, "-") if self.passive else (self.distribution,)


@dataclass(frozen=True)
class BallIR:
    """The ball of the world, SI."""

    radius: float
    rolling_friction: float
    wall_restitution: float
    perception_noise: float


@dataclass(frozen=True)
class RobotIR:
    """Simulator parameters, SI; `ball` is the world's ball, if it has one."""

    name: str
    control_cycle: float
    wheel_base: float
    max_wheel_speed: float
    max_trans_accel: float
    max_rot_accel: float
    latency_cycles: int
    actuation_noise: float
    perception_noise_xy: float
    perception_noise_theta: float
    perception_noise_v: float
    perception_noise_omega: float
    field_x: tuple[float, float]
    field_y: tuple[float, float]
    limits: tuple[tuple[str, float], ...] = ()  # the catalog's robot limits, SI
    trans_command: CommandMode = "velocity"
    rot_command: CommandMode = "velocity"
    robot_radius: float = 0.25
    kick_reach: float = 0.12
    kick_angle: float = 0.5235987755982988
    max_kick_speed: float = 3.0
    ball: BallIR | None = None


@dataclass(frozen=True)
class ProjectIR:
    """A whole compiled spec project."""

    name: str
    sha256: str
    files: tuple[str, ...]
    state_name: str
    variables: tuple[VariableIR, ...]
    percept: tuple[str, ...]
    control: tuple[str, ...]
    languages: tuple[LanguageIR, ...]
    classes: tuple[ExperienceClassIR, ...]
    distributions: tuple[DistributionIR, ...]
    tasks: tuple[ControlTaskIR, ...]
    elements: tuple[LearningElementIR, ...]
    problems: tuple[LearningProblemIR, ...]
    robot: RobotIR
    initial_names: frozenset[str] = frozenset()  # names any expression reads as initial()
    final_names: frozenset[str] = frozenset()  # names features read as final()
    composites: tuple[CompositeIR, ...] = ()  # the composite state variables, in spec order

    def variable(self, name: str) -> VariableIR:
        return next(v for v in self.variables if v.name == name)

    def language(self, name: str) -> LanguageIR:
        return next(x for x in self.languages if x.name == name)

    def experience_class(self, name: str) -> ExperienceClassIR:
        return _find(self.classes, name, "experience class")

    def distribution(self, name: str) -> DistributionIR:
        return _find(self.distributions, name, "distribution")

    def task(self, name: str) -> ControlTaskIR:
        return _find(self.tasks, name, "control task")

    def element(self, name: str) -> LearningElementIR:
        return _find(self.elements, name, "learning element")

    def problem(self, name: str) -> LearningProblemIR:
        return _find(self.problems, name, "learning problem")

    @property
    def raw_columns(self) -> tuple[str, ...]:
        """Columns of a raw experience step: the percept vector, then the control vector."""
        return (*self.percept, *self.control)


class _Named(Protocol):
    @property
    def name(self) -> str: ...


N = TypeVar("N", bound=_Named)


def _find(items: tuple[N, ...], name: str, what: str) -> N:
    for item in items:
        if item.name == name:
            return item
    names = ", ".join(i.name for i in items)
    raise CompileError(f"no {what} named '{name}' (known: {names or 'none'})")
