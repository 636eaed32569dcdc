# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""Experience class `sink_experience`: critic, collect plan and abstractions.

Learning tasks: reach. Parameters come from `sink_parameters`; the default distribution
is `grid`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn import planlib
from rpllearn.planlib import Step

from .features import SinkFeatures, sink_features
from .state import BoolArray, FloatArray, State

__all__ = [
    "ABSTRACTIONS",
    "DEFAULT_DISTRIBUTION",
    "FAILURES",
    "MAX_ATTEMPTS",
    "NAME",
    "PARAMETERS",
    "PARAM_SI_FACTOR",
    "PARAM_UNITS",
    "PERTURB",
    "PLAN",
    "ROUTINE_INPUTS",
    "ROUTINE_OUTPUTS",
    "Binding",
    "Condition",
    "Params",
    "abstract_mirrored",
    "abstract_tuple_only",
    "end",
    "failure_lost",
    "failure_stalled",
    "informative",
    "params_from_mapping",
    "routine_inputs_mirrored",
    "routine_inputs_tuple_only",
    "routine_outputs_mirrored",
    "routine_outputs_tuple_only",
    "start",
]

NAME = "sink_experience"
DEFAULT_DISTRIBUTION = "grid"
Condition = Callable[[State, "Params", FloatArray, FloatArray], BoolArray]


@dataclass(frozen=True, slots=True)
class Params:
    """One parameterization per lane, SI."""

    x0: FloatArray  # declared in mm
    y0: FloatArray  # declared in m
    yaw0: FloatArray  # declared in deg
    speed: FloatArray  # declared in m/s
    turn: FloatArray  # declared in deg/s
    hold: FloatArray  # declared in ms


PARAMETERS: tuple[str, ...] = ("x0", "y0", "yaw0", "speed", "turn", "hold")
PARAM_UNITS: dict[str, str] = {
    "x0": "mm",
    "y0": "m",
    "yaw0": "deg",
    "speed": "m/s",
    "turn": "deg/s",
    "hold": "ms",
}
PARAM_SI_FACTOR: dict[str, float] = {
    "x0": 0.001,
    "y0": 1.0,
    "yaw0": 0.017453292519943295,
    "speed": 1.0,
    "turn": 0.017453292519943295,
    "hold": 0.001,
}


def params_from_mapping(values: dict[str, FloatArray]) -> Params:
    """Build `Params` from SI arrays keyed by parameter name."""
    return Params(
        x0=values["x0"],
        y0=values["y0"],
        yaw0=values["yaw0"],
        speed=values["speed"],
        turn=values["turn"],
        hold=values["hold"],
    )


def _mask(value: BoolArray | bool, t: FloatArray) -> BoolArray:
    return np.broadcast_to(np.asarray(value, dtype=np.bool_), t.shape)


# --- the critic: detect method --------------------------------------------------------


def start(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Start condition. tests/compiler/data/kitchen_sink/rest.yaml:46: hypot(x - x0, y -
    y0) < 5 cm and abs(angle_diff(yaw, yaw0)) < 3 deg
    """
    return _mask(
        np.logical_and(
            (np.hypot((s.x - p.x0), (s.y - p.y0)) < 0.05),
            (np.abs(planlib.wrap_angle(s.yaw - p.yaw0)) < 0.05235987755982989),
        ),
        t,
    )


def end(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """End condition. tests/compiler/data/kitchen_sink/rest.yaml:47: t - t_start >= hold
    or v > 3 km/h
    """
    return _mask(
        np.logical_or(((t - t_start) >= p.hold), (s.v > 0.8333333333333334)), t
    )


def informative(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Informative. tests/compiler/data/kitchen_sink/rest.yaml:48: abs(w) < 2 rad/s"""
    return _mask(np.abs(s.w) < 2.0, t)


def failure_lost(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Failure `lost` (restart). tests/compiler/data/kitchen_sink/rest.yaml:50: abs(x) >
    4900 mm
    """
    return _mask(np.abs(s.x) > 4.9, t)


def failure_stalled(
    s: State, p: Params, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """Failure `stalled` (abort). tests/compiler/data/kitchen_sink/rest.yaml:51: t -
    t_start > 5 s and v < 1 cm/s
    """
    return _mask(np.logical_and(((t - t_start) > 5.0), (s.v < 0.01)), t)


# (name, handler, condition), checked every cycle in this order.
FAILURES: tuple[tuple[str, str, Condition], ...] = (
    ("lost", "restart", failure_lost),
    ("stalled", "abort", failure_stalled),
)
MAX_ATTEMPTS = 2
# Standard deviation (SI) of the perturbation of each parameter on restart.
PERTURB: dict[str, float] = {"x0": 0.02, "yaw0": 0.017453292519943295}


# --- the performance element: collect plan --------------------------------------------

Binding = Callable[[Params], FloatArray]


def _plan_0_go_to_x(p: Params) -> FloatArray:
    """x0"""
    return np.broadcast_to(np.asarray(p.x0, dtype=np.float64), p.x0.shape)


def _plan_1_go_to_y(p: Params) -> FloatArray:
    """y0"""
    return np.broadcast_to(np.asarray(p.y0, dtype=np.float64), p.x0.shape)


def _plan_2_go_to_yaw(p: Params) -> FloatArray:
    """yaw0"""
    return np.broadcast_to(np.asarray(p.yaw0, dtype=np.float64), p.x0.shape)


def _plan_3_drive_cv(p: Params) -> FloatArray:
    """speed"""
    return np.broadcast_to(np.asarray(p.speed, dtype=np.float64), p.x0.shape)


def _plan_4_drive_cw(p: Params) -> FloatArray:
    """turn * 0.5"""
    return np.broadcast_to(np.asarray(p.turn * 0.5, dtype=np.float64), p.x0.shape)


def _plan_5_wait(p: Params) -> FloatArray:
    """hold"""
    return np.broadcast_to(np.asarray(p.hold, dtype=np.float64), p.x0.shape)


def _plan_6_drive_cv(p: Params) -> FloatArray:
    """0 m/s"""
    return np.broadcast_to(np.asarray(0.0, dtype=np.float64), p.x0.shape)


def _plan_7_drive_cw(p: Params) -> FloatArray:
    """0 deg/s"""
    return np.broadcast_to(np.asarray(0.0, dtype=np.float64), p.x0.shape)


def _plan_8_wait(p: Params) -> FloatArray:
    """100 ms"""
    return np.broadcast_to(np.asarray(0.1, dtype=np.float64), p.x0.shape)


PLAN = Step(
    "seq",
    children=(
        Step(
            "go_to",
            bindings=(
                ("x", _plan_0_go_to_x),
                ("y", _plan_1_go_to_y),
                ("yaw", _plan_2_go_to_yaw),
            ),
            via="teleport",
            tolerance=0.01,
        ),
        Step(
            "seq",
            children=(
                Step(
                    "drive",
                    bindings=(("cv", _plan_3_drive_cv), ("cw", _plan_4_drive_cw)),
                ),
                Step("wait", duration=_plan_5_wait),
                Step(
                    "drive",
                    bindings=(("cv", _plan_6_drive_cv), ("cw", _plan_7_drive_cw)),
                ),
                Step("wait", duration=_plan_8_wait),
            ),
        ),
    ),
)


# --- abstractions ---------------------------------------------------------------------


def abstract_tuple_only(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: SinkFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `tuple_only`: (dist, bearing, v, speed_ratio, shaped, near), declared
    units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = sink_features(s, s0, t, t_start, sf, tf)
    return {
        "dist": f.dist,
        "bearing": f.bearing / 0.017453292519943295,
        "v": s.v / 0.2777777777777778,
        "speed_ratio": f.speed_ratio,
        "shaped": f.shaped,
        "near": f.near / 0.001,
    }


def routine_inputs_tuple_only(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `tuple_only`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 6) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.x)
    f = sink_features(goal, now, zero, zero)
    mask = np.zeros(zero.shape, dtype=np.bool_)
    columns = [
        f.dist,
        f.bearing / 0.017453292519943295,
        goal.v / 0.2777777777777778,
        f.speed_ratio,
        f.shaped,
        f.near / 0.001,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_tuple_only(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 0) routine outputs in declared units."""
    return {}


def _reflect_mirrored(
    s: State,
    s0: State,
    f: SinkFeatures,
    t: FloatArray,
    t_start: FloatArray,
    sf: State,
    tf: FloatArray,
) -> BoolArray:
    """Reflection factor of `mirrored`: bearing < 0 deg and (t - t_start > 0 s or not
    initial(x) > 10 m) -> negate bearing, cw, w, heading_change.

    tests/compiler/data/kitchen_sink/rest.yaml:42
    """
    return _mask(
        np.logical_and(
            (f.bearing < 0.0),
            np.logical_or(((t - t_start) > 0.0), np.logical_not(s0.x > 10.0)),
        ),
        t,
    )


def abstract_mirrored(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: SinkFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `mirrored`: (dist, bearing, w) -> (cv, cw), declared units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = sink_features(s, s0, t, t_start, sf, tf)
    sign = np.where(
        _reflect_mirrored(
            s, s0, f, t, t_start, s if sf is None else sf, t if tf is None else tf
        ),
        -1.0,
        1.0,
    )
    return {
        "dist": f.dist,
        "bearing": sign * f.bearing / 0.017453292519943295,
        "w": sign * s.w,
        "cv": s.cv,
        "cw": sign * s.cw / 0.017453292519943295,
        "elapsed": f.elapsed / 0.001,
        "heading_change": sign * f.heading_change,
        "dx": f.dx / 0.01,
    }


def routine_inputs_mirrored(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `mirrored`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 3) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.x)
    f = sink_features(goal, now, zero, zero)
    mask = _reflect_mirrored(goal, now, f, zero, zero, goal, zero)
    sign = np.where(mask, -1.0, 1.0)
    columns = [
        f.dist,
        sign * f.bearing / 0.017453292519943295,
        sign * goal.w,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_mirrored(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 2) routine outputs in declared units."""
    sign = np.where(mask, -1.0, 1.0)
    return {
        "cv": y[:, 0],
        "cw": sign * y[:, 1] * 0.017453292519943295,
    }


# Each takes (s, s0, t, t_start) and, optionally, the features already computed from
# them and the episodes' final states and times.
ABSTRACTIONS: dict[str, Callable[..., dict[str, FloatArray]]] = {
    "tuple_only": abstract_tuple_only,
    "mirrored": abstract_mirrored,
}
# The inverse of each abstraction, which a routine learned on it runs between.
ROUTINE_INPUTS: dict[str, Callable[[State, State], tuple[FloatArray, BoolArray]]] = {
    "tuple_only": routine_inputs_tuple_only,
    "mirrored": routine_inputs_mirrored,
}
ROUTINE_OUTPUTS: dict[str, Callable[[FloatArray, BoolArray], dict[str, FloatArray]]] = {
    "tuple_only": routine_outputs_tuple_only,
    "mirrored": routine_outputs_mirrored,
}
