"""The fit of the simulator's model (:mod:`rpllearn.fit.model`) to logged cycles.

Every estimate is a weighted one, so that a bootstrap resample is a vector of weights over
the same cycles (see :mod:`rpllearn.fit.run`). The steps, for each candidate latency
``L = 0..LATENCY_MAX`` (all candidates on the same cycles, ``k >= LATENCY_MAX``):

1. **Limits** ``A``, ``R``, ``V`` by least squares on the model's one-step prediction of the
   velocities, solved as a fixed point: given the limits, a cycle is *acceleration-limited*
   in ``v`` when ``|T_v - v_k| > A dt``; there the model predicts ``v_k + sign(T_v - v_k) A
   dt``, so the least-squares ``A`` is the mean of ``sign(T_v - v_k) (v_{k+1} - v_k) / dt``
   over those cycles (the same for ``R``). A cycle is *saturated* when ``s < 1`` and neither
   velocity is acceleration-limited; there the model predicts the wheels ``V u`` with ``u =
   (c_v -/+ c_w b/2) / (|c_v| + |c_w| b/2)``, so ``V = sum(l' u_l + r' u_r) / sum(u_l^2 +
   u_r^2)`` (``l'``, ``r'``: the next wheel speeds). Robustly: the cycles within ``MARGIN``
   of the limit (``|T_v - v_k| / (A dt)`` in ``1 -/+ MARGIN``) are left out, since the noise
   of the perceived ``v_k`` may put them on the wrong side, which would bias ``A`` and ``V``
   low. A limit is identified when it binds in at least ``MIN_CYCLES_PER_LIMIT`` cycles (for
   ``V``: cycles whose commands ask for more than ``(1 + MARGIN) V``, since commands just
   beyond the limit cannot tell a saturation from none). The classification is redone with
   the new limits until it no longer changes (started from high percentiles of the observed
   changes and wheel speeds; from below or above, the estimate moves towards the limit).
2. **Latency**: the candidate whose predicted velocities fit best, by the mean square of the
   wheel-speed residuals ``(r_v -/+ r_w b/2)``.
3. **Velocity noise**: at that latency the residuals ``(r_v, r_w)`` of a cycle are Gaussian
   with covariance ``sigma_a^2 W + diag(c_v sigma_v^2, c_w sigma_w^2)``: the wheel noise of
   the predicted wheels ``l``, ``r`` (``W = [[(l^2 + r^2)/4, (r^2 - l^2)/(2b)], [., (l^2 +
   r^2)/b^2]]``) plus the perception noise of ``v_{k+1}`` (and of ``v_k`` where the prediction
   starts from it, an acceleration-limited cycle: ``c = 2``, else ``c = 1``). The three
   variances are the maximum-likelihood estimate (Fisher scoring from a moment estimate).
4. **Pose noise**: the perceived pose against the pose integrated along the perceived
   velocities (:func:`rpllearn.fit.model.arc_step`): ``E[r_theta^2] = 2 sigma_theta^2 + dt^2
   sigma_w^2``, ``E[r_x^2 + r_y^2] = 4 sigma_xy^2 + dt^2 sigma_v^2 + E[d^2] (sigma_theta^2 +
   dt^2 sigma_w^2 / 4)`` (``d``: the chord of the cycle), solved for ``sigma_theta`` and
   ``sigma_xy``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpllearn.angles import wrap_angle
from rpllearn.arrays import FloatArray, IntArray
from rpllearn.fit.logs import LATENCY_MAX, LogSet
from rpllearn.fit.model import Limits, arc_step, predict, targets, wheels

__all__ = [
    "CHUNK",
    "MARGIN",
    "MIN_CYCLES_PER_LIMIT",
    "PARAMETERS",
    "Estimate",
    "LimitFit",
    "PoseResiduals",
    "Residuals",
    "Transitions",
    "fit",
    "fit_limits",
    "noise_covariance",
    "pose_residuals",
    "residuals",
    "transitions",
]

#: The fitted parameters, named as in :class:`rpllearn.sim.pioneer.PioneerParams` (SI).
PARAMETERS = (
    "latency_cycles",
    "max_trans_accel",
    "max_rot_accel",
    "max_wheel_speed",
    "actuation_noise",
    "perception_noise_xy",
    "perception_noise_theta",
    "perception_noise_v",
    "perception_noise_omega",
)
MARGIN = 0.25  # a cycle within this share of A dt (R dt) of the limit is left out
MIN_CYCLES_PER_LIMIT = 10  # a limit that binds in fewer cycles is not identified
CHUNK = 100  # cycles per resampling unit: long episodes are resampled in chunks
_MAX_ITER = 30
_FLOOR = 1e-14  # the smallest variance the noise fit returns


@dataclass(frozen=True)
class Transitions:
    """The logged cycles of the fit, stacked over episodes (SI).

    Velocity cycles ``k = LATENCY_MAX .. n-2`` of every episode: the perceived velocities at
    ``k`` and ``k+1`` and, per candidate latency ``L``, the command given at ``k - L``. Pose
    cycles ``k = 0 .. n-2``: the perceived poses at ``k`` and ``k+1`` and the velocities at
    ``k+1``. Each cycle belongs to a resampling unit (an episode, or a chunk of a long one).
    """

    v: FloatArray
    w: FloatArray
    v1: FloatArray
    w1: FloatArray
    cmd: tuple[tuple[FloatArray, FloatArray], ...]  # per latency: (c_v, c_w)
    unit: IntArray
    episode: IntArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    x1: FloatArray
    y1: FloatArray
    theta1: FloatArray
    pv1: FloatArray
    pw1: FloatArray
    pose_unit: IntArray
    n_units: int
    dt: float
    wheel_base: float


def transitions(logs: LogSet, wheel_base: float) -> Transitions:
    """The cycles of every episode of `logs`."""
    cols: dict[str, list[FloatArray]] = {}
    units: list[IntArray] = []
    pose_units: list[IntArray] = []
    episodes: list[IntArray] = []
    cmds: list[list[tuple[FloatArray, FloatArray]]] = [[] for _ in range(LATENCY_MAX + 1)]
    n_units = 0

    def add(name: str, values: FloatArray) -> None:
        cols.setdefault(name, []).append(values)

    for i, ep in enumerate(logs.episodes):
        k = np.arange(LATENCY_MAX, ep.n - 1)
        add("v", ep.v[k])
        add("w", ep.omega[k])
        add("v1", ep.v[k + 1])
        add("w1", ep.omega[k + 1])
        for lat in range(LATENCY_MAX + 1):
            cmds[lat].append((ep.cmd_v[k - lat], ep.cmd_omega[k - lat]))
        units.append(n_units + k // CHUNK)
        episodes.append(np.full(len(k), i, np.int64))
        p = np.arange(ep.n - 1)
        for name, arr in (("x", ep.x), ("y", ep.y), ("theta", ep.theta)):
            add(name, arr[p])
            add(name + "1", arr[p + 1])
        add("pv1", ep.v[p + 1])
        add("pw1", ep.omega[p + 1])
        pose_units.append(n_units + p // CHUNK)
        n_units += (ep.n - 2) // CHUNK + 1
    cat = {name: np.concatenate(parts) for name, parts in cols.items()}
    return Transitions(
        cmd=tuple(
            (np.concatenate([c[0] for c in per]), np.concatenate([c[1] for c in per]))
            for per in cmds
        ),
        unit=np.concatenate(units).astype(np.int64),
        episode=np.concatenate(episodes),
        pose_unit=np.concatenate(pose_units).astype(np.int64),
        n_units=n_units,
        dt=logs.dt,
        wheel_base=wheel_base,
        **cat,
    )


@dataclass(frozen=True)
class LimitFit:
    """The limits fitted at one latency, with the cycles each was estimated on."""

    limits: Limits
    n_accel_v: int  # cycles clearly acceleration-limited in v
    n_accel_w: int  # ... in omega
    n_saturated: int  # cycles asking for more than (1 + MARGIN) V, not acceleration-limited
    mse: float  # mean square wheel-speed residual, (m/s)^2


@dataclass(frozen=True)
class Estimate:
    """One fit: every parameter (SI; the latency in cycles) and its diagnostics."""

    values: dict[str, float]  # by PARAMETERS
    by_latency: tuple[LimitFit, ...]  # the limit fit at every candidate latency

    @property
    def latency(self) -> int:
        """The chosen latency in cycles."""
        return int(self.values["latency_cycles"])

    @property
    def limits(self) -> Limits:
        """The fitted limits at the chosen latency."""
        return self.by_latency[self.latency].limits

    @property
    def chosen(self) -> LimitFit:
        """The limit fit at the chosen latency."""
        return self.by_latency[self.latency]

    def noise_start(self) -> FloatArray:
        """The fitted variances of the velocity noise, to start another fit from."""
        names = ("actuation_noise", "perception_noise_v", "perception_noise_omega")
        return np.array([max(self.values[n] ** 2, 1e-8) for n in names])


def fit(tr: Transitions, unit_weight: FloatArray, start: Estimate | None = None) -> Estimate:
    """Fit every parameter on the cycles, each unit weighted by `unit_weight` (``(n_units,)``:
    ones for the logs as they are, counts for a bootstrap resample).

    `start` (a fit of the same cycles) warm-starts the limits of every latency.
    """
    weight: FloatArray = unit_weight[tr.unit]
    fits = tuple(
        fit_limits(tr, lat, weight, start.by_latency[lat].limits if start else None)
        for lat in range(LATENCY_MAX + 1)
    )
    lat = int(np.argmin([f.mse for f in fits]))
    res = residuals(tr, lat, fits[lat].limits)
    act, pv, pw = _velocity_noise(
        res, weight, tr.wheel_base, start.noise_start() if start is not None else None
    )
    xy, th = _pose_noise(tr, unit_weight[tr.pose_unit], pv, pw)
    values = {
        "latency_cycles": float(lat),
        "max_trans_accel": fits[lat].limits.trans_accel,
        "max_rot_accel": fits[lat].limits.rot_accel,
        "max_wheel_speed": fits[lat].limits.wheel_speed,
        "actuation_noise": act,
        "perception_noise_xy": xy,
        "perception_noise_theta": th,
        "perception_noise_v": pv,
        "perception_noise_omega": pw,
    }
    return Estimate(values, fits)


# -- 1. the limits ------------------------------------------------------------------------


def fit_limits(
    tr: Transitions, latency: int, weight: FloatArray, start: Limits | None = None
) -> LimitFit:
    """The least-squares limits ``A``, ``R``, ``V`` at one latency (the fixed point)."""
    c_v, c_w = tr.cmd[latency]
    used = weight > 0
    lim = start or _initial_limits(tr, used)
    dt, b = tr.dt, tr.wheel_base
    seen: set[bytes] = set()
    for _ in range(_MAX_ITER):
        t_v, t_w, s = targets(c_v, c_w, lim.wheel_speed, b)
        gap_v = np.abs(t_v - tr.v) / (lim.trans_accel * dt)  # > 1: acceleration-limited
        gap_w = np.abs(t_w - tr.w) / (lim.rot_accel * dt)
        acc_v = used & (gap_v > 1.0 + MARGIN)
        acc_w = used & (gap_w > 1.0 + MARGIN)
        sat = used & (s < 1.0) & (gap_v < 1.0 - MARGIN) & (gap_w < 1.0 - MARGIN)
        classes = np.packbits(np.concatenate([acc_v, acc_w, sat])).tobytes()
        if classes in seen:
            # The same cycles bind as before: the limits are the fixed point (or, rarely, a
            # cycle of cycles flipping at the edge, where any of its limits is as good).
            break
        seen.add(classes)
        lim = Limits(
            _accel(tr.v, tr.v1, t_v, acc_v, weight, dt, lim.trans_accel),
            _accel(tr.w, tr.w1, t_w, acc_w, weight, dt, lim.rot_accel),
            _wheel_speed(tr, c_v, c_w, sat, weight, lim.wheel_speed),
        )
    p_v, p_w = predict(tr.v, tr.w, c_v, c_w, lim, b, dt)
    r_l, r_r = wheels(tr.v1 - p_v, tr.w1 - p_w, b)
    mse = float(np.sum(weight * (r_l**2 + r_r**2)) / max(np.sum(weight), 1e-300))
    clearly = sat & (s < 1.0 / (1.0 + MARGIN))  # saturation beyond doubt
    return LimitFit(lim, int(acc_v.sum()), int(acc_w.sum()), int(clearly.sum()), mse)


def _initial_limits(tr: Transitions, used: NDArray[np.bool_]) -> Limits:
    """High percentiles of the observed accelerations and wheel speeds."""
    l1, r1 = wheels(tr.v1[used], tr.w1[used], tr.wheel_base)
    return Limits(
        max(float(np.percentile(np.abs(tr.v1 - tr.v)[used], 99)) / tr.dt, 1e-6),
        max(float(np.percentile(np.abs(tr.w1 - tr.w)[used], 99)) / tr.dt, 1e-6),
        max(float(np.percentile(np.maximum(np.abs(l1), np.abs(r1)), 99)), 1e-6),
    )


def _accel(
    vel: FloatArray,
    vel1: FloatArray,
    target: FloatArray,
    limited: NDArray[np.bool_],
    weight: FloatArray,
    dt: float,
    previous: float,
) -> float:
    """Least-squares limit over the limited cycles: mean of sign(T - v_k)(v_{k+1} - v_k)/dt."""
    w = weight[limited]
    total = float(w.sum())
    if total <= 0.0:
        return previous  # nothing binds: not identified
    change = np.sign(target[limited] - vel[limited]) * (vel1[limited] - vel[limited])
    return max(float(np.sum(w * change)) / (total * dt), 1e-6)


def _wheel_speed(
    tr: Transitions,
    c_v: FloatArray,
    c_w: FloatArray,
    saturated: NDArray[np.bool_],
    weight: FloatArray,
    previous: float,
) -> float:
    """Least-squares V over the saturated cycles: the wheels are predicted as V u."""
    if not saturated.any():
        return previous  # no command asked for more than the wheels give: not identified
    b = tr.wheel_base
    demand = np.abs(c_v[saturated]) + np.abs(c_w[saturated]) * (b / 2.0)
    u_l, u_r = wheels(c_v[saturated] / demand, c_w[saturated] / demand, b)
    l1, r1 = wheels(tr.v1[saturated], tr.w1[saturated], b)
    w = weight[saturated]
    return max(float(np.sum(w * (l1 * u_l + r1 * u_r)) / np.sum(w * (u_l**2 + u_r**2))), 1e-6)


# -- 3. the velocity noise ----------------------------------------------------------------


@dataclass(frozen=True)
class Residuals:
    """The one-step velocity residuals at one latency and what the noise model needs."""

    r_v: FloatArray  # v_{k+1} - predicted, m/s
    r_w: FloatArray  # rad/s
    left: FloatArray  # predicted wheel speeds, m/s
    right: FloatArray
    c_v: FloatArray  # 2 where the prediction starts from the perceived v_k, else 1
    c_w: FloatArray
    error_v: FloatArray  # the change the command asks for: T_v - v_k
    error_w: FloatArray


def residuals(tr: Transitions, latency: int, limits: Limits) -> Residuals:
    """The residuals of the model with `limits` at `latency`."""
    c_v, c_w = tr.cmd[latency]
    b, dt = tr.wheel_base, tr.dt
    t_v, t_w, _ = targets(c_v, c_w, limits.wheel_speed, b)
    p_v, p_w = predict(tr.v, tr.w, c_v, c_w, limits, b, dt)
    left, right = wheels(p_v, p_w, b)
    acc_v = np.abs(t_v - tr.v) > limits.trans_accel * dt
    acc_w = np.abs(t_w - tr.w) > limits.rot_accel * dt
    return Residuals(
        tr.v1 - p_v,
        tr.w1 - p_w,
        left,
        right,
        np.where(acc_v, 2.0, 1.0),
        np.where(acc_w, 2.0, 1.0),
        t_v - tr.v,
        t_w - tr.w,
    )


def noise_covariance(
    res: Residuals, variances: tuple[float, float, float], wheel_base: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(s11, s12, s22)``: the model's covariance of ``(r_v, r_w)`` per cycle."""
    return _combine(np.asarray(variances, np.float64), _components(res, wheel_base))


def _combine(
    theta: FloatArray, g: list[tuple[FloatArray, FloatArray, FloatArray]]
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``sum_j theta_j G_j`` as ``(s11, s12, s22)``."""
    out = []
    for e in range(3):
        total = np.zeros_like(g[0][0])
        for th, gj in zip(theta, g, strict=True):
            total = total + th * gj[e]
        out.append(total)
    return out[0], out[1], out[2]


def _components(res: Residuals, b: float) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
    """The covariance per unit variance of each noise, as (g11, g12, g22)."""
    sq = res.left**2 + res.right**2
    zero = np.zeros_like(sq)
    wheel = (sq / 4.0, (res.right**2 - res.left**2) / (2.0 * b), sq / b**2)
    return [wheel, (res.c_v, zero, zero), (zero, zero, res.c_w)]


def _velocity_noise(
    res: Residuals, weight: FloatArray, b: float, start: FloatArray | None = None
) -> tuple[float, float, float]:
    """Maximum likelihood (sigma_a, sigma_v, sigma_w) of the velocity residuals, from the
    variances `start` or else from a moment estimate."""
    g = _components(res, b)
    theta = _moment_start(res, g, weight) if start is None else start
    ll = _loglik(res, g, weight, theta)
    for _ in range(50):
        score, info = _score(res, g, weight, theta)
        try:
            step = np.linalg.solve(info, score)
        except np.linalg.LinAlgError:
            break
        for _ in range(20):  # halve the step until the likelihood does not drop
            new = np.maximum(theta + step, _FLOOR)
            new_ll = _loglik(res, g, weight, new)
            if new_ll >= ll:
                break
            step = step / 2.0
        else:
            break
        done = bool(np.all(np.abs(new - theta) <= 1e-7 * np.maximum(theta, 1e-12)))
        theta, ll = new, new_ll
        if done:
            break
    sd = np.sqrt(theta)
    return float(sd[0]), float(sd[1]), float(sd[2])


def _moment_start(
    res: Residuals, g: list[tuple[FloatArray, FloatArray, FloatArray]], weight: FloatArray
) -> FloatArray:
    """Least squares of the residual products on the covariance components."""
    y = np.concatenate([res.r_v**2, res.r_v * res.r_w, res.r_w**2])
    x = np.column_stack([np.concatenate(gj) for gj in g])
    sw = np.sqrt(np.tile(weight, 3))
    theta, *_ = np.linalg.lstsq(x * sw[:, None], y * sw, rcond=None)
    return np.maximum(np.asarray(theta, np.float64), 1e-8)


def _inverse(
    theta: FloatArray, g: list[tuple[FloatArray, FloatArray, FloatArray]]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(p11, p12, p22, det)``: the inverse of the covariance and its determinant."""
    s11, s12, s22 = _combine(theta, g)
    det = s11 * s22 - s12 * s12
    return s22 / det, -s12 / det, s11 / det, det


def _loglik(
    res: Residuals,
    g: list[tuple[FloatArray, FloatArray, FloatArray]],
    weight: FloatArray,
    theta: FloatArray,
) -> float:
    p11, p12, p22, det = _inverse(theta, g)
    quad = p11 * res.r_v**2 + 2.0 * p12 * res.r_v * res.r_w + p22 * res.r_w**2
    return float(-0.5 * np.sum(weight * (np.log(det) + quad)))


def _score(
    res: Residuals,
    g: list[tuple[FloatArray, FloatArray, FloatArray]],
    weight: FloatArray,
    theta: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Score and Fisher information of the Gaussian likelihood in the three variances:
    ``U_j = 1/2 sum(u' G_j u - tr(P G_j))``, ``F_jk = 1/2 sum tr(P G_j P G_k)``, ``u = P r``."""
    p11, p12, p22, _ = _inverse(theta, g)
    u1 = p11 * res.r_v + p12 * res.r_w
    u2 = p12 * res.r_v + p22 * res.r_w
    m = []  # P G_j as (m11, m12, m21, m22)
    score = np.zeros(3)
    for j, (g11, g12, g22) in enumerate(g):
        m.append(
            (
                p11 * g11 + p12 * g12,
                p11 * g12 + p12 * g22,
                p12 * g11 + p22 * g12,
                p12 * g12 + p22 * g22,
            )
        )
        quad = g11 * u1**2 + 2.0 * g12 * u1 * u2 + g22 * u2**2
        score[j] = 0.5 * np.sum(weight * (quad - m[j][0] - m[j][3]))
    info = np.zeros((3, 3))
    for j in range(3):
        for k in range(j, 3):
            a, c = m[j], m[k]
            tr_jk = a[0] * c[0] + a[1] * c[2] + a[2] * c[1] + a[3] * c[3]
            info[j, k] = info[k, j] = 0.5 * np.sum(weight * tr_jk)
    return score, info


# -- 4. the pose noise --------------------------------------------------------------------


@dataclass(frozen=True)
class PoseResiduals:
    """Perceived pose minus the pose integrated from the one before (SI, theta wrapped)."""

    r_x: FloatArray
    r_y: FloatArray
    r_theta: FloatArray
    chord: FloatArray  # m, the distance of the cycle


def pose_residuals(tr: Transitions) -> PoseResiduals:
    """The residuals of every pose cycle."""
    px, py, pth = arc_step(tr.x, tr.y, tr.theta, tr.pv1, tr.pw1, tr.dt)
    r_th = np.asarray(tr.theta1 - pth, np.float64)
    wrap_angle(r_th)
    return PoseResiduals(tr.x1 - px, tr.y1 - py, r_th, np.hypot(px - tr.x, py - tr.y))


def _pose_noise(
    tr: Transitions, weight: FloatArray, sigma_v: float, sigma_w: float
) -> tuple[float, float]:
    """(sigma_xy, sigma_theta) from the pose residuals, less the velocities' noise."""
    res = pose_residuals(tr)
    total = float(weight.sum())

    def mean(a: FloatArray) -> float:
        return float(np.sum(weight * a)) / total

    dt2 = tr.dt**2
    var_th = max((mean(res.r_theta**2) - dt2 * sigma_w**2) / 2.0, 0.0)
    along = dt2 * sigma_v**2 + mean(res.chord**2) * (var_th + dt2 * sigma_w**2 / 4.0)
    var_xy = max((mean(res.r_x**2 + res.r_y**2) - along) / 4.0, 0.0)
    return float(np.sqrt(var_xy)), float(np.sqrt(var_th))
