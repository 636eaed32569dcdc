"""What a generated plan package provides: its module names and a `Protocol` per module.

The runtime reads a generated package only through these types (`Compiled.state()`,
`Compiled.experience(name)`, ...), so every name it relies on is written down here once and
the templates in `rpllearn/compiler/templates` must provide it; a test checks with
`mypy --strict` that the generated modules implement these protocols.

Types that depend on the spec (a project's `State`, `Params`, goal and feature classes) are
`Any` here: they are dataclasses with one field per declared name, which the runtime reads
by the names in the IR.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

from rpllearn import logio
from rpllearn.arrays import BoolArray, FloatArray
from rpllearn.planlib import RobotLimits, Step, TaskSpec

__all__ = [
    "MODULES",
    "DistributionsModule",
    "ExperienceModule",
    "FeaturesModule",
    "LogModule",
    "PackageModule",
    "StateModule",
    "TasksModule",
    "experience_module",
]

#: The modules of every package, besides one `experience_<class>` per experience class.
MODULES = ("state", "features", "distributions", "tasks", "log")

# A condition of the critic: (state, parameters, time, episode start time) -> per lane.
Condition = Callable[[Any, Any, FloatArray, FloatArray], BoolArray]


def experience_module(experience_class: str) -> str:
    """The name of the module of an experience class."""
    return f"experience_{experience_class}"


class PackageModule(Protocol):
    """The package itself (`__init__.py`): what the package was generated from."""

    PROJECT: str
    SPEC_SHA256: str
    RPLLEARN_VERSION: str
    EXPERIENCE_CLASSES: tuple[str, ...]


class StateModule(Protocol):
    """`state`: the state vector over lanes, SI, and the units of its variables."""

    VARIABLES: tuple[str, ...]
    PERCEPT: tuple[str, ...]
    CONTROL: tuple[str, ...]
    UNITS: dict[str, str]
    SI_FACTOR: dict[str, float]
    ROLES: dict[str, str | None]

    def state_from_mapping(self, values: Mapping[str, FloatArray]) -> Any:
        """A `State` from SI arrays keyed by variable name."""
        ...

    def to_si(self, name: str, value: FloatArray) -> FloatArray:
        """`value` from the declared unit of variable `name` to SI."""
        ...

    def from_si(self, name: str, value: FloatArray) -> FloatArray:
        """`value` from SI to the declared unit of variable `name`."""
        ...


class FeaturesModule(Protocol):
    """`features`: each feature language as a function of (s, s0, t, t_start, sf=None, tf=None)."""

    LANGUAGES: dict[str, Callable[..., Any]]


class DistributionsModule(Protocol):
    """`distributions`: every distribution as a function giving its SI parameter arrays
    (of the parameterizations `start` to `stop - 1`)."""

    DISTRIBUTIONS: dict[str, Callable[[int, int], dict[str, FloatArray]]]
    SIZES: dict[str, int]


class TasksModule(Protocol):
    """`tasks`: the control tasks (goal types, conditions, routines, metrics)."""

    TASKS: dict[str, TaskSpec]
    LIMITS: RobotLimits


class LogModule(Protocol):
    """`log`: raw experience logs over this project's percept and control vectors."""

    PERCEPT_KEYS: tuple[tuple[str, str], ...]
    COMMAND_KEYS: tuple[tuple[str, str], ...]
    KEYS: logio.LogKeys
    RawExperience: type[logio.RawExperience]
    RawStep: type[logio.RawStep]
    LogFormatError: type[logio.LogFormatError]

    def write_paper(self, exp: logio.RawExperience) -> str:
        """One raw experience in the paper's log format."""
        ...

    def parse_paper(self, text: str) -> list[logio.RawExperience]:
        """The experiences (and passive streams) of a log in the paper's format."""
        ...

    def write_jsonl(self, exp: logio.RawExperience) -> str:
        """One raw experience as JSON Lines."""
        ...

    def parse_jsonl(self, text: str) -> list[logio.RawExperience]:
        """The experiences (and passive streams) of a JSON Lines log."""
        ...


class ExperienceModule(Protocol):
    """`experience_<class>`: the critic, the collect plan and the abstractions of a class.

    `ROUTINE_INPUTS[a]` and `ROUTINE_OUTPUTS[a]` are the inverse of abstraction `a` that a
    routine learned on it runs between: (now, goal) -> (inputs in declared units, reflection
    mask), and (outputs in declared units, mask) -> SI commands.
    """

    NAME: str
    DEFAULT_DISTRIBUTION: str
    PARAMETERS: tuple[str, ...]
    PARAM_UNITS: dict[str, str]
    PARAM_SI_FACTOR: dict[str, float]
    FAILURES: tuple[tuple[str, str, Condition], ...]
    MAX_ATTEMPTS: int
    PERTURB: dict[str, float]
    PLAN: Step
    ABSTRACTIONS: dict[str, Callable[..., dict[str, FloatArray]]]
    ROUTINE_INPUTS: dict[str, Callable[[Any, Any], tuple[FloatArray, BoolArray]]]
    ROUTINE_OUTPUTS: dict[str, Callable[[FloatArray, BoolArray], dict[str, FloatArray]]]

    def params_from_mapping(self, values: dict[str, FloatArray]) -> Any:
        """`Params` from SI arrays keyed by parameter name."""
        ...

    def start(self, s: Any, p: Any, t: FloatArray, t_start: FloatArray) -> BoolArray:
        """Where the start condition holds."""
        ...

    def end(self, s: Any, p: Any, t: FloatArray, t_start: FloatArray) -> BoolArray:
        """Where the end condition holds."""
        ...

    def informative(self, s: Any, p: Any, t: FloatArray, t_start: FloatArray) -> BoolArray:
        """Where an ended episode is informative."""
        ...
