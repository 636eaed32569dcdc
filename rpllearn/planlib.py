"""The runtime library of generated plan packages: what every package uses, written once.

A generated `tasks` module holds only what its spec determines (goal classes, condition,
routine and metric functions, the robot's limits) and builds its `TASKS` from the record
types here; the runtime reads them by attribute, typed. The expression language's functions
that are more than one numpy call (`wrap_angle`, `angle_diff`, `min_travel_time`) are
computed here, by the generated code and by the expression interpreter alike. numpy is the
only dependency, so a generated package stays cheap to import.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rpllearn.angles import wrapped
from rpllearn.arrays import BoolArray, FloatArray

__all__ = [
    "Measured",
    "MetricSpec",
    "RobotLimits",
    "RoutineSpec",
    "Step",
    "TaskSpec",
    "mask",
    "min_travel_time",
    "values",
    "wrap_angle",
]


def mask(value: BoolArray | bool, t: FloatArray) -> BoolArray:
    """A condition's value as a bool array over the lanes of `t`."""
    return np.broadcast_to(np.asarray(value, dtype=np.bool_), t.shape)


def values(value: FloatArray | float, t: FloatArray) -> FloatArray:
    """A quantity's value as a float array over the lanes of `t`."""
    return np.broadcast_to(np.asarray(value, dtype=np.float64), t.shape)


def wrap_angle(a: ArrayLike) -> FloatArray:
    """``a`` wrapped into ``[-pi, pi)``: the expression language's ``wrap_angle(a)`` (and
    ``angle_diff(a, b)``, which is ``wrap_angle(a - b)``)."""
    return wrapped(a)


def min_travel_time(d: ArrayLike, v0: ArrayLike, v_max: ArrayLike, a_max: ArrayLike) -> FloatArray:
    """``min_travel_time(distance, v0, v_max, a_max)`` over SI arrays.

    The least time to cover ``distance`` starting at speed ``v0`` along it, with top speed
    ``v_max`` and acceleration limit ``a_max``, without having to stop at the end: accelerate
    to ``v_max``, then cruise. ``v0`` is clipped into ``[0, v_max]`` (moving away, or faster
    than allowed, is treated as the bounding case) and a negative ``distance`` counts as 0, so
    the result is a lower bound, never below ``distance / v_max`` and never negative. With
    ``u`` the clipped speed and ``x`` the distance, reaching ``v_max`` takes
    ``r = (v_max - u) / a_max`` and the distance ``e = (v_max**2 - u**2) / (2 a_max)``; the
    time is ``r + (x - e) / v_max`` if ``x >= e``, else ``(sqrt(u**2 + 2 a_max x) - u) / a_max``,
    computed as ``2 x / (sqrt(u**2 + 2 a_max x) + u)`` so that short distances keep their
    precision (the subtraction would cancel) and ``x = u = 0`` gives 0.

    Limits must be positive: ``v_max <= 0``, ``a_max <= 0`` or a nan argument give nan, never
    an error. An infinite ``a_max`` or ``v_max`` means no such limit. Quiet for finite
    arguments and finite positive limits; otherwise it may warn (as ``x / 0`` does).
    """
    dist, speed, top, acc = (np.asarray(a, np.float64) for a in (d, v0, v_max, a_max))
    x = np.maximum(dist, 0.0)
    u = np.minimum(np.maximum(speed, 0.0), top)
    r = (top - u) / acc
    e = (top - u) * (top + u) / (2.0 * acc)
    # u**2 + 2 a x >= 0 for valid limits; the max only keeps masked lanes (a < 0) quiet.
    w = np.sqrt(np.maximum(u * u + 2.0 * acc * x, 0.0)) + u
    # w is 0 only for x = u = 0, where the time is 0; a nan w stays nan.
    t = np.where(x >= e, r + (x - e) / top, 2.0 * x / np.where(w == 0.0, 1.0, w))
    out: FloatArray = np.where((top > 0.0) & (acc > 0.0), t, np.nan)
    return out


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
class Measured:
    """A named value in its declared unit, and the factor that converts it to SI
    (value_si = value * si_factor)."""

    name: str
    unit: str
    si_factor: float


@dataclass(frozen=True)
class MetricSpec(Measured):
    """A metric of an evaluation: its value, the value of a failed task, its lower bound."""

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
