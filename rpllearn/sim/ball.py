"""The ball of the simulated field: kicked, rolling, bouncing off the walls, pushed.

With a ball (:attr:`PioneerParams.ball`, a :class:`BallParams`), every lane has one, and
after the robot's pose is integrated the ball is advanced in this order:

a. Kick: if the applied kick (m/s, through the latency buffer like the other commands) is
   ``> 0``, the ball's centre lies within ``kick_angle`` of the robot's heading and at most
   ``robot_radius + radius + kick_reach`` from the robot's centre, the ball's velocity along
   the heading ``(cos theta, sin theta)`` becomes at least ``min(kick, max_kick_speed)`` (a
   kick held for several cycles kicks once). (The bearing test is written
   ``dot(d, heading) >= |d| cos(kick_angle)``, which needs no ``atan2``.)
b. Rolling: the speed ``s`` drops by ``rolling_friction * dt`` (not below 0) and the ball
   moves along its direction by the exact distance of a uniform deceleration:
   ``(s + s') / 2 * dt``, or ``s**2 / (2 a)`` if it stops within the cycle (computed as the
   smaller of the two, which is the same thing without a mask).
c. Walls: a ball whose centre lies beyond a field bound minus its radius is mirrored back
   inside at that bound (first the upper, then the lower one, per axis), the velocity
   component across it negated and scaled by ``wall_restitution``; finally the centre is
   clipped into the bounds (which only matters for absurd speeds).
d. Push: if the centres are closer than ``robot_radius + radius``, the ball is moved out
   along the line between the centres (along the heading if they coincide) to touching
   distance, and its velocity component along that line becomes the larger of its own and
   the robot's (whose velocity is ``v (cos theta, sin theta)``).

The kernel works in place on preallocated scratch arrays, like the robot's step.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numpy.typing import NDArray

from rpllearn.sim.params import PioneerParams

__all__ = ["BallKernel", "norm", "speed_up"]

_TINY = sys.float_info.min  # the smallest normal double: a floor for divisors that may be 0


def norm(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    out: NDArray[np.float64],
    scratch: NDArray[np.float64],
) -> None:
    """``sqrt(x^2 + y^2)`` into ``out``, the arithmetic of the reference's
    ``math.sqrt(x*x + y*y)``."""
    np.multiply(x, x, out=out)
    np.multiply(y, y, out=scratch)
    np.add(out, scratch, out=out)
    np.sqrt(out, out=out)


def speed_up(
    vx: NDArray[np.float64],
    vy: NDArray[np.float64],
    gap: NDArray[np.float64],
    u: tuple[NDArray[np.float64], NDArray[np.float64]],
    where: NDArray[np.bool_],
    spare: NDArray[np.bool_],
    scratch: NDArray[np.float64],
) -> None:
    """Add ``gap * u`` to the velocities ``(vx, vy)`` in the lanes of ``where`` whose ``gap``
    is positive (those lanes are left in ``where``): the velocity component along the unit
    vector ``u`` rises by the gap, to the speed wanted along it."""
    np.greater(gap, 0.0, out=spare)
    np.logical_and(where, spare, out=where)
    np.multiply(gap, u[0], out=scratch)
    np.add(vx, scratch, out=vx, where=where)
    np.multiply(gap, u[1], out=scratch)
    np.add(vy, scratch, out=vy, where=where)


class BallKernel:
    """One cycle of every lane's ball, given the robots' new poses (see the module doc).

    ``scratch[0]`` holds the applied kick of the cycle (written by the robot's step),
    ``scratch[1:5]`` the ball's new ``x, y, vx, vy`` until the robot's step commits them.
    """

    def __init__(self, params: PioneerParams, n: int) -> None:
        ball = params.ball
        assert ball is not None
        dt = float(params.control_cycle)
        self._half_dt = dt * 0.5
        r = float(ball.radius)
        self._touch = float(params.robot_radius) + r
        self._reach = self._touch + float(ball.kick_reach)
        self._cos_kick = math.cos(float(ball.kick_angle))
        self._kmax = float(ball.max_kick_speed)
        a = float(ball.rolling_friction)
        self._ad = a * dt
        self._inv_2a = 1.0 / (2.0 * a) if a > 0.0 else 0.0
        self._rest = -float(ball.wall_restitution)
        (x0, x1), (y0, y1) = params.field_x, params.field_y
        self._walls = (
            (float(x0) + r, float(x1) - r),
            (float(y0) + r, float(y1) - r),
        )
        self.scratch: list[NDArray[np.float64]] = []
        self.resize(n)

    def resize(self, n: int) -> None:
        """Scratch for ``n`` lanes (after the simulator dropped lanes)."""
        self.scratch = [np.empty(n, np.float64) for _ in range(12)]

    def step(
        self,
        ball: tuple[NDArray[np.float64], ...],
        rx: NDArray[np.float64],
        ry: NDArray[np.float64],
        rth: NDArray[np.float64],
        rv: NDArray[np.float64],
        kick: NDArray[np.float64],
        finite: NDArray[np.bool_],
        m1: NDArray[np.bool_],
        m2: NDArray[np.bool_],
    ) -> None:
        # The ball's cycle (kick, rolling, walls, push) against the robot's new pose
        # (rx, ry, rth) and speed rv, into the scratch [1:5] (x, y, vx, vy). Lanes whose
        # new ball state is not finite are cleared in `finite`. Lengths are
        # sqrt(x^2 + y^2), which is ten times cheaper than np.hypot; masked updates whose
        # masks are usually empty are skipped by one test of the whole mask.
        _, bx, by, vx, vy, ch, sh, dx, dy, d, t0, t1 = self.scratch
        ball_x, ball_y, ball_vx, ball_vy = ball
        np.cos(rth, out=ch)
        np.sin(rth, out=sh)

        # a. Kick: in front (the cosine of the bearing at least cos(kick_angle)), in reach.
        np.subtract(ball_x, rx, out=dx)
        np.subtract(ball_y, ry, out=dy)
        norm(dx, dy, d, t0)
        np.multiply(dx, ch, out=t0)
        np.multiply(dy, sh, out=t1)
        np.add(t0, t1, out=t0)  # d . heading
        np.multiply(d, self._cos_kick, out=t1)
        np.greater_equal(t0, t1, out=m1)
        np.less_equal(d, self._reach, out=m2)
        np.logical_and(m1, m2, out=m1)
        np.greater(kick, 0.0, out=m2)
        np.logical_and(m1, m2, out=m1)
        np.copyto(vx, ball_vx)
        np.copyto(vy, ball_vy)
        if bool(m1.any()):
            # The ball's speed along the heading becomes at least the kick's: a kick held
            # for several cycles is one kick.
            np.minimum(kick, self._kmax, out=t0)  # kick speed
            np.multiply(vx, ch, out=t1)
            np.subtract(t0, t1, out=t0)
            np.multiply(vy, sh, out=t1)
            np.subtract(t0, t1, out=t0)  # kick - the ball's speed along the heading
            speed_up(vx, vy, t0, (ch, sh), m1, m2, t1)

        # b. Rolling: uniform deceleration, exact distance, stopping within the cycle. The
        #    distance min((s + s') / 2 dt, s^2 / (2 a)) is the first while the ball rolls
        #    through the cycle (s > a dt) and the second when it stops within it.
        norm(vx, vy, d, t0)  # s
        np.subtract(d, self._ad, out=t0)
        np.maximum(t0, 0.0, out=t0)  # s'
        np.add(d, t0, out=t1)
        np.multiply(t1, self._half_dt, out=t1)  # (s + s') / 2 dt
        if self._inv_2a > 0.0:
            np.multiply(d, d, out=dx)
            np.multiply(dx, self._inv_2a, out=dx)  # s^2 / (2 a)
            np.minimum(t1, dx, out=t1)  # distance
        np.maximum(d, _TINY, out=d)  # a resting ball: distance 0 / TINY = 0
        np.divide(t1, d, out=t1)  # distance per unit speed
        np.divide(t0, d, out=t0)  # s' / s
        np.multiply(vx, t1, out=bx)
        np.add(ball_x, bx, out=bx)
        np.multiply(vy, t1, out=by)
        np.add(ball_y, by, out=by)
        np.multiply(vx, t0, out=vx)
        np.multiply(vy, t0, out=vy)

        # c. Walls: mirror at the upper, then the lower bound; the crossing velocity
        #    component reversed and scaled; clipped into the bounds.
        for pos, vel, (lo, hi) in ((bx, vx, self._walls[0]), (by, vy, self._walls[1])):
            np.greater(pos, hi, out=m1)
            np.less(pos, lo, out=m2)
            if bool(m1.any()) or bool(m2.any()):
                np.subtract(2.0 * hi, pos, out=pos, where=m1)
                np.multiply(vel, self._rest, out=vel, where=m1)
                np.less(pos, lo, out=m2)
                np.subtract(2.0 * lo, pos, out=pos, where=m2)
                np.multiply(vel, self._rest, out=vel, where=m2)
                np.clip(pos, lo, hi, out=pos)

        # d. Push: a ball overlapping the robot is moved out to touching distance; its
        #    velocity along the line of centres is at least the robot's.
        np.subtract(bx, rx, out=dx)
        np.subtract(by, ry, out=dy)
        norm(dx, dy, d, t0)
        np.less(d, self._touch, out=m1)
        if bool(m1.any()):
            np.equal(d, 0.0, out=m2)
            np.maximum(d, _TINY, out=d)
            np.divide(dx, d, out=t0)  # ux
            np.divide(dy, d, out=t1)  # uy
            if bool(m2.any()):  # coincident centres: out along the heading
                np.copyto(t0, ch, where=m2)
                np.copyto(t1, sh, where=m2)
            np.multiply(t0, self._touch, out=d)
            np.add(rx, d, out=bx, where=m1)
            np.multiply(t1, self._touch, out=d)
            np.add(ry, d, out=by, where=m1)
            np.multiply(vx, t0, out=d)
            np.multiply(vy, t1, out=dx)
            np.add(d, dx, out=d)  # the ball's component along u
            np.multiply(ch, t0, out=dx)
            np.multiply(sh, t1, out=dy)
            np.add(dx, dy, out=dx)
            np.multiply(dx, rv, out=dx)  # the robot's component along u
            np.subtract(dx, d, out=dx)
            speed_up(vx, vy, dx, (t0, t1), m1, m2, dy)

        for arr in (bx, by, vx, vy):
            np.isfinite(arr, out=m1)
            np.logical_and(finite, m1, out=finite)
