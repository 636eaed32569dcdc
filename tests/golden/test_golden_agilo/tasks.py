# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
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
    "NavigateWithOrientationGoal",
    "NavigateWithoutOrientationGoal",
]


# The limits of the robot `pioneer1` that evaluation expressions read, SI.
LIMITS = RobotLimits(
    max_speed=1.2, max_accel=1.5, max_turn_rate=7.2727272727272725, max_turn_accel=6.0
)


@dataclass(frozen=True, slots=True)
class NavigateWithoutOrientationGoal:
    """Goal of `navigate_without_orientation`, SI."""

    x_goal: FloatArray  # binds x, declared in m
    y_goal: FloatArray  # binds y, declared in m


def navigate_without_orientation__success_reached(
    s: State, g: NavigateWithoutOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:13: hypot(x - x_goal, y - y_goal) < 0.15 m"""
    return _mask(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.15, t)


def navigate_without_orientation__failure_time_out(
    s: State, g: NavigateWithoutOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:16: t - t_start > 30 s"""
    return _mask((t - t_start) > 30.0, t)


def navigate_without_orientation__failure_out_of_bounds(
    s: State, g: NavigateWithoutOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:18: abs(x) > 6 m or abs(y) > 4 m"""
    return _mask(np.logical_or((np.abs(s.x) > 6.0), (np.abs(s.y) > 4.0)), t)


@dataclass(frozen=True, slots=True)
class NavigateWithOrientationGoal:
    """Goal of `navigate_with_orientation`, SI."""

    x_goal: FloatArray  # binds x, declared in m
    y_goal: FloatArray  # binds y, declared in m
    theta_goal: FloatArray  # binds theta, declared in deg


def navigate_with_orientation__success_reached(
    s: State, g: NavigateWithOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:37: hypot(x - x_goal, y - y_goal) < 0.2 m and
    abs(angle_diff(theta, theta_goal)) < 5 deg
    """
    return _mask(
        np.logical_and(
            (np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.2),
            (np.abs(planlib.wrap_angle(s.theta - g.theta_goal)) < 0.08726646259971647),
        ),
        t,
    )


def navigate_with_orientation__failure_time_out(
    s: State, g: NavigateWithOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:40: t - t_start > 40 s"""
    return _mask((t - t_start) > 40.0, t)


def navigate_with_orientation__failure_out_of_bounds(
    s: State, g: NavigateWithOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:42: abs(x) > 6 m or abs(y) > 4 m"""
    return _mask(np.logical_or((np.abs(s.x) > 6.0), (np.abs(s.y) > 4.0)), t)


def navigate_with_orientation__r0_s0__until(
    s: State, g: NavigateWithOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:55: hypot(x - x_goal, y - y_goal) < 0.15 m"""
    return _mask(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.15, t)


def navigate_with_orientation__r0_s1__until(
    s: State, g: NavigateWithOrientationGoal, t: FloatArray, t_start: FloatArray
) -> BoolArray:
    """specs/agilo/tasks.yaml:59: hypot(x - x_goal, y - y_goal) < 0.1 m"""
    return _mask(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)) < 0.1, t)


def navigate_with_orientation__metric_position_error__value(
    s: State,
    s0: State,
    g: NavigateWithOrientationGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """specs/agilo/tasks.yaml:82: hypot(x - x_goal, y - y_goal)"""
    return _values(np.hypot((s.x - g.x_goal), (s.y - g.y_goal)), t)


def navigate_with_orientation__metric_angle_deviation__value(
    s: State,
    s0: State,
    g: NavigateWithOrientationGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """specs/agilo/tasks.yaml:85: abs(angle_diff(theta, theta_goal))"""
    return _values(np.abs(planlib.wrap_angle(s.theta - g.theta_goal)), t)


def navigate_with_orientation__metric_time__value(
    s: State,
    s0: State,
    g: NavigateWithOrientationGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """specs/agilo/tasks.yaml:88: t - t_start"""
    return _values(t - t_start, t)


def navigate_with_orientation__metric_time__on_failure(
    s: State,
    s0: State,
    g: NavigateWithOrientationGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """specs/agilo/tasks.yaml:90: time_limit"""
    return _values(time_limit, t)


def navigate_with_orientation__metric_time__lower_bound(
    s: State,
    s0: State,
    g: NavigateWithOrientationGoal,
    t: FloatArray,
    t_start: FloatArray,
    time_limit: float,
) -> FloatArray:
    """specs/agilo/tasks.yaml:93: max(min_travel_time(hypot(x_goal - initial(x), y_goal
    - initial(y)), 0 m/s, max_speed, max_accel),
    min_travel_time(abs(angle_diff(theta_goal, initial(theta))), 0 deg/s, max_turn_rate,
    max_turn_accel))
    """
    return _values(
        np.maximum(
            planlib.min_travel_time(
                np.hypot((g.x_goal - s0.x), (g.y_goal - s0.y)),
                0.0,
                LIMITS.max_speed,
                LIMITS.max_accel,
            ),
            planlib.min_travel_time(
                np.abs(planlib.wrap_angle(g.theta_goal - s0.theta)),
                0.0,
                LIMITS.max_turn_rate,
                LIMITS.max_turn_accel,
            ),
        ),
        t,
    )


TASKS: dict[str, TaskSpec] = {
    "navigate_without_orientation": TaskSpec(
        name="navigate_without_orientation",
        goal_type=NavigateWithoutOrientationGoal,
        goal_binds=(("x_goal", "x"), ("y_goal", "y")),
        goal_units=(("x_goal", "m"), ("y_goal", "m")),
        success=(("reached", navigate_without_orientation__success_reached),),
        failure=(
            ("time_out", navigate_without_orientation__failure_time_out),
            ("out_of_bounds", navigate_without_orientation__failure_out_of_bounds),
        ),
        routines=(
            RoutineSpec(
                name="pure_pursuit",
                outputs=(),
                until=None,
                steps=(),
            ),
            RoutineSpec(
                name="learned",
                outputs=(),
                until=None,
                steps=(),
            ),
        ),
        metrics=(),
    ),
    "navigate_with_orientation": TaskSpec(
        name="navigate_with_orientation",
        goal_type=NavigateWithOrientationGoal,
        goal_binds=(("x_goal", "x"), ("y_goal", "y"), ("theta_goal", "theta")),
        goal_units=(("x_goal", "m"), ("y_goal", "m"), ("theta_goal", "deg")),
        success=(("reached", navigate_with_orientation__success_reached),),
        failure=(
            ("time_out", navigate_with_orientation__failure_time_out),
            ("out_of_bounds", navigate_with_orientation__failure_out_of_bounds),
        ),
        routines=(
            RoutineSpec(
                name="bezier",
                outputs=(),
                until=None,
                steps=(
                    RoutineSpec(
                        name="bezier.0",
                        outputs=(),
                        until=navigate_with_orientation__r0_s0__until,
                        steps=(),
                    ),
                    RoutineSpec(
                        name="bezier.1",
                        outputs=(),
                        until=navigate_with_orientation__r0_s1__until,
                        steps=(),
                    ),
                    RoutineSpec(
                        name="bezier.2",
                        outputs=(),
                        until=None,
                        steps=(),
                    ),
                ),
            ),
        ),
        metrics=(
            MetricSpec(
                name="position_error",
                unit="m",
                si_factor=1.0,
                value=navigate_with_orientation__metric_position_error__value,
                on_failure=None,
                lower_bound=None,
            ),
            MetricSpec(
                name="angle_deviation",
                unit="deg",
                si_factor=0.017453292519943295,
                value=navigate_with_orientation__metric_angle_deviation__value,
                on_failure=None,
                lower_bound=None,
            ),
            MetricSpec(
                name="time",
                unit="s",
                si_factor=1.0,
                value=navigate_with_orientation__metric_time__value,
                on_failure=navigate_with_orientation__metric_time__on_failure,
                lower_bound=navigate_with_orientation__metric_time__lower_bound,
            ),
        ),
    ),
}
