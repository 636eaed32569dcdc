# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""State variables of `turtle_state`: every variable over lanes, SI inside.

The percept vector is (px, py, heading, speed, turn_rate); the control signal vector is
(cmd_speed, cmd_turn). Values are SI (m, rad, s); `UNITS` and `SI_FACTOR` convert from
and to the declared units at the edges.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "COMPOSITES",
    "CONTROL",
    "PERCEPT",
    "ROLES",
    "SI_FACTOR",
    "UNITS",
    "VARIABLES",
    "BoolArray",
    "ControlVector",
    "FloatArray",
    "PerceptVector",
    "State",
    "control_of",
    "from_si",
    "percept_of",
    "state_from_mapping",
    "to_si",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class State:
    """All state variables, SI, each of shape (n_lanes,)."""

    px: FloatArray  # position(robot) x, declared in cm
    py: FloatArray  # position(robot) y, declared in cm
    heading: FloatArray  # orientation(robot), declared in rad
    speed: FloatArray  # velocity(robot) translational, declared in cm/s
    turn_rate: FloatArray  # velocity(robot) rotational, declared in rad/s
    cmd_speed: FloatArray  # command(robot) translational, declared in cm/s
    cmd_turn: FloatArray  # command(robot) rotational, declared in rad/s


@dataclass(frozen=True, slots=True)
class PerceptVector:
    """The percept vector over lanes, SI."""

    px: FloatArray
    py: FloatArray
    heading: FloatArray
    speed: FloatArray
    turn_rate: FloatArray


@dataclass(frozen=True, slots=True)
class ControlVector:
    """The control signal vector over lanes, SI."""

    cmd_speed: FloatArray
    cmd_turn: FloatArray


def percept_of(s: State) -> PerceptVector:
    """The percept vector of a state."""
    return PerceptVector(
        px=s.px, py=s.py, heading=s.heading, speed=s.speed, turn_rate=s.turn_rate
    )


def control_of(s: State) -> ControlVector:
    """The control signal vector of a state."""
    return ControlVector(cmd_speed=s.cmd_speed, cmd_turn=s.cmd_turn)


VARIABLES: tuple[str, ...] = (
    "px",
    "py",
    "heading",
    "speed",
    "turn_rate",
    "cmd_speed",
    "cmd_turn",
)
# The composite variables: each `State` property of that name stacks these parts.
COMPOSITES: dict[str, tuple[str, ...]] = {}
PERCEPT: tuple[str, ...] = ("px", "py", "heading", "speed", "turn_rate")
CONTROL: tuple[str, ...] = ("cmd_speed", "cmd_turn")
UNITS: dict[str, str] = {
    "px": "cm",
    "py": "cm",
    "heading": "rad",
    "speed": "cm/s",
    "turn_rate": "rad/s",
    "cmd_speed": "cm/s",
    "cmd_turn": "rad/s",
}
SI_FACTOR: dict[str, float] = {
    "px": 0.01,
    "py": 0.01,
    "heading": 1.0,
    "speed": 0.01,
    "turn_rate": 1.0,
    "cmd_speed": 0.01,
    "cmd_turn": 1.0,
}
# The simulator quantity each variable denotes (by its physical meaning), if any.
ROLES: dict[str, str | None] = {
    "px": "x",
    "py": "y",
    "heading": "theta",
    "speed": "v",
    "turn_rate": "omega",
    "cmd_speed": "cmd_v",
    "cmd_turn": "cmd_omega",
}


def to_si(name: str, value: FloatArray) -> FloatArray:
    """Convert `value` from the declared unit of `name` to SI."""
    return value * SI_FACTOR[name]


def from_si(name: str, value: FloatArray) -> FloatArray:
    """Convert `value` from SI to the declared unit of `name`."""
    return value / SI_FACTOR[name]


def state_from_mapping(values: Mapping[str, FloatArray]) -> State:
    """Build a `State` from SI arrays keyed by variable name."""
    return State(
        px=values["px"],
        py=values["py"],
        heading=values["heading"],
        speed=values["speed"],
        turn_rate=values["turn_rate"],
        cmd_speed=values["cmd_speed"],
        cmd_turn=values["cmd_turn"],
    )
