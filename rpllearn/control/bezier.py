"""Bezier curves for the control task ``navigate_with_orientation`` (paper sec. 3.1, fig. 3).

The programmed part of the navigation routine lays a cubic Bezier curve from the start pose
to the goal pose, with heuristic control points that make the curve leave the start along
the start heading and arrive along the goal heading. Each control cycle it then selects an
intermediate target point on the curve that is "visible and moderately close"
(:class:`BezierNavigator`), which the routine for ``navigate_without_orientation`` drives
towards.

Everything is vectorized over lanes: a :class:`BezierPath` holds one curve per lane, as
control-point arrays of shape ``(n, 2)``; positions and headings are SI (m, rad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.sim.pioneer import wrap_angle

__all__ = [
    "BezierNavigator",
    "BezierPath",
    "bezier_paths",
    "point",
    "sample",
    "tangent",
]


@dataclass(frozen=True)
class BezierPath:
    """One cubic Bezier curve per lane: control points ``p0 .. p3``, each of shape ``(n, 2)``.

    ``p0`` is the start position, ``p3`` the goal position; ``p1`` and ``p2`` are the
    heuristic handles along the start and goal headings.
    """

    p0: NDArray[np.float64]  # (n, 2) m
    p1: NDArray[np.float64]  # (n, 2) m
    p2: NDArray[np.float64]  # (n, 2) m
    p3: NDArray[np.float64]  # (n, 2) m

    @property
    def n_lanes(self) -> int:
        """Number of curves (lanes)."""
        return int(self.p0.shape[0])


def _xy(a: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got {arr.shape}")
    return arr


def bezier_paths(
    start_xy: ArrayLike,
    start_theta: ArrayLike,
    goal_xy: ArrayLike,
    goal_theta: ArrayLike,
    *,
    handle: float = 0.4,
) -> BezierPath:
    """The heuristic cubic Bezier curve from each start pose to its goal pose.

    ``p1 = p0 + handle * dist * (cos theta_s, sin theta_s)`` and
    ``p2 = p3 - handle * dist * (cos theta_g, sin theta_g)`` with ``dist = |p3 - p0|``:
    the handles scale with the distance so that the curve's shape does not depend on the
    size of the task, and ``handle`` < 0.5 keeps it from looping for goals behind the start.
    """
    p0 = _xy(start_xy, "start_xy").copy()
    p3 = _xy(goal_xy, "goal_xy").copy()
    n = p0.shape[0]
    if p3.shape[0] != n:
        raise ValueError(f"start_xy has {n} lanes but goal_xy has {p3.shape[0]}")
    ts = np.broadcast_to(np.asarray(start_theta, dtype=np.float64), (n,))
    tg = np.broadcast_to(np.asarray(goal_theta, dtype=np.float64), (n,))
    dist = np.hypot(p3[:, 0] - p0[:, 0], p3[:, 1] - p0[:, 1])  # (n,)
    arm = handle * dist  # (n,)
    p1 = p0 + arm[:, None] * np.stack([np.cos(ts), np.sin(ts)], axis=1)
    p2 = p3 - arm[:, None] * np.stack([np.cos(tg), np.sin(tg)], axis=1)
    return BezierPath(p0, p1, p2, p3)


def _params(path: BezierPath, u: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(u, dtype=np.float64)
    n = path.n_lanes
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim not in (1, 2) or arr.shape[0] != n:
        raise ValueError(f"u must have shape ({n},) or ({n}, k), got {arr.shape}")
    return arr


def _lift(p: NDArray[np.float64], ndim: int) -> NDArray[np.float64]:
    # (n, 2) -> (n, 1, 2) when u is (n, k), so control points broadcast over samples.
    return p if ndim == 1 else p[:, None, :]


def point(path: BezierPath, u: ArrayLike) -> NDArray[np.float64]:
    """Positions on the curves at parameters ``u`` in [0, 1].

    ``u`` of shape ``(n,)`` gives ``(n, 2)``; ``u`` of shape ``(n, k)`` gives ``(n, k, 2)``.
    """
    uu = _params(path, u)
    w = uu[..., None]
    a = 1.0 - w
    p0, p1, p2, p3 = (_lift(p, uu.ndim) for p in (path.p0, path.p1, path.p2, path.p3))
    out: NDArray[np.float64] = (
        a * a * a * p0 + 3.0 * a * a * w * p1 + 3.0 * a * w * w * p2 + w * w * w * p3
    )
    return out


def tangent(path: BezierPath, u: ArrayLike) -> NDArray[np.float64]:
    """Derivatives ``dB/du`` of the curves at ``u``; shapes as in :func:`point`."""
    uu = _params(path, u)
    w = uu[..., None]
    a = 1.0 - w
    p0, p1, p2, p3 = (_lift(p, uu.ndim) for p in (path.p0, path.p1, path.p2, path.p3))
    out: NDArray[np.float64] = (
        3.0 * a * a * (p1 - p0) + 6.0 * a * w * (p2 - p1) + 3.0 * w * w * (p3 - p2)
    )
    return out


def sample(path: BezierPath, k: int) -> NDArray[np.float64]:
    """``k`` points per curve at equally spaced parameters, shape ``(n, k, 2)``.

    Used for plotting (the little triangles of the paper's figures 3 and 7) and as the
    dense sampling :class:`BezierNavigator` searches.
    """
    if k < 2:
        raise ValueError(f"k must be >= 2, got {k}")
    u = np.broadcast_to(np.linspace(0.0, 1.0, k), (path.n_lanes, k))
    return point(path, u)


class BezierNavigator:
    """Picks each control cycle a visible, moderately close target point on every curve.

    Per lane it keeps a progress index into a dense sampling of the curve (``n_samples``
    points), which only ever moves forward: the progress is the sample nearest the robot
    among those ahead of the current progress (within a short arc-length window, so that a
    later part of the curve passing near the robot does not make it skip ahead).

    The target is the first sample at least ``lookahead`` further along the curve than the
    progress that is visible, i.e. whose bearing from the robot's heading is within
    ``max_bearing``: about the lookahead away for a robot on the curve, and
    ``hypot(lookahead, offset)`` for one beside it, which is led back to the curve at an
    angle. The distance is measured along the curve so that the target runs round a tight
    bend instead of jumping across it. If no such sample is visible the target is the sample
    at the lookahead, whatever its bearing (the approach routine turns towards it); once the
    rest of the curve is shorter than the lookahead the target is the goal point itself and
    :attr:`final` is set.
    """

    def __init__(
        self,
        path: BezierPath,
        *,
        lookahead: float = 0.5,
        max_bearing: float = math.radians(100.0),
        n_samples: int = 200,
    ) -> None:
        """Sample ``path`` densely and put every lane's progress at the start of its curve."""
        if not (math.isfinite(lookahead) and lookahead > 0.0):
            raise ValueError(f"lookahead must be finite and > 0, got {lookahead!r}")
        if not (0.0 < max_bearing <= math.pi):
            raise ValueError(f"max_bearing must be in (0, pi], got {max_bearing!r}")
        self.path = path
        self.lookahead = float(lookahead)
        self.max_bearing = float(max_bearing)
        self._u: NDArray[np.float64] = np.linspace(0.0, 1.0, n_samples)  # (k,)
        self._pts = sample(path, n_samples)  # (n, k, 2) m
        seg = np.hypot(*np.moveaxis(np.diff(self._pts, axis=1), 2, 0))  # (n, k-1) m
        self._s: NDArray[np.float64] = np.concatenate(  # (n, k) arc length from the start
            [np.zeros((path.n_lanes, 1)), np.cumsum(seg, axis=1)], axis=1
        )
        # Progress may move at most this far along the curve per cycle; a robot drives about
        # 0.1 m per cycle, so this only guards against jumping across a bend to a later part
        # of the curve that happens to pass near the robot.
        self._window = self.lookahead
        self._j: NDArray[np.intp] = np.arange(n_samples)[None, :]  # (1, k)
        self.index: NDArray[np.intp] = np.zeros(path.n_lanes, np.intp)  # (n,) progress
        #: (n,) True where the last :meth:`step` targeted the goal point itself, i.e. the
        #: lane is on the last stretch of its curve.
        self.final: NDArray[np.bool_] = np.zeros(path.n_lanes, np.bool_)

    @property
    def samples(self) -> NDArray[np.float64]:
        """The dense sampling searched for targets, shape ``(n, n_samples, 2)``."""
        return self._pts

    @property
    def progress(self) -> NDArray[np.float64]:
        """Curve parameter ``u`` of every lane's progress, shape ``(n,)``; never decreases."""
        out: NDArray[np.float64] = self._u[self.index]
        return out

    @property
    def arc_length(self) -> NDArray[np.float64]:
        """Length of every curve in metres (of its dense sampling), shape ``(n,)``."""
        out: NDArray[np.float64] = self._s[:, -1].copy()
        return out

    def reset(self, mask: NDArray[np.bool_] | None = None) -> None:
        """Put the progress of the masked lanes (all if ``None``) back at the curve start."""
        if mask is None:
            self.index[:] = 0
        else:
            self.index[mask] = 0
        self.final[:] = False if mask is None else self.final & ~mask

    def step(
        self,
        x: ArrayLike,
        y: ArrayLike,
        theta: ArrayLike,
        active: NDArray[np.bool_] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Advance the progress and return the target ``(target_x, target_y)``, each ``(n,)``.

        ``x, y, theta`` is the (perceived) robot pose of every lane. Only lanes in
        ``active`` (all if ``None``) advance their progress; a target is returned for all.
        """
        n = self.path.n_lanes
        px = np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))
        py = np.broadcast_to(np.asarray(y, dtype=np.float64), (n,))
        pth = np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,))
        pts, s, j = self._pts, self._s, self._j
        k = pts.shape[1]
        dx = pts[:, :, 0] - px[:, None]  # (n, k)
        dy = pts[:, :, 1] - py[:, None]
        d = np.hypot(dx, dy)  # (n, k) distance robot -> sample
        rows = np.arange(n)

        # 1. Progress: nearest sample ahead, within the arc-length window.
        s_prog = s[rows, self.index]  # (n,)
        window = (j >= self.index[:, None]) & (s <= (s_prog + self._window)[:, None])
        nearest = np.argmin(np.where(window, d, np.inf), axis=1)
        new_index = np.maximum(self.index, nearest)
        if active is not None:
            new_index = np.where(active, new_index, self.index)
        self.index = new_index.astype(np.intp)

        # 2. Target: first visible sample at least the lookahead further along the curve.
        #    Measured along the curve rather than from the robot, so that the target runs
        #    round a tight bend at the end (which arrives with the goal heading) instead of
        #    jumping across it; for a robot on the curve it is about `lookahead` away, for
        #    one beside it about hypot(lookahead, offset).
        idx = self.index
        s_prog = s[rows, idx]  # (n,)
        far = s >= (s_prog + self.lookahead)[:, None]  # (n, k), True from some index on
        bearing = np.arctan2(dy, dx) - pth[:, None]  # (n, k)
        wrap_angle(bearing)
        candidates = far & (np.abs(bearing) <= self.max_bearing)
        first_visible = np.argmax(candidates, axis=1)  # first True (0 if none, masked below)
        # Nothing visible (e.g. a hairpin right behind the robot): the point at the
        # lookahead, towards which the approach routine first turns. Not the nearest point
        # ahead outright: that is the point the robot stands on, and a target at distance 0
        # has no bearing to turn to.
        first_far = np.argmax(far, axis=1)
        choice = np.where(candidates.any(axis=1), first_visible, first_far)
        to_goal = np.logical_not(far.any(axis=1))  # rest of the curve < lookahead
        choice = np.where(to_goal, k - 1, choice)
        self.final = to_goal
        target = pts[rows, choice]  # (n, 2)
        return target[:, 0].copy(), target[:, 1].copy()
