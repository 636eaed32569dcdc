# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
"""Experience class `nav_experience`: critic, collect plan and abstractions.

Learning tasks: navigate_without_orientation. Parameters come from `nav_distribution`;
the default distribution is `medium_curves`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn import planlib
from rpllearn.planlib import Step

from .features import NavFeatures, nav_features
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
    "abstract_plain",
    "abstract_reflected",
    "end",
    "failure_out_of_bounds",
    "failure_time_out",
    "informative",
    "params_from_mapping",
    "routine_inputs_plain",
    "routine_inputs_reflected",
    "routine_outputs_plain",
    "routine_outputs_reflected",
    "start",
]

NAME = "nav_experience"
DEFAULT_DISTRIBUTION = "medium_curves"
Condition = Callable[[State, "Params", FloatArray, FloatArray], BoolArray]


@dataclass(frozen=True, slots=True)
class Params:
    """One parameterization per lane, SI."""

    x_s: FloatArray  # declared in m
    y_s: FloatArray  # declared in m
    theta_s: FloatArray  # declared in deg
    theta_end: FloatArray  # declared in deg
    rotation: FloatArray  # declared in deg/s
    translation: FloatArray  # declared in m/s


PARAMETERS: tuple[str, ...] = (
    "x_s",
    "y_s",
    "theta_s",
    "theta_end",
    "rotation",
    "translation",
)
PARAM_UNITS: dict[str, str] = {
    "x_s": "m",
    "y_s": "m",
    "theta_s": "deg",
    "theta_end": "deg",
    "rotation": "deg/s",
    "translation": "m/s",
}
PARAM_SI_FACTOR: dict[str, float] = {
    "x_s": 1.0,
    "y_s": 1.0,
    "theta_s": 0.017453292519943295,
    "theta_end": 0.017453292519943295,
    "rotation": 0.017453292519943295,
    "translation": 1.0,
}


def params_from_mapping(values: dict[str, FloatArray]) -> Params:
    """Build `Params` from SI arrays keyed by parameter name."""
    return Params(
        x_s=values["x_s"],
        y_s=values["y_s"],
        theta_s=values["theta_s"],
        theta_end=values["theta_end"],
        rotation=values["rotation"],
        translation=values["translation"],
    )


def _mask(value: BoolArray | bool, t: FloatArray) -> BoolArray:
    return np.broadcast_to(np.asarray(value, dtype=np.bool_), t.shape)


# --- the critic: detect method --------------------------------------------------------


def start(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Start condition. specs/agilo/experience.yaml:24: hypot(x - x_s, y - y_s) < 0.05 m
    and abs(angle_diff(theta, theta_s)) < 2 deg
    """
    return _mask(
        np.logical_and(
            (np.hypot((s.x - p.x_s), (s.y - p.y_s)) < 0.05),
            (np.abs(planlib.wrap_angle(s.theta - p.theta_s)) < 0.03490658503988659),
        ),
        t,
    )


def end(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """End condition. specs/agilo/experience.yaml:25: angle_diff(theta, theta_end) >= 0
    deg
    """
    return _mask(planlib.wrap_angle(s.theta - p.theta_end) >= 0.0, t)


def informative(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Informative: by default every episode that succeeded is informative."""
    return _mask(True, t)


def failure_out_of_bounds(
    s: State, p: Params, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """Failure `out_of_bounds` (restart). specs/agilo/experience.yaml:28: abs(x) > 6 m
    or abs(y) > 4 m
    """
    return _mask(np.logical_or((np.abs(s.x) > 6.0), (np.abs(s.y) > 4.0)), t)


def failure_time_out(
    s: State, p: Params, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """Failure `time_out` (abort). specs/agilo/experience.yaml:31: t - t_start > 12 s"""
    return _mask((t - t_start) > 12.0, t)


# (name, handler, condition), checked every cycle in this order.
FAILURES: tuple[tuple[str, str, Condition], ...] = (
    ("out_of_bounds", "restart", failure_out_of_bounds),
    ("time_out", "abort", failure_time_out),
)
MAX_ATTEMPTS = 3
# Standard deviation (SI) of the perturbation of each parameter on restart.
PERTURB: dict[str, float] = {"x_s": 0.1, "y_s": 0.1}


# --- the performance element: collect plan --------------------------------------------

Binding = Callable[[Params], FloatArray]


def _plan_0_go_to_x(p: Params) -> FloatArray:
    """x_s"""
    return np.broadcast_to(np.asarray(p.x_s, dtype=np.float64), p.x_s.shape)


def _plan_1_go_to_y(p: Params) -> FloatArray:
    """y_s"""
    return np.broadcast_to(np.asarray(p.y_s, dtype=np.float64), p.x_s.shape)


def _plan_2_go_to_theta(p: Params) -> FloatArray:
    """theta_s"""
    return np.broadcast_to(np.asarray(p.theta_s, dtype=np.float64), p.x_s.shape)


def _plan_3_drive_c_trans(p: Params) -> FloatArray:
    """translation"""
    return np.broadcast_to(np.asarray(p.translation, dtype=np.float64), p.x_s.shape)


def _plan_4_drive_c_rot(p: Params) -> FloatArray:
    """rotation"""
    return np.broadcast_to(np.asarray(p.rotation, dtype=np.float64), p.x_s.shape)


PLAN = Step(
    "seq",
    children=(
        Step(
            "go_to",
            bindings=(
                ("x", _plan_0_go_to_x),
                ("y", _plan_1_go_to_y),
                ("theta", _plan_2_go_to_theta),
            ),
            via="teleport",
            tolerance=0.05,
        ),
        Step(
            "drive",
            bindings=(
                ("c_trans", _plan_3_drive_c_trans),
                ("c_rot", _plan_4_drive_c_rot),
            ),
        ),
    ),
)


# --- abstractions ---------------------------------------------------------------------


def abstract_plain(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: NavFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `plain`: (d, phi) -> (c_trans, c_rot), declared units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = nav_features(s, s0, t, t_start, sf, tf)
    return {
        "d": f.d,
        "phi": f.phi / 0.017453292519943295,
        "c_trans": s.c_trans,
        "c_rot": s.c_rot / 0.017453292519943295,
        "elapsed": f.elapsed,
        "dtheta": f.dtheta / 0.017453292519943295,
    }


def routine_inputs_plain(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `plain`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 2) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.x)
    f = nav_features(goal, now, zero, zero)
    mask = np.zeros(zero.shape, dtype=np.bool_)
    columns = [
        f.d,
        f.phi / 0.017453292519943295,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_plain(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 2) routine outputs in declared units."""
    return {
        "c_trans": y[:, 0],
        "c_rot": y[:, 1] * 0.017453292519943295,
    }


def _reflect_reflected(
    s: State,
    s0: State,
    f: NavFeatures,
    t: FloatArray,
    t_start: FloatArray,
    sf: State,
    tf: FloatArray,
) -> BoolArray:
    """Reflection factor of `reflected`: phi < 0 deg -> negate phi, c_rot, dtheta.

    specs/agilo/experience.yaml:20
    """
    return _mask(f.phi < 0.0, t)


def abstract_reflected(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: NavFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `reflected`: (d, phi) -> (c_trans, c_rot), declared units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = nav_features(s, s0, t, t_start, sf, tf)
    sign = np.where(
        _reflect_reflected(
            s, s0, f, t, t_start, s if sf is None else sf, t if tf is None else tf
        ),
        -1.0,
        1.0,
    )
    return {
        "d": f.d,
        "phi": sign * f.phi / 0.017453292519943295,
        "c_trans": s.c_trans,
        "c_rot": sign * s.c_rot / 0.017453292519943295,
        "elapsed": f.elapsed,
        "dtheta": sign * f.dtheta / 0.017453292519943295,
    }


def routine_inputs_reflected(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `reflected`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 2) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.x)
    f = nav_features(goal, now, zero, zero)
    mask = _reflect_reflected(goal, now, f, zero, zero, goal, zero)
    sign = np.where(mask, -1.0, 1.0)
    columns = [
        f.d,
        sign * f.phi / 0.017453292519943295,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_reflected(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 2) routine outputs in declared units."""
    sign = np.where(mask, -1.0, 1.0)
    return {
        "c_trans": y[:, 0],
        "c_rot": sign * y[:, 1] * 0.017453292519943295,
    }


# Each takes (s, s0, t, t_start) and, optionally, the features already computed from
# them and the episodes' final states and times.
ABSTRACTIONS: dict[str, Callable[..., dict[str, FloatArray]]] = {
    "plain": abstract_plain,
    "reflected": abstract_reflected,
}
# The inverse of each abstraction, which a routine learned on it runs between.
ROUTINE_INPUTS: dict[str, Callable[[State, State], tuple[FloatArray, BoolArray]]] = {
    "plain": routine_inputs_plain,
    "reflected": routine_inputs_reflected,
}
ROUTINE_OUTPUTS: dict[str, Callable[[FloatArray, BoolArray], dict[str, FloatArray]]] = {
    "plain": routine_outputs_plain,
    "reflected": routine_outputs_reflected,
}
