"""The runtime library of generated plan packages: what every package uses, written once.

A generated `tasks` module holds only what its spec determines (goal classes, condition,
routine and metric functions, the robot's limits) and builds its `TASKS` from the record
types here; the runtime reads them by attribute, typed. numpy is the only dependency, so a
generated package stays cheap to import.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["MetricSpec", "RobotLimits", "RoutineSpec", "Step", "TaskSpec", "mask", "values"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def mask(value: BoolArray | bool, t: FloatArray) -> BoolArray:
    """A condition's value as a bool array over the lanes of `t`."""
    return np.broadcast_to(np.asarray(value, dtype=np.bool_), t.shape)


def values(value: FloatArray | float, t: FloatArray) -> FloatArray:
    """A quantity's value as a float array over the lanes of `t`."""
    return np.broadcast_to(np.asarray(value, dtype=np.float64), t.shape)


@dataclass(frozen=True, slots=True)
class Step:
    """A collect plan node: `seq`, `go_to`, `drive` or `wait`.

    `bindings` are (variable, function of the parameters) for `go_to` and `drive`;
    `duration` is a wait's; `until`, a function of the state, the parameters and the time,
    ends a `drive` or a `wait` (a wait may have only `until`).
    """

    op: str
    children: tuple[Step, ...] = ()
    bindings: tuple[tuple[str, Callable[..., FloatArray]], ...] = ()
    duration: Callable[..., FloatArray] | None = None
    via: str = "teleport"
    tolerance: float = 0.0
    until: Callable[..., BoolArray] | None = None


@dataclass(frozen=True, slots=True)
class RobotLimits:
    """The robot limits evaluation expressions read, SI (:data:`rpllearn.catalog.ROBOT_LIMITS`)."""

    max_speed: float
    max_accel: float
    max_turn_rate: float
    max_turn_accel: float


@dataclass(frozen=True)
class RoutineSpec:
    """The generated expressions of a routine: command outputs, its `until`, its steps."""

    name: str
    outputs: tuple[tuple[str, Callable[..., FloatArray]], ...]
    until: Callable[..., BoolArray] | None
    steps: tuple[RoutineSpec, ...]


@dataclass(frozen=True)
class MetricSpec:
    """A metric of an evaluation: its value, the value of a failed task, its lower bound."""

    name: str
    unit: str
    si_factor: float
    value: Callable[..., FloatArray]
    on_failure: Callable[..., FloatArray] | None
    lower_bound: Callable[..., FloatArray] | None


@dataclass(frozen=True)
class TaskSpec:
    """A control task's goal binding, conditions, routines and metrics, for the runtime."""

    name: str
    goal_type: type
    goal_binds: tuple[tuple[str, str], ...]  # goal parameter -> state variable
    goal_units: tuple[tuple[str, str], ...]
    success: tuple[tuple[str, Callable[..., BoolArray]], ...]
    failure: tuple[tuple[str, Callable[..., BoolArray]], ...]
    routines: tuple[RoutineSpec, ...]
    metrics: tuple[MetricSpec, ...]
