"""FROZEN COPY, do not edit: ``rpllearn/sim/pioneer.py`` as it was before command modes and
the ball were added; ``test_no_ball_unchanged.py`` checks that the simulator without a ball
still behaves bit-identically to it.

Three amendments since it was frozen, and only these: its normals are drawn by
:class:`rpllearn.sim.noise.NormalDraws` (the Box-Muller transform that replaced
``Generator.standard_normal`` in the simulator, issue 15), in the same places and numbers,
scaled by their standard deviations as they are drawn, as the simulator's came to be; its
clock counts control cycles, ``t = cycles / rate``, as the simulator's came to (a sum of
cycles drifts by its round-off); and its arc takes sine and cosine from the polynomials of
:func:`rpllearn.sim.arc.arc` instead of libm, as the simulator's came to. So the comparison
goes on checking everything else bit for bit. The draws, the clock and the arc are marked
``amended``.

Vectorized simulator of Pioneer I differential-drive soccer robots.

The simulator advances ``n`` independent robots ("lanes") by one control cycle per
:meth:`PioneerSim.step`. State is stored struct-of-arrays with the lane axis first, one
``float64`` array per quantity, and every operation is a ufunc over all lanes; lanes are
distinguished by boolean masks, never by per-lane Python branches (the Gymnasium
``CartPoleVectorEnv`` habit). All quantities are SI: metres, radians, seconds.

The model of one control cycle, shared exactly with :mod:`rpllearn.sim.reference`:

1. The command ``(c_trans, c_rot)`` enters a latency ring buffer; the command applied in
   this cycle is the one given ``latency_cycles`` cycles ago. A reset fills every slot of
   the masked lanes' buffer with their start velocities ``(v, omega)`` (keyword arguments of
   :meth:`PioneerSim.reset`, default ``0.0``: at rest, zero commands), as if those had been
   the commands in force before the reset; a robot reset at speed therefore cruises at that
   speed until the first command given after the reset reaches the wheels.
2. Wheel saturation: the desired wheel speeds ``v -/+ omega * b / 2`` are scaled down by one
   common factor if either exceeds ``max_wheel_speed``, so a curve keeps its radius but is
   driven more slowly (translation and rotation compete for wheel speed).
3. Acceleration limits move ``v`` and ``omega`` toward the saturated targets.
4. Multiplicative actuation noise ``(1 + sigma * N(0, 1))`` perturbs each wheel speed; the
   noisy velocities are the robot's true velocities.
5. The pose is integrated exactly for constant ``(v, omega)`` over the cycle (an arc, or a
   straight line when ``omega == 0``) and ``theta`` is wrapped into ``[-pi, pi)``.

Random draws, in this order, all from the one generator given to the constructor:
``step`` draws ``standard_normal((2, n))`` (row 0 left wheel, row 1 right wheel) and
``observe`` draws ``standard_normal((5, n))`` (rows x, y, theta, v, omega). The draws happen
whatever the noise parameters and whichever lanes have failed, so the stream of one lane
never depends on another lane's fate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.errors import SimError
from rpllearn.sim.arc import ArcScratch, arc  # amended
from rpllearn.sim.noise import NormalDraws

__all__ = [
    "FAILURE_NONE",
    "FAILURE_NONFINITE_COMMAND",
    "FAILURE_NONFINITE_STATE",
    "FAILURE_REASONS",
    "Percept",
    "PioneerParams",
    "PioneerSim",
    "wrap_angle",
]

FAILURE_NONE = 0
FAILURE_NONFINITE_COMMAND = 1
FAILURE_NONFINITE_STATE = 2
#: Names of the failure reason codes stored in :attr:`PioneerSim.failure`, indexed by code.
FAILURE_REASONS: tuple[str, ...] = ("none", "non-finite command", "non-finite state")

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@dataclass(frozen=True)
class PioneerParams:
    """Physical and noise parameters of a Pioneer I robot and its field (SI units)."""

    control_cycle: float = 0.1  # s, one step
    wheel_base: float = 0.33  # m, distance between the wheels
    max_wheel_speed: float = 1.2  # m/s per wheel; translation and rotation compete for it
    max_trans_accel: float = 1.5  # m/s^2
    max_rot_accel: float = 6.0  # rad/s^2
    latency_cycles: int = 1  # commands take effect this many cycles later
    actuation_noise: float = 0.02  # relative std-dev of each wheel speed
    perception_noise_xy: float = 0.005  # m std-dev of perceived x, y
    perception_noise_theta: float = 0.002  # rad
    perception_noise_v: float = 0.005  # m/s
    perception_noise_omega: float = 0.005  # rad/s
    field_x: tuple[float, float] = (-6.0, 6.0)  # m, (min, max)
    field_y: tuple[float, float] = (-4.0, 4.0)  # m, (min, max)

    def validate(self) -> None:
        """Raise :class:`SimError` unless every parameter describes a possible robot."""
        positive = {
            "control_cycle": self.control_cycle,
            "wheel_base": self.wheel_base,
            "max_wheel_speed": self.max_wheel_speed,
            "max_trans_accel": self.max_trans_accel,
            "max_rot_accel": self.max_rot_accel,
        }
        for name, value in positive.items():
            if not _is_real(value) or not math.isfinite(value) or value <= 0.0:
                raise SimError(f"PioneerParams.{name} must be finite and > 0, got {value!r}")
        non_negative = {
            "actuation_noise": self.actuation_noise,
            "perception_noise_xy": self.perception_noise_xy,
            "perception_noise_theta": self.perception_noise_theta,
            "perception_noise_v": self.perception_noise_v,
            "perception_noise_omega": self.perception_noise_omega,
        }
        for name, value in non_negative.items():
            if not _is_real(value) or not math.isfinite(value) or value < 0.0:
                raise SimError(f"PioneerParams.{name} must be finite and >= 0, got {value!r}")
        lat = self.latency_cycles
        if isinstance(lat, bool) or not isinstance(lat, int | np.integer) or lat < 0:
            raise SimError(f"PioneerParams.latency_cycles must be an int >= 0, got {lat!r}")
        for name, bounds in (("field_x", self.field_x), ("field_y", self.field_y)):
            if (
                len(bounds) != 2
                or not all(_is_real(b) and math.isfinite(b) for b in bounds)
                or not bounds[0] < bounds[1]
            ):
                raise SimError(
                    f"PioneerParams.{name} must be finite (min, max) with min < max, got {bounds!r}"
                )


def _is_real(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


class Percept(NamedTuple):
    """What the robots perceive of their state: true state plus perception noise.

    Every field is a fresh ``float64`` array of shape ``(n,)``.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]  # wrapped into [-pi, pi)
    v: NDArray[np.float64]
    omega: NDArray[np.float64]


def wrap_angle(theta: NDArray[np.float64], scratch: NDArray[np.float64] | None = None) -> None:
    """Wrap angles in place into ``[-pi, pi)``; the same arithmetic as the reference.

    ``theta - 2 pi floor((theta + pi) / (2 pi))`` leaves angles already in range
    bit-identical (the common case in a step) and is much cheaper than ``np.remainder``;
    the two masked fix-ups absorb rounding at the interval ends, in this order so that the
    result always lies in ``[-pi, pi)``. ``scratch`` (same shape) avoids an allocation.
    """
    k = np.empty_like(theta) if scratch is None else scratch
    np.add(theta, _PI, out=k)
    np.multiply(k, _INV_TWO_PI, out=k)
    np.floor(k, out=k)
    np.multiply(k, _TWO_PI, out=k)
    np.subtract(theta, k, out=theta)
    mask = np.less(theta, -_PI)
    np.add(theta, _TWO_PI, out=theta, where=mask)
    np.greater_equal(theta, _PI, out=mask)
    np.subtract(theta, _TWO_PI, out=theta, where=mask)


class PioneerSim:
    """``n_lanes`` independent Pioneer I robots advanced together, one control cycle a step.

    Public state arrays (lane axis first, shape ``(n,)``, true state in SI units):
    ``x``, ``y``, ``theta``, ``v``, ``omega``, ``t`` (time since the lane's reset),
    ``failed`` (bool) and ``failure`` (int8 code into :data:`FAILURE_REASONS`), and the
    latency buffers ``cmd_trans``, ``cmd_rot`` of shape ``(latency_cycles, n)``.
    The arrays are updated in place; references to them stay valid across steps (until
    :meth:`select` drops lanes).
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
        # amended: the clock counts cycles (10 Hz in these tests)
        self._cycles: NDArray[np.int64] = np.zeros(n, np.int64)
        self.failed: NDArray[np.bool_] = np.zeros(n, np.bool_)  # (n,)
        self.failure: NDArray[np.int8] = np.zeros(n, np.int8)  # (n,) code
        self.cmd_trans: NDArray[np.float64] = np.zeros((lat, n), f64)  # (latency, n) m/s
        self.cmd_rot: NDArray[np.float64] = np.zeros((lat, n), f64)  # (latency, n) rad/s
        self._head = 0  # ring-buffer slot holding the oldest command

        # Constants of the step, as Python floats (the reference uses the same values).
        self._dt = float(params.control_cycle)
        self._half_dt = self._dt * 0.5
        self._b = float(params.wheel_base)
        self._hb = self._b * 0.5
        self._vmax = float(params.max_wheel_speed)
        self._dv = float(params.max_trans_accel) * self._dt
        self._dw = float(params.max_rot_accel) * self._dt
        self._sigma = float(params.actuation_noise)

        # Preallocated scratch, so that step() allocates (almost) nothing.
        self._s: list[NDArray[np.float64]] = [np.empty(n, f64) for _ in range(10)]
        self._noise: NDArray[np.float64] = np.empty((2, n), f64)  # (2, n) wheel noise
        self._b1: NDArray[np.bool_] = np.empty(n, np.bool_)
        self._b2: NDArray[np.bool_] = np.empty(n, np.bool_)
        self._ok: NDArray[np.bool_] = np.empty(n, np.bool_)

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

    # -- set-up -----------------------------------------------------------------------

    def reset(
        self,
        mask: ArrayLike,
        x: ArrayLike,
        y: ArrayLike,
        theta: ArrayLike,
        *,
        v: ArrayLike = 0.0,
        omega: ArrayLike = 0.0,
    ) -> None:
        """Put the masked lanes at pose ``(x, y, theta)`` moving at ``(v, omega)``, ``t = 0``.

        ``mask`` is a bool array of shape ``(n,)``; ``x``, ``y``, ``theta`` and the
        keyword-only ``v`` (m/s) and ``omega`` (rad/s) are scalars or arrays of shape
        ``(n,)`` (only their masked entries are used). The masked lanes get the true
        velocities ``v``, ``omega`` (default ``0.0``: at rest), every slot of their command
        buffer holds ``(v, omega)`` (the commands that produced that velocity), so they keep
        cruising at it until the commands given after the reset reach the wheels
        (``latency_cycles`` steps later), and their failure state is cleared; other lanes
        are untouched. Velocities beyond the wheel limit are not clamped: the
        buffered commands are saturated like any other. Non-finite masked entries or
        wrong shapes raise :class:`SimError` before anything is changed.
        """
        m = self._place(mask, x, y, theta, v, omega)
        self.t[m] = 0.0
        self._cycles[m] = 0

    def teleport(
        self,
        mask: ArrayLike,
        x: ArrayLike,
        y: ArrayLike,
        theta: ArrayLike,
        *,
        v: ArrayLike = 0.0,
        omega: ArrayLike = 0.0,
    ) -> None:
        """Like :meth:`reset` (same ``v``, ``omega``) but keep the lanes' time ``t``."""
        self._place(mask, x, y, theta, v, omega)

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
        v: ArrayLike,
        omega: ArrayLike,
    ) -> NDArray[np.bool_]:
        n = self._n
        m = np.asarray(mask)
        if m.dtype != np.bool_ or m.shape != (n,):
            raise SimError(f"mask must be a bool array of shape ({n},), got {m.dtype} {m.shape}")
        px = self._lane_values("x", x, m)
        py = self._lane_values("y", y, m)
        th = self._lane_values("theta", theta, m)  # a fresh copy, wrapped in place below
        sv = self._speed("v", v, m)
        sw = self._speed("omega", omega, m)
        wrap_angle(th)
        self.x[m] = px
        self.y[m] = py
        self.theta[m] = th
        self.v[m] = sv
        self.omega[m] = sw
        self.cmd_trans[:, m] = sv
        self.cmd_rot[:, m] = sw
        self.failed[m] = False
        self.failure[m] = FAILURE_NONE
        return m

    def select(self, lanes: ArrayLike) -> None:
        """Keep only the lanes ``lanes`` (indices, in the order given); drop the others.

        Each kept lane continues exactly where it was (pose, speeds, time, failure and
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
        n = self._n = len(idx)
        self._s = [np.empty(n, np.float64) for _ in range(10)]
        self._noise = np.empty((2, n), np.float64)
        self._b1, self._b2, self._ok = (np.empty(n, np.bool_) for _ in range(3))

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

    def step(self, c_trans: ArrayLike, c_rot: ArrayLike) -> None:
        """Advance every lane by one control cycle under commands of shape ``(n,)``.

        ``c_trans`` is the commanded translational speed (m/s), ``c_rot`` the rotational
        speed (rad/s); scalars broadcast. A lane given a non-finite command, or whose new
        state would be non-finite, is marked ``failed`` with the reason and frozen; failed
        lanes do not move and never affect other lanes.
        """
        ct = self._commands(c_trans, "c_trans")
        cr = self._commands(c_rot, "c_rot")
        # A corrupted (non-finite) state is detected and reported below, not warned about.
        with np.errstate(invalid="ignore", over="ignore"):
            self._step(ct, cr)

    def _step(self, ct: NDArray[np.float64], cr: NDArray[np.float64]) -> None:
        s0, s1, s2, s3, s4, s5, s6, s7, s8, s9 = self._s
        b1, b2, ok = self._b1, self._b2, self._ok
        failed = self.failed

        # 1. Command validity; a bad command fails its lane at once.
        np.isfinite(ct, out=ok)
        np.isfinite(cr, out=b1)
        np.logical_and(ok, b1, out=ok)
        cmd_ok = bool(ok.all())
        if not cmd_ok:
            np.logical_not(ok, out=b1)  # bad command
            np.logical_not(failed, out=b2)
            np.logical_and(b1, b2, out=b2)  # newly failed
            self.failure[b2] = FAILURE_NONFINITE_COMMAND
            np.logical_or(failed, b1, out=failed)

        # 2. Latency: apply the command from `latency` cycles ago, store the new one.
        lat = self._latency
        if lat == 0:
            self._store(s8, ct, cmd_ok, ok)
            self._store(s9, cr, cmd_ok, ok)
            app_t, app_r = s8, s9
        else:
            app_t, app_r = self.cmd_trans[self._head], self.cmd_rot[self._head]

        # 3. Wheel saturation: one common scale factor keeps the curve radius.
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
            self._head = (head + 1) % lat

        # 4. Acceleration limits: v1 = min(max(target, v - dv), v + dv).
        v1, w1 = s3, s4
        np.subtract(self.v, self._dv, out=s0)
        np.maximum(s1, s0, out=v1)
        np.add(self.v, self._dv, out=s0)
        np.minimum(v1, s0, out=v1)
        np.subtract(self.omega, self._dw, out=s0)
        np.maximum(s2, s0, out=w1)
        np.add(self.omega, self._dw, out=s0)
        np.minimum(w1, s0, out=w1)

        # 5. Multiplicative wheel-speed noise, expressed as increments so that zero noise
        #    leaves v1, w1 bit-identical.
        noise = self._noise
        NormalDraws(noise.size, self._sigma).fill(self._rng, noise)  # amended: sigma N(0, 1)
        np.multiply(w1, self._hb, out=s0)
        np.subtract(v1, s0, out=s1)  # left wheel speed
        np.multiply(s1, noise[0], out=s1)  # its noise increment
        np.add(v1, s0, out=s2)  # right wheel speed
        np.multiply(s2, noise[1], out=s2)
        np.add(s1, s2, out=s0)
        np.multiply(s0, 0.5, out=s0)
        np.add(v1, s0, out=v1)  # v over this cycle
        np.subtract(s2, s1, out=s0)
        np.divide(s0, self._b, out=s0)
        np.add(w1, s0, out=w1)  # omega over this cycle

        # 6. Exact arc integration: chord length v dt sin(h)/h along heading theta + h,
        #    h = omega dt / 2. The arithmetic mask z = (h == 0) makes sin(h)/h -> 1 without
        #    a division by zero (for any h != 0, sin(h)/h is accurate in floating point).
        h = s5
        np.multiply(w1, self._half_dt, out=h)
        nx, ny, nth = s6, s7, s8
        scratch = ArcScratch(self._n)  # amended: the arc of rpllearn.sim.arc
        arc(self.x, self.y, self.theta, v1, h, self._dt, nx, ny, nth, scratch)  # amended
        wrap_angle(nth, s9)

        # 7. State validity. x and y are finite iff the old pose and the new v, omega are
        #    (a non-finite v or omega always reaches x and y: sin(h) != 0, cos(a) != 0 for
        #    finite non-zero doubles), and then the new theta is finite too.
        np.isfinite(nx, out=b1)
        np.isfinite(ny, out=b2)
        np.logical_and(b1, b2, out=b1)
        if not bool(b1.all()):
            np.logical_not(b1, out=b1)  # non-finite state
            np.logical_not(failed, out=b2)
            np.logical_and(b1, b2, out=b2)
            self.failure[b2] = FAILURE_NONFINITE_STATE
            np.logical_or(failed, b1, out=failed)

        # 8. Commit the lanes that are still alive.
        if not bool(failed.any()):
            np.copyto(self.x, nx)
            np.copyto(self.y, ny)
            np.copyto(self.theta, nth)
            np.copyto(self.v, v1)
            np.copyto(self.omega, w1)
            self._cycles += 1
            np.divide(self._cycles, round(1.0 / self._dt), out=self.t)
        else:
            np.logical_not(failed, out=ok)
            np.copyto(self.x, nx, where=ok)
            np.copyto(self.y, ny, where=ok)
            np.copyto(self.theta, nth, where=ok)
            np.copyto(self.v, v1, where=ok)
            np.copyto(self.omega, w1, where=ok)
            np.add(self._cycles, 1, out=self._cycles, where=ok)
            np.divide(self._cycles, round(1.0 / self._dt), out=self.t)

    # -- perception -------------------------------------------------------------------

    def observe(self) -> Percept:
        """Perceived state of every lane: true state plus Gaussian perception noise."""
        p = self._params
        sig = [
            p.perception_noise_xy,
            p.perception_noise_xy,
            p.perception_noise_theta,
            p.perception_noise_v,
            p.perception_noise_omega,
        ]
        noise = NormalDraws(5 * self._n, sig).draw(self._rng).reshape(5, self._n)  # amended
        noise[0] += self.x
        noise[1] += self.y
        noise[2] += self.theta
        noise[3] += self.v
        noise[4] += self.omega
        wrap_angle(noise[2])
        return Percept(noise[0], noise[1], noise[2], noise[3], noise[4])

    def outside_field(self) -> NDArray[np.bool_]:
        """Lanes whose true position lies outside the field rectangle, shape ``(n,)``."""
        (x0, x1), (y0, y1) = self._params.field_x, self._params.field_y
        out: NDArray[np.bool_] = (self.x < x0) | (self.x > x1) | (self.y < y0) | (self.y > y1)
        return out

    def failure_names(self) -> list[str]:
        """The failure reason of every lane as a name from :data:`FAILURE_REASONS`."""
        return [FAILURE_REASONS[int(c)] for c in self.failure]
