"""Scalar reference of the Pioneer I model: one robot, plain Python floats and ``math``.

It performs exactly the arithmetic of :class:`rpllearn.sim.pioneer.PioneerSim`, in the same
order, command modes and ball included, and draws its random numbers in the same order
(with :class:`rpllearn.sim.noise.NormalDraws`: two normals per step, five per observation,
then four with a ball), so that a 1-lane ``PioneerSim`` and a
``PioneerReference`` given equally seeded generators produce the same trajectory: the arc
of a cycle bit for bit (:mod:`rpllearn.sim.arc`, the same operations in both), the ball's
kick, push and perceived bearing up to last-bit differences between numpy's and libm's
``sin``/``cos``/``atan2``. It
doubles as the "plain per-robot Python loop" baseline of ``bench/bench_sim.py``.
"""

from __future__ import annotations

import math
import sys
from collections import deque
from collections.abc import Iterator
from typing import NamedTuple, Unpack

import numpy as np

from rpllearn.angles import wrap_angle_scalar
from rpllearn.errors import SimError
from rpllearn.sim.arc import arc_scalar
from rpllearn.sim.motion import Motion, given_ball
from rpllearn.sim.noise import NormalDraws
from rpllearn.sim.params import (
    FAILURE_NONE,
    FAILURE_NONFINITE_COMMAND,
    FAILURE_NONFINITE_STATE,
    FAILURE_REASONS,
    PioneerParams,
)

__all__ = ["PioneerReference", "ScalarPercept"]

_TINY = sys.float_info.min


class ScalarPercept(NamedTuple):
    """What one robot perceives: its true state plus perception noise.

    The ball's fields are ``None`` without a ball; iterating yields the fields that are not
    ``None``, like :class:`rpllearn.sim.pioneer.Percept`.
    """

    x: float
    y: float
    theta: float
    v: float
    omega: float
    ball_x: float | None = None
    ball_y: float | None = None
    ball_vx: float | None = None
    ball_vy: float | None = None
    ball_distance: float | None = None
    ball_bearing: float | None = None

    def __iter__(self) -> Iterator[float]:
        """The fields that are present, in order (the ball's only with a ball)."""
        for value in tuple.__iter__(self):
            if value is not None:
                yield value


def _locate(x: float, y: float, theta: float, bx: float, by: float) -> tuple[float, float]:
    # Distance and bearing (relative to theta, wrapped) of (bx, by) from (x, y).
    dx = bx - x
    dy = by - y
    return math.sqrt(dx * dx + dy * dy), wrap_angle_scalar(math.atan2(dy, dx) - theta)


class PioneerReference:
    """One Pioneer I robot (and its ball), simulated with the same model as :class:`PioneerSim`."""

    def __init__(self, params: PioneerParams, rng: np.random.Generator) -> None:
        """Create a robot at the origin, at rest; randomness comes only from ``rng``."""
        params.validate()
        self.params = params
        self.rng = rng
        self.x = self.y = self.theta = 0.0  # the pose
        self.v = self.omega = 0.0
        self.t = 0.0
        self._cycles = 0  # since the reset: t is their time (see clock_rate)
        self._rate = params.clock_rate
        self.failed = False
        self.failure = FAILURE_NONE
        self.ball_x = self.ball_y = self.ball_vx = self.ball_vy = 0.0
        self._latency = int(params.latency_cycles)
        # Oldest command first; always `latency` entries.
        self.commands: deque[tuple[float, float]] = deque([(0.0, 0.0)] * self._latency)
        self.kicks: deque[float] = deque([0.0] * self._latency)
        # The draws of step() and observe(), drawn as PioneerSim's are.
        xy, th = params.perception_noise_xy, params.perception_noise_theta
        robot = (xy, xy, th, params.perception_noise_v, params.perception_noise_omega)
        ball = 0.0 if params.ball is None else float(params.ball.perception_noise)
        self._normal_wheels = NormalDraws(2, float(params.actuation_noise))
        self._normal_robot = NormalDraws(5, [float(s) for s in robot])
        self._normal_ball = NormalDraws(4, ball)

    @property
    def failure_reason(self) -> str:
        """Name of the failure reason (``"none"`` while the robot is alive)."""
        return FAILURE_REASONS[self.failure]

    def reset(self, x: float, y: float, theta: float, **motion: Unpack[Motion[float]]) -> None:
        """Put the robot at ``(x, y, theta)`` moving at ``(v, omega)``, with ``t = 0``.

        ``v`` (m/s) and ``omega`` (rad/s) default to ``0.0`` (at rest). Every slot of the
        command buffer holds the commands that keep ``(v, omega)`` (the velocity in
        ``"velocity"`` mode, ``0.0`` in ``"acceleration"`` mode, no kick), so the robot
        keeps cruising until the commands given after the reset take effect; the failure
        state is cleared. With a ball, ``ball_x``, ``ball_y``, ``ball_vx``, ``ball_vy``
        (each omitted: left as it is) place it. A non-finite argument raises
        :class:`SimError`.
        """
        self.teleport(x, y, theta, **motion)
        self.t = 0.0
        self._cycles = 0

    def teleport(self, x: float, y: float, theta: float, **motion: Unpack[Motion[float]]) -> None:
        """Like :meth:`reset` (same ``v``, ``omega`` and ball) but keep ``t``."""
        x, y, theta = float(x), float(y), float(theta)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            raise SimError(f"non-finite pose ({x}, {y}, {theta}) in reset/teleport")
        v, omega = float(motion.get("v", 0.0)), float(motion.get("omega", 0.0))
        if not math.isfinite(v):
            raise SimError(f"non-finite v {v} in reset/teleport")
        if not math.isfinite(omega):
            raise SimError(f"non-finite omega {omega} in reset/teleport")
        ball = {name: float(value) for name, value in given_ball(motion).items()}
        if ball and self.params.ball is None:
            raise SimError(f"{', '.join(ball)} given, but PioneerParams.ball is None")
        for name, value in ball.items():
            if not math.isfinite(value):
                raise SimError(f"non-finite {name} {value} in reset/teleport")
        p = self.params
        self.x, self.y, self.theta = x, y, wrap_angle_scalar(theta)
        self.v = v
        self.omega = omega
        ct = 0.0 if p.trans_command == "acceleration" else v
        cr = 0.0 if p.rot_command == "acceleration" else omega
        self.commands = deque([(ct, cr)] * self._latency)
        self.kicks = deque([0.0] * self._latency)
        for name, value in ball.items():
            setattr(self, name, value)
        self.failed = False
        self.failure = FAILURE_NONE

    def step(self, c_trans: float, c_rot: float, kick: float = 0.0) -> None:
        """Advance one control cycle under command ``(c_trans, c_rot)`` and ``kick`` (m/s).

        The commands are speeds (m/s, rad/s) or, in ``"acceleration"`` mode, accelerations
        (m/s^2, rad/s^2). Without a ball the kick has no effect (a non-finite one still
        fails the robot).
        """
        p = self.params
        dt = float(p.control_cycle)
        b = float(p.wheel_base)
        hb = b * 0.5
        vmax = float(p.max_wheel_speed)
        c_trans, c_rot, kick = float(c_trans), float(c_rot), float(kick)

        if not (math.isfinite(c_trans) and math.isfinite(c_rot) and math.isfinite(kick)):
            if not self.failed:
                self.failure = FAILURE_NONFINITE_COMMAND
            self.failed = True
            c_trans, c_rot, kick = 0.0, 0.0, 0.0

        if self._latency == 0:
            vc, wc, kc = c_trans, c_rot, kick
        else:
            vc, wc = self.commands.popleft()
            self.commands.append((c_trans, c_rot))
            kc = self.kicks.popleft()
            self.kicks.append(kick)

        # Acceleration mode: the target is v + clip(c) dt.
        if p.trans_command == "acceleration":
            amax = float(p.max_trans_accel)
            vc = self.v + min(max(vc, -amax), amax) * dt
        if p.rot_command == "acceleration":
            amax = float(p.max_rot_accel)
            wc = self.omega + min(max(wc, -amax), amax) * dt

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
        nl, nr = self._normal_wheels.values(self.rng)  # sigma N(0, 1)
        el = (v1 - w1 * hb) * nl
        er = (v1 + w1 * hb) * nr
        v1 = v1 + (el + er) * 0.5
        w1 = w1 + (er - el) / b

        # Exact arc integration.
        h = w1 * (dt * 0.5)
        nx, ny, nth = arc_scalar(self.x, self.y, self.theta, v1, h, dt)
        nth = wrap_angle_scalar(nth)

        finite = math.isfinite(nx) and math.isfinite(ny)
        ball = self._ball_step(nx, ny, nth, v1, kc) if p.ball is not None else None
        if ball is not None and not all(math.isfinite(q) for q in ball):
            finite = False
        if not finite:
            if not self.failed:
                self.failure = FAILURE_NONFINITE_STATE
            self.failed = True
        if self.failed:
            return
        self.x, self.y, self.theta, self.v, self.omega = nx, ny, nth, v1, w1
        self._cycles += 1
        self.t = self._cycles / self._rate if self._rate else self._cycles * dt
        if ball is not None:
            self.ball_x, self.ball_y, self.ball_vx, self.ball_vy = ball

    def _ball_step(
        self, rx: float, ry: float, rth: float, rv: float, kick: float
    ) -> tuple[float, float, float, float]:
        # The ball's cycle against the robot's new pose: kick, rolling, walls, push.
        p = self.params
        ball = p.ball
        assert ball is not None
        dt = float(p.control_cycle)
        r = float(ball.radius)
        touch = float(p.robot_radius) + r
        ch, sh = math.cos(rth), math.sin(rth)
        bx, by, vx, vy = self.ball_x, self.ball_y, self.ball_vx, self.ball_vy

        # a. Kick.
        dx, dy = bx - rx, by - ry
        d = math.sqrt(dx * dx + dy * dy)
        in_front = dx * ch + dy * sh >= d * math.cos(float(ball.kick_angle))
        if in_front and d <= touch + float(ball.kick_reach) and kick > 0.0:
            # the ball's speed along the heading becomes at least the kick's
            gain = min(kick, float(ball.max_kick_speed)) - (vx * ch + vy * sh)
            if gain > 0.0:
                vx = vx + gain * ch
                vy = vy + gain * sh

        # b. Rolling: min((s + s') / 2 dt, s^2 / (2 a)) is the distance rolled in the
        #    cycle, the first while the ball rolls through it, the second when it stops.
        s = math.sqrt(vx * vx + vy * vy)
        a = float(ball.rolling_friction)
        s1 = max(s - a * dt, 0.0)
        dist = (s + s1) * (dt * 0.5)
        if a > 0.0:
            dist = min(dist, s * s * (1.0 / (2.0 * a)))
        s = max(s, _TINY)
        k = dist / s
        ratio = s1 / s
        bx = bx + vx * k
        by = by + vy * k
        vx = vx * ratio
        vy = vy * ratio

        # c. Walls.
        rest = -float(ball.wall_restitution)
        (x0, x1), (y0, y1) = p.field_x, p.field_y
        bx, vx = _bounce(bx, vx, float(x0) + r, float(x1) - r, rest)
        by, vy = _bounce(by, vy, float(y0) + r, float(y1) - r, rest)

        # d. Push.
        dx, dy = bx - rx, by - ry
        d = math.sqrt(dx * dx + dy * dy)
        if d < touch:
            ux, uy = (dx / max(d, _TINY), dy / max(d, _TINY)) if d != 0.0 else (ch, sh)
            bx = rx + ux * touch
            by = ry + uy * touch
            gap = (ch * ux + sh * uy) * rv - (vx * ux + vy * uy)
            if gap > 0.0:
                vx = vx + gap * ux
                vy = vy + gap * uy
        return bx, by, vx, vy

    def observe(self) -> ScalarPercept:
        """Perceived state: true state plus Gaussian perception noise."""
        p = self.params
        n = self._normal_robot.values(self.rng)  # sigma N(0, 1) each
        x = self.x + n[0]
        y = self.y + n[1]
        theta = wrap_angle_scalar(self.theta + n[2])
        v = self.v + n[3]
        omega = self.omega + n[4]
        if p.ball is None:
            return ScalarPercept(x, y, theta, v, omega)
        nb = self._normal_ball.values(self.rng)
        bx = self.ball_x + nb[0]
        by = self.ball_y + nb[1]
        bvx = self.ball_vx + nb[2]
        bvy = self.ball_vy + nb[3]
        dist, bearing = _locate(x, y, theta, bx, by)
        return ScalarPercept(x, y, theta, v, omega, bx, by, bvx, bvy, dist, bearing)

    def truth(self) -> ScalarPercept:
        """The true state as a :class:`ScalarPercept` (draws nothing)."""
        if self.params.ball is None:
            return ScalarPercept(self.x, self.y, self.theta, self.v, self.omega)
        dist, bearing = _locate(self.x, self.y, self.theta, self.ball_x, self.ball_y)
        return ScalarPercept(
            self.x, self.y, self.theta, self.v, self.omega, self.ball_x, self.ball_y,
            self.ball_vx, self.ball_vy, dist, bearing,
        )  # fmt: skip

    def outside_field(self) -> bool:
        """Whether the true position lies outside the field rectangle."""
        (x0, x1), (y0, y1) = self.params.field_x, self.params.field_y
        return self.x < x0 or self.x > x1 or self.y < y0 or self.y > y1


def _bounce(pos: float, vel: float, lo: float, hi: float, rest: float) -> tuple[float, float]:
    # Mirror at the upper, then the lower bound, reversing and scaling the velocity; clip.
    if pos > hi:
        pos = 2.0 * hi - pos
        vel = vel * rest
    if pos < lo:
        pos = 2.0 * lo - pos
        vel = vel * rest
    return min(max(pos, lo), hi), vel
