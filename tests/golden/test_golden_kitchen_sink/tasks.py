# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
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
    "ReachGoal",
]


# The limits of the robot `pioneer_default` that evaluation expressions read, SI.
LIMITS = RobotLimits(
    max_speed=1.2, max_accel=1.5, max_turn_rate=7.2727272727272725, max_turn_accel=6.0
)


@dataclass(frozen=True, slots=True)
class ReachGoal:
    """Goal of `reach`, SI."""

    x_goal: FloatArray  # binds x, declared in mm
    y_goal: FloatArray  # binds y, declared in m


def reach__success_close(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:73: hypot(x - x_goal, y - y_goal) < 10
    cm
    """
    return _mask(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.1, t)


def reach__success_stopped(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:74: abs(v) < 0.01 m/s and hypot(x -
    x_goal, y - y_goal) < 20 cm
    """
    return _mask(
        np.logical_and(
            (np.abs(s.v) < 0.01), (np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.2)
        ),
        t,
    )


def reach__failure_timeout(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:76: t - t_start > 20 s"""
    return _mask((t - t_start) > 20.0, t)


reach__r2__p_gain = 0.8


def reach__r2__out_cv(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:82: clip(gain * hypot(x - x_goal, y -
    y_goal), 0 m/s, 1 m/s)
    """
    return _values(
        np.clip(
            (reach__r2__p_gain * np.hypot((s.x - g.x_goal), (s.y - g.y_goal))), 0.0, 1.0
        ),
        t,
    )


def reach__r2__out_cw(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:83: 3 * angle_diff(atan2(y_goal - y,
    x_goal - x), yaw) / 1 s
    """
    return _values(
        (
            3.0
            * planlib.wrap_angle(np.arctan2((g.y_goal - s.y), (g.x_goal - s.x)) - s.yaw)
        )
        / 1.0,
        t,
    )


def reach__r3_s0__until(
    s: State, g: ReachGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:87: t - t_start > 2 s or
    abs(angle_diff(yaw, 0 deg)) > 80 deg
    """
    return _mask(
        np.logical_or(
            ((t - t_start) > 2.0),
            (np.abs(planlib.wrap_angle(s.yaw - 0.0)) > 1.3962634015954636),
        ),
        t,
    )


def reach__metric_miss__value(
    s: State,
    s0: State,
    g: ReachGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:106: hypot(x - x_goal, y - y_goal)"""
    return _values(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)), t)


def reach__metric_time__value(
    s: State,
    s0: State,
    g: ReachGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:108: t - t_start"""
    return _values(t - t_start, t)


def reach__metric_time__on_failure(
    s: State,
    s0: State,
    g: ReachGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:110: time_limit"""
    return _values(time_limit, t)


def reach__metric_time__lower_bound(
    s: State,
    s0: State,
    g: ReachGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """tests/compiler/data/kitchen_sink/rest.yaml:111: min_travel_time(hypot(x_goal -
    initial(x), y_goal - initial(y)), initial(v), max_speed, max_accel)
    """
    return _values(
        planlib.min_travel_time(
            np.hypot((g.x_goal - s0.x), (g.y_goal - s0.y)),
            s0.v,
            LIMITS.max_speed,
            LIMITS.max_accel,
        ),
        t,
    )


TASKS: dict[str, TaskSpec] = {
    "reach": TaskSpec(
        name="reach",
        goal_type=ReachGoal,
        goal_binds=(("x_goal", "x"), ("y_goal", "y")),
        goal_units=(("x_goal", "mm"), ("y_goal", "m")),
        success=(("close", reach__success_close), ("stopped", reach__success_stopped)),
        failure=(("timeout", reach__failure_timeout),),
        routines=(
            RoutineSpec(
                name="learned",
                outputs=(),
                until=None,
                steps=(),
            ),
            RoutineSpec(
                name="pursuit",
                outputs=(),
                until=None,
                steps=(),
            ),
            RoutineSpec(
                name="proportional",
                outputs=(("cv", reach__r2__out_cv), ("cw", reach__r2__out_cw)),
                until=None,
                steps=(),
            ),
            RoutineSpec(
                name="staged",
                outputs=(),
                until=None,
                steps=(
                    RoutineSpec(
                        name="staged.0",
                        outputs=(),
                        until=reach__r3_s0__until,
                        steps=(),
                    ),
                    RoutineSpec(
                        name="staged.1",
                        outputs=(),
                        until=None,
                        steps=(),
                    ),
                ),
            ),
        ),
        metrics=(
            MetricSpec(
                name="miss",
                unit="cm",
                si_factor=0.01,
                value=reach__metric_miss__value,
                on_failure=None,
                lower_bound=None,
            ),
            MetricSpec(
                name="time",
                unit="ms",
                si_factor=0.001,
                value=reach__metric_time__value,
                on_failure=reach__metric_time__on_failure,
                lower_bound=reach__metric_time__lower_bound,
            ),
        ),
    ),
}
