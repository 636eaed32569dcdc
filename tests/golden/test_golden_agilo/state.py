# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
"""State variables of `pioneer_state`: every variable over lanes, SI inside.

The percept vector is (x, y, theta, v_trans, v_rot); the control signal vector is
(c_trans, c_rot). Values are SI (m, rad, s); `UNITS` and `SI_FACTOR` convert from and to
the declared units at the edges.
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

    x: FloatArray  # position(robot) x, declared in m
    y: FloatArray  # position(robot) y, declared in m
    theta: FloatArray  # orientation(robot), declared in deg
    v_trans: FloatArray  # velocity(robot) translational, declared in m/s
    v_rot: FloatArray  # velocity(robot) rotational, declared in deg/s
    c_trans: FloatArray  # command(robot) translational, declared in m/s
    c_rot: FloatArray  # command(robot) rotational, declared in deg/s

    @property
    def pos(self) -> FloatArray:
        """position(robot): the composite of (x, y).

        Its parts stacked on the last axis: shape (n_lanes, 2), SI.
        """
        return np.stack((self.x, self.y), axis=-1, dtype=np.float64)

    @property
    def pose(self) -> FloatArray:
        """pose(robot): the composite of (x, y, theta).

        Its parts stacked on the last axis: shape (n_lanes, 3), SI.
        """
        return np.stack((self.x, self.y, self.theta), axis=-1, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class PerceptVector:
    """The percept vector over lanes, SI."""

    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v_trans: FloatArray
    v_rot: FloatArray


@dataclass(frozen=True, slots=True)
class ControlVector:
    """The control signal vector over lanes, SI."""

    c_trans: FloatArray
    c_rot: FloatArray


def percept_of(s: State) -> PerceptVector:
    """The percept vector of a state."""
    return PerceptVector(x=s.x, y=s.y, theta=s.theta, v_trans=s.v_trans, v_rot=s.v_rot)


def control_of(s: State) -> ControlVector:
    """The control signal vector of a state."""
    return ControlVector(c_trans=s.c_trans, c_rot=s.c_rot)


VARIABLES: tuple[str, ...] = ("x", "y", "theta", "v_trans", "v_rot", "c_trans", "c_rot")
# The composite variables: each `State` property of that name stacks these parts.
COMPOSITES: dict[str, tuple[str, ...]] = {
    "pos": ("x", "y"),
    "pose": ("x", "y", "theta"),
}
PERCEPT: tuple[str, ...] = ("x", "y", "theta", "v_trans", "v_rot")
CONTROL: tuple[str, ...] = ("c_trans", "c_rot")
UNITS: dict[str, str] = {
    "x": "m",
    "y": "m",
    "theta": "deg",
    "v_trans": "m/s",
    "v_rot": "deg/s",
    "c_trans": "m/s",
    "c_rot": "deg/s",
}
SI_FACTOR: dict[str, float] = {
    "x": 1.0,
    "y": 1.0,
    "theta": 0.017453292519943295,
    "v_trans": 1.0,
    "v_rot": 0.017453292519943295,
    "c_trans": 1.0,
    "c_rot": 0.017453292519943295,
}
# The simulator quantity each variable denotes (by its physical meaning), if any.
ROLES: dict[str, str | None] = {
    "x": "x",
    "y": "y",
    "theta": "theta",
    "v_trans": "v",
    "v_rot": "omega",
    "c_trans": "cmd_v",
    "c_rot": "cmd_omega",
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
        x=values["x"],
        y=values["y"],
        theta=values["theta"],
        v_trans=values["v_trans"],
        v_rot=values["v_rot"],
        c_trans=values["c_trans"],
        c_rot=values["c_rot"],
    )
