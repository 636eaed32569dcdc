"""What rpllearn ships: the quantities the simulator provides and the programmed routines.

This is a table, read by every stage: the checker validates specs against it, the compiler
binds state variables through it, the simulator runtime and the evaluation implement it,
and the docs list it. It sits below all of them and imports nothing of rpllearn, so that
"the checker accepts it" and "the runtime can do it" are one fact.

- :data:`QUANTITIES`: every simulated quantity a state variable may denote, by its physical
  meaning (``position(robot)`` with dim ``x``, ...), as a *role* such as ``x`` or ``cmd_v``;
  whether a test task may set it at the start of an episode.
- :data:`ROBOT_LIMITS`: names for the limits of the ``Robot`` document that evaluation
  expressions may read (a physical lower bound on time needs them).
- :data:`PROGRAMMED_ROUTINES`: the hand-written routines a ``ControlTask`` may name with
  ``programmed:``, with each parameter's dimension and default, the goal roles they need, and
  whether they call a routine of a subtask (and which of its goal roles they set).
- The closed sets of the spec language, as ``Literal`` types that the spec models, the IR and
  the trainer share (so the JSON Schema lists them): learning systems, activations, learning
  functions, failure handlers, the ways of a ``go_to`` and the command modes.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Final, Literal, get_args

__all__ = [
    "ACTIVATIONS",
    "BY_ROLE",
    "COMMAND_MODES",
    "ENTITIES",
    "LEARNING_FUNCTIONS",
    "LEARNING_SYSTEMS",
    "MEANING_HINTS",
    "PROGRAMMED_ROUTINES",
    "QUANTITIES",
    "ROBOT_LIMITS",
    "Activation",
    "CommandMode",
    "FailureHandler",
    "GoToVia",
    "LearningFunctionName",
    "LearningSystem",
    "Quantity",
    "RobotLimit",
    "RoutineDecl",
    "RoutineParameter",
    "parse_meaning",
    "role_of",
]


# --- closed sets of the spec language ---------------------------------------------------

#: The learning systems a learning element may name; both train the net with torch (SNNS
#: names the paper's system, whose Rprop is reproduced).
LearningSystem = Literal["torch", "SNNS"]
#: The activations of a learned net's hidden layers.
Activation = Literal["logistic", "tanh", "relu"]
#: The learning functions: SNNS Rprop, Adam and plain gradient descent.
LearningFunctionName = Literal["rprop", "adam", "sgd"]
#: What a failure of the detect method does: retry the lane (bounded) or end the episode.
FailureHandler = Literal["restart", "abort"]
#: How a collect plan's `go_to` reaches its pose: set in the simulator, or driven to.
GoToVia = Literal["teleport", "routine"]
#: A command of the robot is a velocity set-point or an acceleration.
CommandMode = Literal["velocity", "acceleration"]

LEARNING_SYSTEMS: Final[tuple[LearningSystem, ...]] = get_args(LearningSystem)
ACTIVATIONS: Final[tuple[Activation, ...]] = get_args(Activation)
LEARNING_FUNCTIONS: Final[tuple[LearningFunctionName, ...]] = get_args(LearningFunctionName)


@dataclass(frozen=True)
class Quantity:
    """A quantity the simulator provides: its role, meaning and dimension.

    A command's dimension is that of its `velocity` mode; in `acceleration` mode (declared
    per command in the `Robot` document) it is `accel_dimension`. A command the control
    signal vector leaves out takes `default`.
    """

    role: str  # the simulator's name, e.g. "x", "cmd_v"; a field of its percept or command
    quantity: str  # position, orientation, velocity, distance, bearing, command
    entity: str  # robot, ball
    dims: tuple[str | None, ...]  # the `dim:` values that denote it (None: no dim given)
    dimension: str  # e.g. "length", "angle/time"
    command: bool  # a command the robot is given (controllable), else perceived (observable)
    settable: bool  # a test task (or a collect plan's go_to) may set it
    doc: str
    accel_dimension: str | None = None  # the dimension in acceleration mode
    default: float = 0.0  # the value of a command no state variable gives

    @property
    def meaning(self) -> str:
        """How a spec writes it: `position(robot)`, with `dim: x`."""
        dim = f", dim {self.dims[0]}" if self.dims[0] else ""
        return f"{self.quantity}({self.entity}){dim}"


def _q(role: str, quantity: str, entity: str, dims: tuple[str | None, ...], dimension: str,
       doc: str, *, command: bool = False, settable: bool = False,
       accel: str | None = None) -> Quantity:  # fmt: skip
    return Quantity(role, quantity, entity, dims, dimension, command, settable, doc, accel)


QUANTITIES: Final[tuple[Quantity, ...]] = (
    _q("x", "position", "robot", ("x",), "length", "position along x", settable=True),
    _q("y", "position", "robot", ("y",), "length", "position along y", settable=True),
    _q("theta", "orientation", "robot", (None, "yaw"), "angle", "heading", settable=True),
    _q("v", "velocity", "robot", ("translational",), "length/time", "translational velocity",
       settable=True),
    _q("omega", "velocity", "robot", ("rotational",), "angle/time", "rotational velocity",
       settable=True),
    _q("cmd_v", "command", "robot", ("translational",), "length/time",
       "translational command: a velocity, or an acceleration", command=True,
       accel="length/time**2"),
    _q("cmd_omega", "command", "robot", ("rotational",), "angle/time",
       "rotational command: a velocity, or an acceleration", command=True,
       accel="angle/time**2"),
    _q("kick", "command", "robot", ("kick",), "length/time",
       "kick: the speed given to the ball when it lies in front, within reach; 0 is none",
       command=True),
    _q("ball_x", "position", "ball", ("x",), "length", "the ball's position along x",
       settable=True),
    _q("ball_y", "position", "ball", ("y",), "length", "the ball's position along y",
       settable=True),
    _q("ball_vx", "velocity", "ball", ("x",), "length/time", "the ball's velocity along x",
       settable=True),
    _q("ball_vy", "velocity", "ball", ("y",), "length/time", "the ball's velocity along y",
       settable=True),
    _q("ball_distance", "distance", "ball", (None,), "length",
       "distance from the robot's centre to the ball's (they touch at the robot's radius"
       " plus the ball's: robot_radius + radius)"),
    _q("ball_bearing", "bearing", "ball", (None,), "angle",
       "bearing of the ball from the robot's heading"),
)  # fmt: skip

#: Words a spec may mean by a quantity the simulator calls otherwise (for did-you-mean).
MEANING_HINTS: Final[Mapping[str, str]] = MappingProxyType(
    {
        "heading": "orientation",
        "yaw": "orientation",
        "angle": "orientation or bearing",
        "speed": "velocity",
        "location": "position",
        "range": "distance",
        "direction": "bearing",
    }
)

#: The `Robot` document's field that sets each command's mode (velocity or acceleration).
COMMAND_MODES: Final[Mapping[str, str]] = MappingProxyType(
    {"cmd_v": "trans_command", "cmd_omega": "rot_command"}
)

#: Entities of the simulated world; the ball exists only when the `World` declares one.
ENTITIES: Final[tuple[str, ...]] = ("robot", "ball")

_BY_MEANING: Final[Mapping[tuple[str, str, str | None], Quantity]] = MappingProxyType(
    {(q.quantity, q.entity, d): q for q in QUANTITIES for d in q.dims}
)
BY_ROLE: Final[Mapping[str, Quantity]] = MappingProxyType({q.role: q for q in QUANTITIES})


def role_of(quantity: str, entity: str, dim: str | None) -> Quantity | None:
    """The simulated quantity a state variable of this meaning denotes, if any."""
    return _BY_MEANING.get((quantity, entity, dim))


_MEANING_RE: Final = re.compile(r"^\s*([a-z_]+)\s*\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*\)\s*$")


def parse_meaning(meaning: str) -> tuple[str, str] | None:
    """``"position(robot)"`` -> ``("position", "robot")``; None if it is not of that form."""
    match = _MEANING_RE.match(meaning)
    return (match.group(1), match.group(2)) if match else None


@dataclass(frozen=True)
class RobotLimit:
    """A limit of the ``Robot`` document under the name evaluation expressions use.

    ``derive`` computes it (SI) from the ``Robot`` document's fields (SI, by field name).
    """

    name: str
    dimension: str
    unit: str  # the SI unit it is given in
    doc: str
    derive: Callable[[Mapping[str, float]], float]


ROBOT_LIMITS: Final[tuple[RobotLimit, ...]] = (
    RobotLimit(
        "max_speed",
        "length/time",
        "m/s",
        "top speed: both wheels at max_wheel_speed",
        lambda r: r["max_wheel_speed"],
    ),
    RobotLimit(
        "max_accel", "length/time**2", "m/s**2", "max_trans_accel", lambda r: r["max_trans_accel"]
    ),
    RobotLimit(
        "max_turn_rate",
        "angle/time",
        "rad/s",
        "2 max_wheel_speed / wheel_base: turning on the spot",
        lambda r: 2.0 * r["max_wheel_speed"] / r["wheel_base"],
    ),
    RobotLimit(
        "max_turn_accel", "angle/time**2", "rad/s**2", "max_rot_accel", lambda r: r["max_rot_accel"]
    ),
)


@dataclass(frozen=True)
class RoutineParameter:
    """A parameter of a programmed routine: dimension, default (SI) and meaning."""

    name: str
    dimension: str  # "dimensionless" for plain numbers
    default: float
    doc: str


@dataclass(frozen=True)
class RoutineDecl:
    """A programmed routine rpllearn ships (implemented in :mod:`rpllearn.control`)."""

    name: str
    doc: str
    parameters: tuple[RoutineParameter, ...]
    goal_roles: tuple[str, ...]  # roles the control task's goal must bind
    finishes: bool  # it says when it is done (so a sequence step may end without `until`)
    subtask_goal_roles: tuple[str, ...] | None = None  # it calls a subtask routine with these

    @property
    def calls_subtask(self) -> bool:
        """Whether the routine delegates to a routine of a subtask each cycle."""
        return self.subtask_goal_roles is not None

    def defaults(self) -> dict[str, float]:
        """Every parameter's default value, SI."""
        return {p.name: p.default for p in self.parameters}


_P = RoutineParameter
PROGRAMMED_ROUTINES: Final[Mapping[str, RoutineDecl]] = MappingProxyType(
    {
        r.name: r
        for r in (
            RoutineDecl(
                "pure_pursuit",
                "drive the arc through the target point that is tangent to the heading",
                (
                    _P("v_max", "length/time", 1.0, "top commanded speed"),
                    _P("omega_max", "angle/time", 2.0943951023931953, "top turn rate"),
                    _P("decel", "length/time**2", 1.0, "braking profile sqrt(2 decel L)"),
                    _P("turn_in_place", "angle", 1.3089969389957472, "bearing to turn on the spot"),
                    _P("heading_gain", "1/time", 2.5, "least turn rate per radian of bearing"),
                    _P("min_distance", "length", 0.05, "guards the curvature at the target"),
                ),
                goal_roles=("x", "y"),
                finishes=False,
            ),
            RoutineDecl(
                "bezier",
                "follow a cubic Bezier curve from the start pose to the goal pose, handing the "
                "subtask's routine a visible, moderately close point of it every cycle",
                (
                    _P("lookahead", "length", 0.8, "target distance along the curve"),
                    _P(
                        "handle",
                        "dimensionless",
                        0.5,
                        "control points at this fraction of the start-goal distance",
                    ),
                    _P(
                        "beyond",
                        "length",
                        1.0,
                        "the curve goes on this far past the goal, along "
                        "its heading, so that the last targets keep the goal heading",
                    ),
                    _P("min_lookahead", "length", 0.3, "the lookahead shrinks to this at the goal"),
                    _P(
                        "arrive_decel",
                        "length/time**2",
                        0.8,
                        "speed is limited to "
                        "sqrt(2 arrive_decel d) at distance d from the goal (0: no limit)",
                    ),
                ),
                goal_roles=("x", "y", "theta"),
                finishes=True,
                subtask_goal_roles=("x", "y"),
            ),
            RoutineDecl(
                "turn",
                "turn on the spot to the goal heading",
                (
                    _P("gain", "1/time", 2.5, "turn rate per radian of heading error"),
                    _P("max_rate", "angle/time", 2.0, "top turn rate"),
                    _P(
                        "tolerance",
                        "angle",
                        0.0174532925199433,
                        "done within this heading error, at rest",
                    ),
                ),
                goal_roles=("theta",),
                finishes=True,
            ),
        )
    }
)
