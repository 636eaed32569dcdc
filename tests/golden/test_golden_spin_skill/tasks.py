# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""Control tasks: goals, success and failure conditions, routines and metrics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from rpllearn import planlib
from rpllearn.planlib import MetricSpec, RobotLimits, RoutineSpec, TaskSpec
from rpllearn.planlib import mask as _mask
from rpllearn.planlib import values as _values

from .state import BoolArray, FloatArray, State

__all__ = [
    "LIMITS",
    "TASKS",
    "FaceHeadingGoal",
]


# The limits of the robot `small_diff_drive` that evaluation expressions read, SI.
LIMITS = RobotLimits(
    max_speed=0.8, max_accel=1.5, max_turn_rate=6.4, max_turn_accel=6.0
)


@dataclass(frozen=True, slots=True)
class FaceHeadingGoal:
    """Goal of `face_heading`, SI."""

    heading_goal: FloatArray  # binds heading, declared in rad


def face_heading__success_facing(
    s: State, g: FaceHeadingGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/data/spin_skill/spin.yaml:63: abs(angle_diff(heading, heading_goal)) < 0.05
    rad
    """
    return _mask(np.abs(planlib.wrap_angle(s.heading - g.heading_goal)) < 0.05, t)


def face_heading__failure_too_slow(
    s: State, g: FaceHeadingGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/data/spin_skill/spin.yaml:65: t - t_start > 10 s"""
    return _mask((t - t_start) > 10.0, t)


def face_heading__metric_heading_error__value(
    s: State,
    s0: State,
    g: FaceHeadingGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/data/spin_skill/spin.yaml:83: abs(angle_diff(heading, heading_goal))"""
    return _values(np.abs(planlib.wrap_angle(s.heading - g.heading_goal)), t)


def face_heading__metric_time__value(
    s: State,
    s0: State,
    g: FaceHeadingGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/data/spin_skill/spin.yaml:85: t - t_start"""
    return _values(t - t_start, t)


def face_heading__metric_time__on_failure(
    s: State,
    s0: State,
    g: FaceHeadingGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/data/spin_skill/spin.yaml:87: time_limit"""
    return _values(time_limit, t)


def face_heading__metric_time__lower_bound(
    s: State,
    s0: State,
    g: FaceHeadingGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/data/spin_skill/spin.yaml:90: min_travel_time(abs(angle_diff(heading_goal,
    initial(heading))), sign(angle_diff(heading_goal, initial(heading))) *
    initial(turn_rate), max_turn_rate, max_turn_accel)
    """
    return _values(
        planlib.min_travel_time(
            np.abs(planlib.wrap_angle(g.heading_goal - s0.heading)),
            (np.sign(planlib.wrap_angle(g.heading_goal - s0.heading)) * s0.turn_rate),
            LIMITS.max_turn_rate,
            LIMITS.max_turn_accel,
        ),
        t,
    )


def face_heading__metric_drift__value(
    s: State,
    s0: State,
    g: FaceHeadingGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/data/spin_skill/spin.yaml:93: hypot(px - initial(px), py - initial(py))"""
    return _values(np.hypot((s.px - s0.px), (s.py - s0.py)), t)


TASKS: dict[str, TaskSpec] = {
    "face_heading": TaskSpec(
        name="face_heading",
        goal_type=FaceHeadingGoal,
        goal_binds=(("heading_goal", "heading"),),
        goal_units=(("heading_goal", "rad"),),
        success=(("facing", face_heading__success_facing),),
        failure=(("too_slow", face_heading__failure_too_slow),),
        routines=(
            RoutineSpec(
                name="learned_turn",
                outputs=(),
                until=None,
                steps=(),
            ),
            RoutineSpec(
                name="programmed_turn",
                outputs=(),
                until=None,
                steps=(),
            ),
        ),
        metrics=(
            MetricSpec(
                name="heading_error",
                unit="deg",
                si_factor=0.017453292519943295,
                value=face_heading__metric_heading_error__value,
                on_failure=None,
                lower_bound=None,
            ),
            MetricSpec(
                name="time",
                unit="s",
                si_factor=1.0,
                value=face_heading__metric_time__value,
                on_failure=face_heading__metric_time__on_failure,
                lower_bound=face_heading__metric_time__lower_bound,
            ),
            MetricSpec(
                name="drift",
                unit="cm",
                si_factor=0.01,
                value=face_heading__metric_drift__value,
                on_failure=None,
                lower_bound=None,
            ),
        ),
    ),
}
