"""The simulator's model of one control cycle, written out for fitting.

:class:`rpllearn.sim.pioneer.PioneerSim` in ``"velocity"`` command mode, restricted to the
quantities a log holds (its docstring, steps 1-6). For a command ``(c_v, c_w)`` given at
cycle ``k``, perceived velocities ``(v_k, w_k)`` and wheel base ``b``::

    (c_v, c_w)  = the command given L cycles before k           latency L
    s           = min(1, V / (|c_v| + |c_w| b/2))              wheel saturation V
    T_v, T_w    = s c_v, s c_w                                 saturated targets
    v_{k+1}     = clip(T_v, v_k - A dt, v_k + A dt)            acceleration limits A, R
    w_{k+1}     = clip(T_w, w_k - R dt, w_k + R dt)

then each wheel ``l = v - w b/2``, ``r = v + w b/2`` is multiplied by ``(1 + sigma_a N(0,1))``
(actuation noise), and the pose moves along the arc of the new velocities::

    h = w_{k+1} dt / 2,   d = v_{k+1} dt sin(h)/h
    x_{k+1} = x_k + d cos(theta_k + h),  y_{k+1} = y_k + d sin(theta_k + h),
    theta_{k+1} = theta_k + 2 h

Every perceived quantity carries Gaussian perception noise of its own standard deviation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Limits", "arc_step", "predict", "targets", "wheels"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Limits:
    """The dynamic limits of the model (SI): ``A``, ``R`` and ``V`` of the module docstring."""

    trans_accel: float  # A, m/s^2
    rot_accel: float  # R, rad/s^2
    wheel_speed: float  # V, m/s


def targets(
    c_v: FloatArray, c_w: FloatArray, wheel_speed: float, wheel_base: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The saturated targets ``(T_v, T_w)`` and the factor ``s`` (1 where nothing saturates)."""
    demand = np.abs(c_v) + np.abs(c_w) * (wheel_base / 2.0)  # the faster wheel's speed
    s = np.minimum(1.0, wheel_speed / np.maximum(demand, np.finfo(np.float64).tiny))
    return s * c_v, s * c_w, s


def predict(
    v: FloatArray,
    w: FloatArray,
    c_v: FloatArray,
    c_w: FloatArray,
    limits: Limits,
    wheel_base: float,
    dt: float,
) -> tuple[FloatArray, FloatArray]:
    """The noise-free velocities ``(v_{k+1}, w_{k+1})`` of the model."""
    t_v, t_w, _ = targets(c_v, c_w, limits.wheel_speed, wheel_base)
    dv, dw = limits.trans_accel * dt, limits.rot_accel * dt
    return np.clip(t_v, v - dv, v + dv), np.clip(t_w, w - dw, w + dw)


def wheels(v: FloatArray, w: FloatArray, wheel_base: float) -> tuple[FloatArray, FloatArray]:
    """Left and right wheel speeds ``v -/+ w b/2``."""
    half = w * (wheel_base / 2.0)
    return v - half, v + half


def arc_step(
    x: FloatArray, y: FloatArray, theta: FloatArray, v1: FloatArray, w1: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The pose after one cycle at constant ``(v1, w1)`` (theta not wrapped)."""
    h = w1 * (dt / 2.0)
    sinc = np.sinc(h / np.pi)  # sin(h)/h, 1 at h = 0
    d = v1 * dt * sinc
    heading = theta + h
    return x + d * np.cos(heading), y + d * np.sin(heading), theta + 2.0 * h
