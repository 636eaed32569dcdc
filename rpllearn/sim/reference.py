"""Scalar reference of the Pioneer I model: one robot, plain Python floats and ``math``.

It performs exactly the arithmetic of :class:`rpllearn.sim.pioneer.PioneerSim`, in the same
order, and draws its random numbers in the same order (``standard_normal(2)`` per step,
``standard_normal(5)`` per observation), so that a 1-lane ``PioneerSim`` and a
``PioneerReference`` given equally seeded generators produce the same trajectory (up to
last-bit differences between numpy's and libm's ``sin``/``cos``). It doubles as the "plain
per-robot Python loop" baseline of ``bench/bench_sim.py``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import NamedTuple

import numpy as np

from rpllearn.errors import SimError
from rpllearn.sim.pioneer import (
    FAILURE_NONE,
    FAILURE_NONFINITE_COMMAND,
    FAILURE_NONFINITE_STATE,
    FAILURE_REASONS,
    PioneerParams,
)

__all__ = ["PioneerReference", "ScalarPercept", "wrap_angle_scalar"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def wrap_angle_scalar(theta: float) -> float:
    """Wrap one angle into ``[-pi, pi)`` with the arithmetic of ``pioneer.wrap_angle``."""
    if not math.isfinite(theta):
        return theta  # left for the finiteness check of the caller
    th = theta - float(math.floor((theta + _PI) * _INV_TWO_PI)) * _TWO_PI
    if th < -_PI:
        th += _TWO_PI
    if th >= _PI:
        th -= _TWO_PI
    return th


class ScalarPercept(NamedTuple):
    """What one robot perceives: its true state plus perception noise."""

    x: float
    y: float
    theta: float
    v: float
    omega: float


class PioneerReference:
    """One Pioneer I robot, simulated with the same model as :class:`PioneerSim`."""

    def __init__(self, params: PioneerParams, rng: np.random.Generator) -> None:
        """Create a robot at the origin, at rest; randomness comes only from ``rng``."""
        params.validate()
        self.params = params
        self.rng = rng
        self.x = 0.0
        self.y = 0.0
        self.theta = 0.0
        self.v = 0.0
        self.omega = 0.0
        self.t = 0.0
        self.failed = False
        self.failure = FAILURE_NONE
        self._latency = int(params.latency_cycles)
        # Oldest command first; always `latency` entries.
        self.commands: deque[tuple[float, float]] = deque([(0.0, 0.0)] * self._latency)

    @property
    def failure_reason(self) -> str:
        """Name of the failure reason (``"none"`` while the robot is alive)."""
        return FAILURE_REASONS[self.failure]

    def reset(
        self, x: float, y: float, theta: float, *, v: float = 0.0, omega: float = 0.0
    ) -> None:
        """Put the robot at ``(x, y, theta)`` moving at ``(v, omega)``, with ``t = 0``.

        ``v`` (m/s) and ``omega`` (rad/s) default to ``0.0`` (at rest). Every slot of the
        command buffer holds ``(v, omega)``, the commands in force before the reset, so the
        robot keeps cruising until the commands given after the reset take effect; the
        failure state is cleared. A non-finite argument raises :class:`SimError`.
        """
        self.teleport(x, y, theta, v=v, omega=omega)
        self.t = 0.0

    def teleport(
        self, x: float, y: float, theta: float, *, v: float = 0.0, omega: float = 0.0
    ) -> None:
        """Like :meth:`reset` (same ``v``, ``omega``) but keep ``t``."""
        x, y, theta = float(x), float(y), float(theta)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            raise SimError(f"non-finite pose ({x}, {y}, {theta}) in reset/teleport")
        v, omega = float(v), float(omega)
        if not math.isfinite(v):
            raise SimError(f"non-finite v {v} in reset/teleport")
        if not math.isfinite(omega):
            raise SimError(f"non-finite omega {omega} in reset/teleport")
        self.x, self.y, self.theta = x, y, wrap_angle_scalar(theta)
        self.v = v
        self.omega = omega
        self.commands = deque([(v, omega)] * self._latency)
        self.failed = False
        self.failure = FAILURE_NONE

    def step(self, c_trans: float, c_rot: float) -> None:
        """Advance one control cycle under command ``(c_trans m/s, c_rot rad/s)``."""
        p = self.params
        dt = float(p.control_cycle)
        b = float(p.wheel_base)
        hb = b * 0.5
        vmax = float(p.max_wheel_speed)
        c_trans, c_rot = float(c_trans), float(c_rot)

        if not (math.isfinite(c_trans) and math.isfinite(c_rot)):
            if not self.failed:
                self.failure = FAILURE_NONFINITE_COMMAND
            self.failed = True
            c_trans, c_rot = 0.0, 0.0

        if self._latency == 0:
            vc, wc = c_trans, c_rot
        else:
            vc, wc = self.commands.popleft()
            self.commands.append((c_trans, c_rot))

        # Wheel saturation with one common factor.
        m = abs(vc) + abs(wc) * hb
        scale = vmax / max(m, vmax)
        vt = vc * scale
        wt = wc * scale

        # Acceleration limits.
        dv = float(p.max_trans_accel) * dt
        dw = float(p.max_rot_accel) * dt
        v1 = min(max(vt, self.v - dv), self.v + dv)
        w1 = min(max(wt, self.omega - dw), self.omega + dw)

        # Multiplicative wheel noise as increments.
        nl, nr = self.rng.standard_normal(2)
        sigma = float(p.actuation_noise)
        nl = float(nl) * sigma
        nr = float(nr) * sigma
        el = (v1 - w1 * hb) * nl
        er = (v1 + w1 * hb) * nr
        v1 = v1 + (el + er) * 0.5
        w1 = w1 + (er - el) / b

        # Exact arc integration.
        h = w1 * (dt * 0.5)
        f = 1.0 if h == 0.0 else math.sin(h) / h
        d = (v1 * dt) * f
        a = self.theta + h
        nx = self.x + math.cos(a) * d
        ny = self.y + math.sin(a) * d
        nth = wrap_angle_scalar(self.theta + h * 2.0)

        if not (math.isfinite(nx) and math.isfinite(ny)):
            if not self.failed:
                self.failure = FAILURE_NONFINITE_STATE
            self.failed = True
        if self.failed:
            return
        self.x, self.y, self.theta, self.v, self.omega = nx, ny, nth, v1, w1
        self.t += dt

    def observe(self) -> ScalarPercept:
        """Perceived state: true state plus Gaussian perception noise."""
        p = self.params
        n = self.rng.standard_normal(5)
        return ScalarPercept(
            self.x + p.perception_noise_xy * float(n[0]),
            self.y + p.perception_noise_xy * float(n[1]),
            wrap_angle_scalar(self.theta + p.perception_noise_theta * float(n[2])),
            self.v + p.perception_noise_v * float(n[3]),
            self.omega + p.perception_noise_omega * float(n[4]),
        )

    def outside_field(self) -> bool:
        """Whether the true position lies outside the field rectangle."""
        (x0, x1), (y0, y1) = self.params.field_x, self.params.field_y
        return self.x < x0 or self.x > x1 or self.y < y0 or self.y > y1
