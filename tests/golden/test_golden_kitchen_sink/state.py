# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""State variables of `sink_state`: every variable over lanes, SI inside.

The percept vector is (x, y, yaw, v, w, ball_x); the control signal vector is (cv, cw).
Values are SI (m, rad, s); `UNITS` and `SI_FACTOR` convert from and to the declared
units at the edges.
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

    x: FloatArray  # position(robot) x, declared in mm
    y: FloatArray  # position(robot) y, declared in m
    yaw: FloatArray  # orientation(robot) yaw, declared in deg
    v: FloatArray  # velocity(robot) translational, declared in km/h
    w: FloatArray  # velocity(robot) rotational, declared in rad/s
    ball_x: FloatArray  # position(ball) x, declared in m
    cv: FloatArray  # command(robot) translational, declared in m/s
    cw: FloatArray  # command(robot) rotational, declared in deg/s

    @property
    def pose(self) -> FloatArray:
        """pose(robot): the composite of (x, y, yaw).

        Its parts stacked on the last axis: shape (n_lanes, 3), SI.
        """
        return np.stack((self.x, self.y, self.yaw), axis=-1, dtype=np.float64)

    @property
    def x_pair(self) -> FloatArray:
        """The composite of (x, ball_x).

        Its parts stacked on the last axis: shape (n_lanes, 2), SI.
        """
        return np.stack((self.x, self.ball_x), axis=-1, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class PerceptVector:
    """The percept vector over lanes, SI."""

    x: FloatArray
    y: FloatArray
    yaw: FloatArray
    v: FloatArray
    w: FloatArray
    ball_x: FloatArray


@dataclass(frozen=True, slots=True)
class ControlVector:
    """The control signal vector over lanes, SI."""

    cv: FloatArray
    cw: FloatArray


def percept_of(s: State) -> PerceptVector:
    """The percept vector of a state."""
    return PerceptVector(x=s.x, y=s.y, yaw=s.yaw, v=s.v, w=s.w, ball_x=s.ball_x)


def control_of(s: State) -> ControlVector:
    """The control signal vector of a state."""
    return ControlVector(cv=s.cv, cw=s.cw)


VARIABLES: tuple[str, ...] = ("x", "y", "yaw", "v", "w", "ball_x", "cv", "cw")
# The composite variables: each `State` property of that name stacks these parts.
COMPOSITES: dict[str, tuple[str, ...]] = {
    "pose": ("x", "y", "yaw"),
    "x_pair": ("x", "ball_x"),
}
PERCEPT: tuple[str, ...] = ("x", "y", "yaw", "v", "w", "ball_x")
CONTROL: tuple[str, ...] = ("cv", "cw")
UNITS: dict[str, str] = {
    "x": "mm",
    "y": "m",
    "yaw": "deg",
    "v": "km/h",
    "w": "rad/s",
    "ball_x": "m",
    "cv": "m/s",
    "cw": "deg/s",
}
SI_FACTOR: dict[str, float] = {
    "x": 0.001,
    "y": 1.0,
    "yaw": 0.017453292519943295,
    "v": 0.2777777777777778,
    "w": 1.0,
    "ball_x": 1.0,
    "cv": 1.0,
    "cw": 0.017453292519943295,
}
# The simulator quantity each variable denotes (by its physical meaning), if any.
ROLES: dict[str, str | None] = {
    "x": "x",
    "y": "y",
    "yaw": "theta",
    "v": "v",
    "w": "omega",
    "ball_x": "ball_x",
    "cv": "cmd_v",
    "cw": "cmd_omega",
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
        yaw=values["yaw"],
        v=values["v"],
        w=values["w"],
        ball_x=values["ball_x"],
        cv=values["cv"],
        cw=values["cw"],
    )
