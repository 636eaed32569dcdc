"""Vectorized simulator of Pioneer I differential-drive soccer robots, optionally with a ball.

The simulator advances ``n`` independent robots ("lanes") by one control cycle per
:meth:`PioneerSim.step`. State is stored struct-of-arrays with the lane axis first, one
``float64`` array per quantity, and every operation is a ufunc over all lanes; lanes are
distinguished by boolean masks, never by per-lane Python branches (the Gymnasium
``CartPoleVectorEnv`` habit). All quantities are SI: metres, radians, seconds.

The model of one control cycle, shared exactly with :mod:`rpllearn.sim.reference`:

1. The command ``(c_trans, c_rot)`` (and the kick, see below) enters a latency ring buffer;
   the command applied in this cycle is the one given ``latency_cycles`` cycles ago. A reset
   fills every slot of the masked lanes' buffer with the commands that keep their start
   velocities ``(v, omega)`` (keyword arguments of :meth:`PioneerSim.reset`, default
   ``0.0``: at rest, zero commands), as if those had been the commands in force before the
   reset: the velocity itself for a command in ``"velocity"`` mode, ``0.0`` (no
   acceleration) in ``"acceleration"`` mode, and no kick. A robot reset at speed therefore
   cruises at that speed until the first command given after the reset reaches the wheels.
2. Command modes (:attr:`PioneerParams.trans_command`, :attr:`PioneerParams.rot_command`):
   in ``"velocity"`` mode (the default) the applied command is the target velocity; in
   ``"acceleration"`` mode it is an acceleration, clipped to ``±max_trans_accel`` (or
   ``±max_rot_accel``), and the target velocity is ``v + clip(c) * dt``.
3. Wheel saturation: the desired wheel speeds ``v -/+ omega * b / 2`` of the targets are
   scaled down by one common factor if either exceeds ``max_wheel_speed``, so a curve keeps
   its radius but is driven more slowly (translation and rotation compete for wheel speed).
4. Acceleration limits move ``v`` and ``omega`` toward the saturated targets.
5. Multiplicative actuation noise ``(1 + sigma * N(0, 1))`` perturbs each wheel speed; the
   noisy velocities are the robot's true velocities.
6. The pose is integrated exactly for constant ``(v, omega)`` over the cycle (an arc, or a
   straight line when ``omega == 0``; :mod:`rpllearn.sim.arc`, whose sine and cosine are
   polynomials within one unit in the last place of libm's) and ``theta`` is wrapped into
   ``[-pi, pi)``.

With a ball (:attr:`PioneerParams.ball`), every lane has one, advanced after the robot's
pose as :mod:`rpllearn.sim.ball` describes (kick, rolling, walls, push).

Random draws, in this order, from the constructor's generator, normals scaled by their
standard deviations by :class:`rpllearn.sim.noise.NormalDraws` into a ``(rows, n)`` array:
``step`` draws ``2 n`` (left, right wheel), ``observe`` ``5 n`` (x, y, theta, v, omega) and,
with a ball, ``4 n`` (ball x, y, vx, vy). They happen whatever the noise parameters and
whichever lanes have failed, so one lane's stream never depends on another lane's fate; the
ball draws nothing.
"""

from __future__ import annotations

import math
from typing import Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.angles import wrap_angle
from rpllearn.arrays import constant
from rpllearn.errors import SimError
from rpllearn.sim.arc import ArcScratch, arc
from rpllearn.sim.ball import BallKernel
from rpllearn.sim.motion import LaneMotion, PerLane, given_ball
from rpllearn.sim.noise import NormalDraws
from rpllearn.sim.params import (
    FAILURE_NONE,
    FAILURE_NONFINITE_COMMAND,
    FAILURE_NONFINITE_STATE,
    FAILURE_REASONS,
    PioneerParams,
)
from rpllearn.sim.percept import Percept, locate

__all__ = ["PioneerSim"]

_HALF, _ONE = constant(0.5), constant(1.0)


class PioneerSim:
    """``n_lanes`` independent Pioneer I robots advanced together, one control cycle a step.

    Public state arrays (lane axis first, shape ``(n,)``, true state in SI units):
    ``x``, ``y``, ``theta``, ``v``, ``omega``, ``t`` (time since the lane's reset: its
    control cycles counted, see :func:`~rpllearn.sim.params.clock_rate`),
    ``failed`` (bool) and ``failure`` (int8 code into :data:`FAILURE_REASONS`), the ball's
    ``ball_x``, ``ball_y``, ``ball_vx``, ``ball_vy`` (all zero and unused without a ball;
    with one, every lane's ball starts at the origin, at rest, until a reset places it), and
    the latency buffers ``cmd_trans``, ``cmd_rot``, ``cmd_kick`` of shape
    ``(latency_cycles, n)``. The arrays are updated in place; references to them stay valid
    across steps (until :meth:`select` drops lanes).
    """

    def __init__(self, n_lanes: int, params: PioneerParams, rng: np.random.Generator) -> None:
        """Create ``n_lanes`` robots at the origin, at rest; randomness comes only from ``rng``."""
        if isinstance(n_lanes, bool) or not isinstance(n_lanes, int | np.integer) or n_lanes < 1:
            raise SimError(f"n_lanes must be an int >= 1, got {n_lanes!r}")
        if not isinstance(params, PioneerParams):
            raise SimError(f"params must be PioneerParams, got {type(params).__name__}")
        params.validate()
        if not isinstance(rng, np.random.Generator):
            raise SimError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        n = int(n_lanes)
        self._n = n
        self._params = params
        self._rng = rng
        lat = int(params.latency_cycles)
        self._latency = lat

        f64 = np.float64
        self.x: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m
        self.y: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m
        self.theta: NDArray[np.float64] = np.zeros(n, f64)  # (n,) rad in [-pi, pi)
        self.v: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m/s
        self.omega: NDArray[np.float64] = np.zeros(n, f64)  # (n,) rad/s
        self.t: NDArray[np.float64] = np.zeros(n, f64)  # (n,) s since reset
        # The control cycles since each lane's reset: t is their time as a log writes it
        # (3 cycles of 0.1 s are 0.3 s, not the 0.30000000000000004 a sum gives).
        # (whole numbers as float64: exact up to 2**53, and cheaper to divide than int64)
        self._cycles: NDArray[np.float64] = np.zeros(n, f64)
        self._rate = params.clock_rate
        self.failed: NDArray[np.bool_] = np.zeros(n, np.bool_)  # (n,)
        self.failure: NDArray[np.int8] = np.zeros(n, np.int8)  # (n,) code
        self.cmd_trans: NDArray[np.float64] = np.zeros((lat, n), f64)  # (latency, n) m/s
        self.cmd_rot: NDArray[np.float64] = np.zeros((lat, n), f64)  # (latency, n) rad/s
        self.cmd_kick: NDArray[np.float64] = np.zeros((lat, n), f64)  # (latency, n) m/s
        self.ball_x: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m
        self.ball_y: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m
        self.ball_vx: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m/s
        self.ball_vy: NDArray[np.float64] = np.zeros(n, f64)  # (n,) m/s
        self._head = 0  # ring-buffer slot holding the oldest command

        # Constants of the step, the values the reference uses, as 0-d arrays (which ufuncs
        # take more cheaply than Python floats).
        dt = float(params.control_cycle)
        self._dt = constant(dt)
        self._half_dt = constant(dt * 0.5)
        self._b = constant(float(params.wheel_base))
        self._hb = constant(float(params.wheel_base) * 0.5)
        self._vmax = constant(float(params.max_wheel_speed))
        self._dv = constant(float(params.max_trans_accel) * dt)
        self._dw = constant(float(params.max_rot_accel) * dt)
        self._sigma = float(params.actuation_noise)
        self._acc_t = params.trans_command == "acceleration"
        self._acc_r = params.rot_command == "acceleration"
        self._amax_t = float(params.max_trans_accel)
        self._amax_r = float(params.max_rot_accel)
        xy, th = params.perception_noise_xy, params.perception_noise_theta
        noise = (xy, xy, th, params.perception_noise_v, params.perception_noise_omega)
        self._sig_observe = [float(s) for s in noise]  # the rows of observe()
        self._ball = params.ball
        self._kernel = None if params.ball is None else BallKernel(params, n)

        # Preallocated scratch, so that step() allocates (almost) nothing.
        self._alloc_scratch(n)

    def _alloc_scratch(self, n: int) -> None:
        f64 = np.float64
        self._s: list[NDArray[np.float64]] = [np.empty(n, f64) for _ in range(10)]
        self._noise: NDArray[np.float64] = np.empty((2, n), f64)  # (2, n) wheel noise
        self._b1: NDArray[np.bool_] = np.empty(n, np.bool_)
        self._b2: NDArray[np.bool_] = np.empty(n, np.bool_)
        self._ok: NDArray[np.bool_] = np.empty(n, np.bool_)
        self._arc = ArcScratch(n)
        self._normal_wheels = NormalDraws(2 * n, self._sigma)  # the draws of step()
        self._normal_robot = NormalDraws(5 * n, self._sig_observe)  # the draws of observe()
        self._normal_ball = (
            None if self._ball is None else NormalDraws(4 * n, float(self._ball.perception_noise))
        )
        if self._kernel is not None:
            self._kernel.resize(n)

    # -- properties -------------------------------------------------------------------

    @property
    def n_lanes(self) -> int:
        """Number of robots simulated together."""
        return self._n

    @property
    def params(self) -> PioneerParams:
        """The (validated) parameters shared by every lane."""
        return self._params

    @property
    def rng(self) -> np.random.Generator:
        """The one generator every random draw comes from."""
        return self._rng

    @property
    def has_ball(self) -> bool:
        """Whether the field has a ball (``params.ball`` is not ``None``)."""
        return self._ball is not None

    # -- set-up -----------------------------------------------------------------------

    def reset(
        self, mask: ArrayLike, x: PerLane, y: PerLane, theta: PerLane, **motion: Unpack[LaneMotion]
    ) -> None:
        """Put the masked lanes at pose ``(x, y, theta)`` moving at ``(v, omega)``, ``t = 0``.

        ``mask`` is a bool array of shape ``(n,)``; ``x``, ``y``, ``theta`` and the
        keyword-only ``v`` (m/s) and ``omega`` (rad/s) are scalars or arrays of shape
        ``(n,)`` (only their masked entries are used). The masked lanes get the true
        velocities ``v``, ``omega`` (default ``0.0``: at rest), every slot of their command
        buffer holds the commands that keep that velocity (``(v, omega)`` in ``"velocity"``
        mode, ``0.0`` in ``"acceleration"`` mode, and no kick), so they keep cruising at it
        until the commands given after the reset reach the wheels (``latency_cycles`` steps
        later), and their failure state is cleared; other lanes are untouched. Velocities
        beyond the wheel limit are not clamped: the buffered commands are saturated like
        any other. With a ball, ``ball_x``, ``ball_y`` (m), ``ball_vx``, ``ball_vy`` (m/s),
        scalars or ``(n,)``, place the masked lanes' balls; each one omitted leaves that
        quantity as it is (giving one without a ball is an error). Non-finite masked entries
        or wrong shapes raise :class:`SimError` before anything is changed.
        """
        m = self._place(mask, x, y, theta, motion)
        self.t[m] = 0.0
        self._cycles[m] = 0

    def teleport(
        self, mask: ArrayLike, x: PerLane, y: PerLane, theta: PerLane, **motion: Unpack[LaneMotion]
    ) -> None:
        """Like :meth:`reset` (same ``v``, ``omega`` and ball) but keep the lanes' time ``t``."""
        self._place(mask, x, y, theta, motion)

    def _lane_values(
        self, name: str, value: ArrayLike, m: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        # The masked entries of a scalar or (n,) argument, validated finite.
        n = self._n
        arr = np.asarray(value, dtype=np.float64)
        try:
            arr = np.broadcast_to(arr, (n,))
        except ValueError:
            raise SimError(
                f"{name} must be a scalar or shape ({n},), got shape {arr.shape}"
            ) from None
        sel: NDArray[np.float64] = arr[m]
        if not np.isfinite(sel).all():
            raise SimError(f"non-finite {name} in reset/teleport of lanes {np.flatnonzero(m)}")
        return sel

    def _speed(
        self, name: str, value: ArrayLike, m: NDArray[np.bool_]
    ) -> float | NDArray[np.float64]:
        # A float (the default 0.0 included) is assigned as a scalar: no allocation, and
        # for 0.0 exactly the assignments of a reset at rest.
        if isinstance(value, float):
            if not math.isfinite(value) and bool(m.any()):
                raise SimError(f"non-finite {name} in reset/teleport of lanes {np.flatnonzero(m)}")
            return value
        return self._lane_values(name, value, m)

    def _place(
        self,
        mask: ArrayLike,
        x: ArrayLike,
        y: ArrayLike,
        theta: ArrayLike,
        motion: LaneMotion,
    ) -> NDArray[np.bool_]:
        n = self._n
        m = np.asarray(mask)
        if m.dtype != np.bool_ or m.shape != (n,):
            raise SimError(f"mask must be a bool array of shape ({n},), got {m.dtype} {m.shape}")
        px = self._lane_values("x", x, m)
        py = self._lane_values("y", y, m)
        th = self._lane_values("theta", theta, m)  # a fresh copy, wrapped in place below
        sv = self._speed("v", motion.get("v", 0.0), m)
        sw = self._speed("omega", motion.get("omega", 0.0), m)
        given = list(given_ball(motion).items())
        if given and self._ball is None:
            raise SimError(
                f"{', '.join(name for name, _ in given)} given, but PioneerParams.ball is None"
            )
        ball_values = [(name, self._lane_values(name, value, m)) for name, value in given]
        wrap_angle(th)
        self.x[m] = px
        self.y[m] = py
        self.theta[m] = th
        self.v[m] = sv
        self.omega[m] = sw
        self.cmd_trans[:, m] = 0.0 if self._acc_t else sv
        self.cmd_rot[:, m] = 0.0 if self._acc_r else sw
        if self._ball is not None:
            self.cmd_kick[:, m] = 0.0
            for name, sel in ball_values:
                getattr(self, name)[m] = sel
        self.failed[m] = False
        self.failure[m] = FAILURE_NONE
        return m

    def select(self, lanes: ArrayLike) -> None:
        """Keep only the lanes ``lanes`` (indices, in the order given); drop the others.

        Each kept lane continues exactly where it was (pose, speeds, time, failure, ball and
        its pending commands). The state arrays are replaced, so references taken before
        no longer follow the simulator. Used to stop simulating lanes that have finished.
        """
        idx = np.asarray(lanes)
        if idx.ndim != 1 or idx.dtype.kind not in "iu" or len(idx) < 1:
            raise SimError(
                f"lanes must be a non-empty 1-d integer array, got {idx.dtype} {idx.shape}"
            )
        if idx.min() < 0 or idx.max() >= self._n or len(np.unique(idx)) != len(idx):
            raise SimError(f"lanes must be distinct indices in [0, {self._n}), got {idx.tolist()}")
        self.x, self.y, self.theta = self.x[idx], self.y[idx], self.theta[idx]
        self.v, self.omega, self.t = self.v[idx], self.omega[idx], self.t[idx]
        self._cycles = self._cycles[idx]
        self.failed, self.failure = self.failed[idx], self.failure[idx]
        self.cmd_trans, self.cmd_rot = self.cmd_trans[:, idx], self.cmd_rot[:, idx]
        self.cmd_kick = self.cmd_kick[:, idx]
        self.ball_x, self.ball_y = self.ball_x[idx], self.ball_y[idx]
        self.ball_vx, self.ball_vy = self.ball_vx[idx], self.ball_vy[idx]
        self._n = len(idx)
        self._alloc_scratch(self._n)

    # -- dynamics ---------------------------------------------------------------------

    def _commands(self, c: ArrayLike, name: str) -> NDArray[np.float64]:
        arr = np.asarray(c, dtype=np.float64)
        if arr.shape == (self._n,):
            return arr
        try:
            return np.broadcast_to(arr, (self._n,))
        except ValueError:
            raise SimError(
                f"{name} must be a scalar or shape ({self._n},), got shape {arr.shape}"
            ) from None

    @staticmethod
    def _store(
        dst: NDArray[np.float64], src: NDArray[np.float64], all_ok: bool, ok: NDArray[np.bool_]
    ) -> None:
        # Non-finite commands are stored as 0 so that no NaN ever enters the buffer.
        if all_ok:
            np.copyto(dst, src)
        else:
            dst.fill(0.0)
            np.copyto(dst, src, where=ok)

    def _clock(self) -> None:
        """Each lane's time from its control cycles (see :func:`clock_rate`)."""
        if self._rate:
            np.divide(self._cycles, self._rate, out=self.t)
        else:
            np.multiply(self._cycles, self._dt, out=self.t)

    def step(self, c_trans: ArrayLike, c_rot: ArrayLike, kick: ArrayLike | None = None) -> None:
        """Advance every lane by one control cycle under commands of shape ``(n,)``.

        ``c_trans`` is the translational command, ``c_rot`` the rotational one: a speed
        (m/s, rad/s) in ``"velocity"`` mode, an acceleration (m/s^2, rad/s^2) in
        ``"acceleration"`` mode; ``kick`` is the kick speed (m/s; ``None``: no kick). Scalars
        broadcast. Without a ball a kick has no effect (it is still checked). A lane given a
        non-finite command, or whose new state would be non-finite, is marked ``failed``
        with the reason and frozen; failed lanes (and their balls) do not move and never
        affect other lanes.
        """
        ct = self._commands(c_trans, "c_trans")
        cr = self._commands(c_rot, "c_rot")
        kc = None if kick is None else self._commands(kick, "kick")
        # A corrupted (non-finite) state is detected and reported below, not warned about.
        with np.errstate(invalid="ignore", over="ignore"):
            self._step(ct, cr, kc)

    def _step(
        self, ct: NDArray[np.float64], cr: NDArray[np.float64], kc: NDArray[np.float64] | None
    ) -> None:
        s0, s1, s2, s3, s4, s5, s6, s7, s8, s9 = self._s
        b1, b2, ok = self._b1, self._b2, self._ok
        failed = self.failed
        ball = self._ball is not None

        # 1. Command validity; a bad command fails its lane at once.
        np.isfinite(ct, out=ok)
        np.isfinite(cr, out=b1)
        np.logical_and(ok, b1, out=ok)
        if kc is not None:
            np.isfinite(kc, out=b1)
            np.logical_and(ok, b1, out=ok)
        cmd_ok = bool(ok.all())
        if not cmd_ok:
            np.logical_not(ok, out=b1)  # bad command
            np.logical_not(failed, out=b2)
            np.logical_and(b1, b2, out=b2)  # newly failed
            self.failure[b2] = FAILURE_NONFINITE_COMMAND
            np.logical_or(failed, b1, out=failed)

        # 2. Latency: apply the command from `latency` cycles ago, store the new one.
        #    The applied kick is copied to the ball's scratch before its slot is reused.
        lat = self._latency
        kernel = self._kernel
        kick = kernel.scratch[0] if kernel is not None else s0
        if lat == 0:
            self._store(s8, ct, cmd_ok, ok)
            self._store(s9, cr, cmd_ok, ok)
            app_t, app_r = s8, s9
            if ball:
                if kc is None:
                    kick.fill(0.0)
                else:
                    self._store(kick, kc, cmd_ok, ok)
        else:
            app_t, app_r = self.cmd_trans[self._head], self.cmd_rot[self._head]
            if ball:
                np.copyto(kick, self.cmd_kick[self._head])

        # 3. Acceleration mode: the target is v + clip(c) dt.
        if self._acc_t:
            np.clip(app_t, -self._amax_t, self._amax_t, out=s6)
            np.multiply(s6, self._dt, out=s6)
            np.add(self.v, s6, out=s6)
            app_t = s6
        if self._acc_r:
            np.clip(app_r, -self._amax_r, self._amax_r, out=s7)
            np.multiply(s7, self._dt, out=s7)
            np.add(self.omega, s7, out=s7)
            app_r = s7

        # 4. Wheel saturation: one common scale factor keeps the curve radius.
        #    max(|v - w b/2|, |v + w b/2|) == |v| + |w| b/2.
        np.abs(app_t, out=s0)
        np.abs(app_r, out=s1)
        np.multiply(s1, self._hb, out=s1)
        np.add(s0, s1, out=s0)
        np.maximum(s0, self._vmax, out=s0)
        np.divide(self._vmax, s0, out=s0)  # scale in (0, 1]
        np.multiply(app_t, s0, out=s1)  # v target
        np.multiply(app_r, s0, out=s2)  # omega target

        if lat != 0:
            head = self._head
            self._store(self.cmd_trans[head], ct, cmd_ok, ok)
            self._store(self.cmd_rot[head], cr, cmd_ok, ok)
            if ball:
                if kc is None:
                    self.cmd_kick[head].fill(0.0)
                else:
                    self._store(self.cmd_kick[head], kc, cmd_ok, ok)
            self._head = (head + 1) % lat

        # 5. Acceleration limits: v1 = min(max(target, v - dv), v + dv).
        v1, w1 = s3, s4
        np.subtract(self.v, self._dv, out=s0)
        np.maximum(s1, s0, out=v1)
        np.add(self.v, self._dv, out=s0)
        np.minimum(v1, s0, out=v1)
        np.subtract(self.omega, self._dw, out=s0)
        np.maximum(s2, s0, out=w1)
        np.add(self.omega, self._dw, out=s0)
        np.minimum(w1, s0, out=w1)

        # 6. Multiplicative wheel-speed noise, expressed as increments so that zero noise
        #    leaves v1, w1 bit-identical.
        noise = self._noise
        self._normal_wheels.fill(self._rng, noise)  # sigma N(0, 1)
        np.multiply(w1, self._hb, out=s0)
        np.subtract(v1, s0, out=s1)  # left wheel speed
        np.multiply(s1, noise[0], out=s1)  # its noise increment
        np.add(v1, s0, out=s2)  # right wheel speed
        np.multiply(s2, noise[1], out=s2)
        np.add(s1, s2, out=s0)
        np.multiply(s0, _HALF, out=s0)
        np.add(v1, s0, out=v1)  # v over this cycle
        np.subtract(s2, s1, out=s0)
        np.divide(s0, self._b, out=s0)
        np.add(w1, s0, out=w1)  # omega over this cycle

        # 7. Exact arc integration (rpllearn.sim.arc): a chord along the mid-arc heading.
        h = s5
        np.multiply(w1, self._half_dt, out=h)
        nx, ny, nth = s6, s7, s8
        arc(self.x, self.y, self.theta, v1, h, self._dt, nx, ny, nth, self._arc)
        wrap_angle(nth, s9)

        # 8. State validity. x and y are finite iff the old pose and the new v, omega are
        #    (a non-finite v or omega always reaches x and y: sin(h) != 0, cos(a) != 0 for
        #    finite non-zero doubles), and then the new theta is finite too.
        np.isfinite(nx, out=b1)
        np.isfinite(ny, out=b2)
        np.logical_and(b1, b2, out=b1)
        if kernel is not None:  # clears b1 where the ball is not finite
            balls = (self.ball_x, self.ball_y, self.ball_vx, self.ball_vy)
            kernel.step(balls, nx, ny, nth, v1, kick, b1, b2, ok)  # b2, ok free until the commit
        if not bool(b1.all()):
            np.logical_not(b1, out=b1)  # non-finite state
            np.logical_not(failed, out=b2)
            np.logical_and(b1, b2, out=b2)
            self.failure[b2] = FAILURE_NONFINITE_STATE
            np.logical_or(failed, b1, out=failed)

        # 9. Commit the lanes that are still alive.
        if not bool(failed.any()):
            np.copyto(self.x, nx)
            np.copyto(self.y, ny)
            np.copyto(self.theta, nth)
            np.copyto(self.v, v1)
            np.copyto(self.omega, w1)
            np.add(self._cycles, _ONE, out=self._cycles)
            self._clock()
            if kernel is not None:
                bs = kernel.scratch
                np.copyto(self.ball_x, bs[1])
                np.copyto(self.ball_y, bs[2])
                np.copyto(self.ball_vx, bs[3])
                np.copyto(self.ball_vy, bs[4])
        else:
            np.logical_not(failed, out=ok)
            np.copyto(self.x, nx, where=ok)
            np.copyto(self.y, ny, where=ok)
            np.copyto(self.theta, nth, where=ok)
            np.copyto(self.v, v1, where=ok)
            np.copyto(self.omega, w1, where=ok)
            np.add(self._cycles, 1.0, out=self._cycles, where=ok)
            self._clock()
            if kernel is not None:
                bs = kernel.scratch
                np.copyto(self.ball_x, bs[1], where=ok)
                np.copyto(self.ball_y, bs[2], where=ok)
                np.copyto(self.ball_vx, bs[3], where=ok)
                np.copyto(self.ball_vy, bs[4], where=ok)

    # -- perception -------------------------------------------------------------------

    def observe(self) -> Percept:
        """Perceived state of every lane: true state plus Gaussian perception noise."""
        noise = np.empty((5, self._n), np.float64)  # (5, n): x, y, theta, v, omega
        self._normal_robot.fill(self._rng, noise)  # sigma N(0, 1) a row
        noise[0] += self.x
        noise[1] += self.y
        noise[2] += self.theta
        noise[3] += self.v
        noise[4] += self.omega
        wrap_angle(noise[2])
        if self._ball is None:
            return Percept(noise[0], noise[1], noise[2], noise[3], noise[4])
        assert self._normal_ball is not None
        ball = np.empty((4, self._n), np.float64)  # (4, n): ball x, y, vx, vy
        self._normal_ball.fill(self._rng, ball)  # sigma N(0, 1)
        ball[0] += self.ball_x
        ball[1] += self.ball_y
        ball[2] += self.ball_vx
        ball[3] += self.ball_vy
        dist, bearing = locate(noise[0], noise[1], noise[2], ball[0], ball[1])
        return Percept(
            noise[0], noise[1], noise[2], noise[3], noise[4], ball[0], ball[1], ball[2], ball[3],
            dist, bearing,
        )  # fmt: skip

    def truth(self) -> Percept:
        """The true state of every lane as a :class:`Percept` (fresh copies; draws nothing)."""
        x, y, theta = self.x.copy(), self.y.copy(), self.theta.copy()
        if self._ball is None:
            return Percept(x, y, theta, self.v.copy(), self.omega.copy())
        dist, bearing = locate(x, y, theta, self.ball_x, self.ball_y)
        return Percept(
            x,
            y,
            theta,
            self.v.copy(),
            self.omega.copy(),
            self.ball_x.copy(),
            self.ball_y.copy(),
            self.ball_vx.copy(),
            self.ball_vy.copy(),
            dist,
            bearing,
        )

    def outside_field(self) -> NDArray[np.bool_]:
        """Lanes whose true position lies outside the field rectangle, shape ``(n,)``."""
        (x0, x1), (y0, y1) = self._params.field_x, self._params.field_y
        out: NDArray[np.bool_] = (self.x < x0) | (self.x > x1) | (self.y < y0) | (self.y > y1)
        return out

    def failure_names(self) -> list[str]:
        """The failure reason of every lane as a name from :data:`FAILURE_REASONS`."""
        return [FAILURE_REASONS[int(c)] for c in self.failure]
