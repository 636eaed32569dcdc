# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""Experience class `spin_experience`: critic, collect plan and abstractions.

Learning tasks: face_heading. Parameters come from `spin_parameters`; the default
distribution is `spins`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn.planlib import Step

from .features import SpinFeatures, spin_features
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
    "abstract_by_turn",
    "abstract_mirrored",
    "end",
    "failure_slipped",
    "informative",
    "params_from_mapping",
    "routine_inputs_by_turn",
    "routine_inputs_mirrored",
    "routine_outputs_by_turn",
    "routine_outputs_mirrored",
    "start",
]

NAME = "spin_experience"
DEFAULT_DISTRIBUTION = "spins"
Condition = Callable[[State, "Params", FloatArray, FloatArray], BoolArray]


@dataclass(frozen=True, slots=True)
class Params:
    """One parameterization per lane, SI."""

    home_x: FloatArray  # declared in cm
    home_y: FloatArray  # declared in cm
    home_heading: FloatArray  # declared in rad
    spin: FloatArray  # declared in rad/s
    run_time: FloatArray  # declared in s


PARAMETERS: tuple[str, ...] = ("home_x", "home_y", "home_heading", "spin", "run_time")
PARAM_UNITS: dict[str, str] = {
    "home_x": "cm",
    "home_y": "cm",
    "home_heading": "rad",
    "spin": "rad/s",
    "run_time": "s",
}
PARAM_SI_FACTOR: dict[str, float] = {
    "home_x": 0.01,
    "home_y": 0.01,
    "home_heading": 1.0,
    "spin": 1.0,
    "run_time": 1.0,
}


def params_from_mapping(values: dict[str, FloatArray]) -> Params:
    """Build `Params` from SI arrays keyed by parameter name."""
    return Params(
        home_x=values["home_x"],
        home_y=values["home_y"],
        home_heading=values["home_heading"],
        spin=values["spin"],
        run_time=values["run_time"],
    )


def _mask(value: BoolArray | bool, t: FloatArray) -> BoolArray:
    return np.broadcast_to(np.asarray(value, dtype=np.bool_), t.shape)


# --- the critic: detect method --------------------------------------------------------


def start(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Start condition. tests/data/spin_skill/spin.yaml:19: hypot(px - home_x, py -
    home_y) < 3 cm
    """
    return _mask(np.hypot((s.px - p.home_x), (s.py - p.home_y)) < 0.03, t)


def end(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """End condition. tests/data/spin_skill/spin.yaml:20: t - t_start >= run_time"""
    return _mask((t - t_start) >= p.run_time, t)


def informative(s: State, p: Params, t: FloatArray, t_start: FloatArray) -> BoolArray:
    """Informative: by default every episode that succeeded is informative."""
    return _mask(True, t)


def failure_slipped(
    s: State, p: Params, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """Failure `slipped` (abort). tests/data/spin_skill/spin.yaml:22: hypot(px - home_x,
    py - home_y) > 50 cm
    """
    return _mask(np.hypot((s.px - p.home_x), (s.py - p.home_y)) > 0.5, t)


# (name, handler, condition), checked every cycle in this order.
FAILURES: tuple[tuple[str, str, Condition], ...] = (
    ("slipped", "abort", failure_slipped),
)
MAX_ATTEMPTS = 3
# Standard deviation (SI) of the perturbation of each parameter on restart.
PERTURB: dict[str, float] = {}


# --- the performance element: collect plan --------------------------------------------

Binding = Callable[[Params], FloatArray]


def _plan_0_go_to_px(p: Params) -> FloatArray:
    """home_x"""
    return np.broadcast_to(np.asarray(p.home_x, dtype=np.float64), p.home_x.shape)


def _plan_1_go_to_py(p: Params) -> FloatArray:
    """home_y"""
    return np.broadcast_to(np.asarray(p.home_y, dtype=np.float64), p.home_x.shape)


def _plan_2_go_to_heading(p: Params) -> FloatArray:
    """home_heading"""
    return np.broadcast_to(np.asarray(p.home_heading, dtype=np.float64), p.home_x.shape)


def _plan_3_drive_cmd_speed(p: Params) -> FloatArray:
    """0 cm/s"""
    return np.broadcast_to(np.asarray(0.0, dtype=np.float64), p.home_x.shape)


def _plan_4_drive_cmd_turn(p: Params) -> FloatArray:
    """spin"""
    return np.broadcast_to(np.asarray(p.spin, dtype=np.float64), p.home_x.shape)


def _plan_5_wait(p: Params) -> FloatArray:
    """run_time + 1 s"""
    return np.broadcast_to(
        np.asarray(p.run_time + 1.0, dtype=np.float64), p.home_x.shape
    )


PLAN = Step(
    "seq",
    children=(
        Step(
            "go_to",
            bindings=(
                ("px", _plan_0_go_to_px),
                ("py", _plan_1_go_to_py),
                ("heading", _plan_2_go_to_heading),
            ),
            via="teleport",
            tolerance=0.02,
        ),
        Step(
            "drive",
            bindings=(
                ("cmd_speed", _plan_3_drive_cmd_speed),
                ("cmd_turn", _plan_4_drive_cmd_turn),
            ),
        ),
        Step("wait", duration=_plan_5_wait),
    ),
)


# --- abstractions ---------------------------------------------------------------------


def abstract_by_turn(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: SpinFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `by_turn`: (turned) -> (cmd_turn), declared units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = spin_features(s, s0, t, t_start, sf, tf)
    return {
        "turned": f.turned,
        "cmd_turn": s.cmd_turn,
        "duration": f.duration / 0.001,
        "drift": f.drift / 0.01,
    }


def routine_inputs_by_turn(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `by_turn`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 1) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.px)
    f = spin_features(goal, now, zero, zero)
    mask = np.zeros(zero.shape, dtype=np.bool_)
    columns = [
        f.turned,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_by_turn(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 1) routine outputs in declared units."""
    return {
        "cmd_turn": y[:, 0],
    }


def _reflect_mirrored(
    s: State,
    s0: State,
    f: SpinFeatures,
    t: FloatArray,
    t_start: FloatArray,
    sf: State,
    tf: FloatArray,
) -> BoolArray:
    """Reflection factor of `mirrored`: turned < 0 rad -> negate turned, cmd_turn.

    tests/data/spin_skill/spin.yaml:16
    """
    return _mask(f.turned < 0.0, t)


def abstract_mirrored(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    f: SpinFeatures | None = None,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> dict[str, FloatArray]:
    """Abstraction `mirrored`: (turned) -> (cmd_turn), declared units.

    `sf` is the state at the end of each row's episode and `tf` the time it ended (`s`
    and `t` if not given).
    """
    if f is None:
        f = spin_features(s, s0, t, t_start, sf, tf)
    sign = np.where(
        _reflect_mirrored(
            s, s0, f, t, t_start, s if sf is None else sf, t if tf is None else tf
        ),
        -1.0,
        1.0,
    )
    return {
        "turned": sign * f.turned,
        "cmd_turn": sign * s.cmd_turn,
        "duration": f.duration / 0.001,
    }


def routine_inputs_mirrored(now: State, goal: State) -> tuple[FloatArray, BoolArray]:
    """Inputs of a routine learned on `mirrored`, to get from `now` to `goal`.

    The features are evaluated as if the experience had started in `now` and reached
    `goal` (the current state with the goal's variables set). Returns the
    (n, 1) inputs in declared units and the reflection mask.
    """
    zero = np.zeros_like(now.px)
    f = spin_features(goal, now, zero, zero)
    mask = _reflect_mirrored(goal, now, f, zero, zero, goal, zero)
    sign = np.where(mask, -1.0, 1.0)
    columns = [
        sign * f.turned,
    ]
    return np.stack(columns, axis=1), mask


def routine_outputs_mirrored(y: FloatArray, mask: BoolArray) -> dict[str, FloatArray]:
    """SI values of the outputs from the (n, 1) routine outputs in declared units."""
    sign = np.where(mask, -1.0, 1.0)
    return {
        "cmd_turn": sign * y[:, 0],
    }


# Each takes (s, s0, t, t_start) and, optionally, the features already computed from
# them and the episodes' final states and times.
ABSTRACTIONS: dict[str, Callable[..., dict[str, FloatArray]]] = {
    "by_turn": abstract_by_turn,
    "mirrored": abstract_mirrored,
}
# The inverse of each abstraction, which a routine learned on it runs between.
ROUTINE_INPUTS: dict[str, Callable[[State, State], tuple[FloatArray, BoolArray]]] = {
    "by_turn": routine_inputs_by_turn,
    "mirrored": routine_inputs_mirrored,
}
ROUTINE_OUTPUTS: dict[str, Callable[[FloatArray, BoolArray], dict[str, FloatArray]]] = {
    "by_turn": routine_outputs_by_turn,
    "mirrored": routine_outputs_mirrored,
}
