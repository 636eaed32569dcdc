"""The programmed routine `bezier`: a Bezier curve to the goal pose (paper sec. 3.1, fig. 3).

The programmed part of the paper's `navigate_with_orientation` lays a cubic Bezier curve from
the start pose to the goal pose, with heuristic control points that make the curve leave the
start along the start heading and arrive along the goal heading. Each control cycle it
selects an intermediate target point on the curve that is "visible and moderately close"
(:class:`BezierNavigator`), which a routine of the subtask (`navigate_without_orientation`,
learned or programmed) drives towards.

To arrive *along the goal heading*, the curve goes on past the goal in a straight line along
that heading (`beyond`), so that the last targets lie ahead of the goal on its heading rather
than on the goal point itself (which a routine would approach along whatever direction it
came from); the lookahead shrinks towards the goal, so the robot keeps close to the curve's
end; and the speed is limited near the goal so that the robot can stop there.

Everything is vectorized over lanes: a :class:`BezierPath` holds one curve per lane, as
control-point arrays of shape ``(n, 2)``; positions and headings are SI (m, rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.angles import wrap_angle
from rpllearn.control.base import Commands, Roles, Routine

__all__ = [
    "BezierNavigator",
    "BezierPath",
    "BezierRoutine",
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
    handle: float,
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

    Per lane it keeps a dense sampling of its curve (``n_samples`` points from the start to
    the goal, then the straight continuation past the goal along the goal heading, ``beyond``
    metres) and a progress index into it, which only ever moves forward: the progress is the
    sample nearest the robot among those ahead of the current progress (within a short
    arc-length window, so that a later part of the curve passing near the robot does not
    make it skip ahead).

    The target is the first sample at least the lookahead further along the curve than the
    progress that is visible, i.e. whose bearing from the robot's heading is within
    ``max_bearing``. The lookahead is ``lookahead`` far from the goal and shrinks to
    ``min_lookahead`` at it (it is the remaining length to the goal plus ``min_lookahead``,
    at most ``lookahead``). The distance is measured along the curve, so that the target
    runs round a tight bend instead of jumping across it. If no such sample is visible the
    target is the sample at the lookahead, whatever its bearing (the approach routine turns
    towards it). :attr:`final` marks lanes whose progress has reached the goal.
    """

    def __init__(
        self,
        n_lanes: int,
        *,
        lookahead: float,
        min_lookahead: float,
        beyond: float,
        max_bearing: float = math.radians(100.0),
        n_samples: int = 200,
        spacing: float = 0.025,
    ) -> None:
        """Prepare `n_lanes` lanes; :meth:`lay` gives them their curves."""
        for name, value in (("lookahead", lookahead), ("min_lookahead", min_lookahead)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        if not (math.isfinite(beyond) and beyond >= 0.0):
            raise ValueError(f"beyond must be finite and >= 0, got {beyond!r}")
        if not (0.0 < max_bearing <= math.pi):
            raise ValueError(f"max_bearing must be in (0, pi], got {max_bearing!r}")
        self.lookahead = float(lookahead)
        self.min_lookahead = min(float(min_lookahead), self.lookahead)
        self.beyond = float(beyond)
        self.max_bearing = float(max_bearing)
        self.n_samples = int(n_samples)
        n_beyond = math.ceil(self.beyond / spacing) if self.beyond > 0.0 else 0
        self._u: NDArray[np.float64] = np.linspace(0.0, 1.0, n_samples)  # (k,)
        self._d: NDArray[np.float64] = np.linspace(0.0, self.beyond, n_beyond + 1)[1:]  # (b,) m
        k = n_samples + n_beyond
        self._pts: NDArray[np.float64] = np.zeros((n_lanes, k, 2))  # (n, k, 2) m
        self._s: NDArray[np.float64] = np.zeros((n_lanes, k))  # (n, k) arc length from start
        # Progress may move at most this far along the curve per cycle; a robot drives about
        # 0.1 m per cycle, so this only guards against jumping across a bend to a later part
        # of the curve that happens to pass near the robot.
        self._window = self.lookahead
        self._j: NDArray[np.intp] = np.arange(k)[None, :]  # (1, k)
        self.goal_index = n_samples - 1
        self.index: NDArray[np.intp] = np.zeros(n_lanes, np.intp)  # (n,) progress
        #: (n,) True where the progress has reached the goal (the end of the Bezier curve).
        self.final: NDArray[np.bool_] = np.zeros(n_lanes, np.bool_)

    @property
    def samples(self) -> NDArray[np.float64]:
        """The dense sampling searched for targets, shape ``(n, n_samples + beyond, 2)``."""
        return self._pts

    @property
    def progress(self) -> NDArray[np.float64]:
        """Arc length of every lane's progress from its start, shape ``(n,)``; never decreases."""
        rows = np.arange(self._s.shape[0])
        out: NDArray[np.float64] = self._s[rows, self.index]
        return out

    @property
    def arc_length(self) -> NDArray[np.float64]:
        """Length of every Bezier curve in metres (of its dense sampling), shape ``(n,)``."""
        out: NDArray[np.float64] = self._s[:, self.goal_index].copy()
        return out

    def lay(self, mask: NDArray[np.bool_], path: BezierPath, goal_theta: ArrayLike) -> None:
        """Give the masked lanes new curves (`path` and `goal_theta` hold one per masked lane)
        and put their progress at the start."""
        m = int(mask.sum())
        if path.n_lanes != m:
            raise ValueError(f"{path.n_lanes} curves for {m} masked lanes")
        curve = sample(path, self.n_samples)  # (m, k, 2)
        th = np.broadcast_to(np.asarray(goal_theta, np.float64), (m,))
        heading = np.stack([np.cos(th), np.sin(th)], axis=1)  # (m, 2)
        past = path.p3[:, None, :] + self._d[None, :, None] * heading[:, None, :]  # (m, b, 2)
        pts = np.concatenate([curve, past], axis=1)
        seg = np.hypot(*np.moveaxis(np.diff(pts, axis=1), 2, 0))  # (m, k-1)
        self._pts[mask] = pts
        self._s[mask] = np.concatenate([np.zeros((m, 1)), np.cumsum(seg, axis=1)], axis=1)
        self.index[mask] = 0
        self.final[mask] = False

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
        n = self._pts.shape[0]
        px = np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))
        py = np.broadcast_to(np.asarray(y, dtype=np.float64), (n,))
        pth = np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,))
        pts, s, j = self._pts, self._s, self._j
        dx = pts[:, :, 0] - px[:, None]  # (n, k)
        dy = pts[:, :, 1] - py[:, None]
        d = np.hypot(dx, dy)  # (n, k) distance robot -> sample
        rows = np.arange(n)

        # 1. Progress: nearest sample ahead, within the arc-length window.
        s_prog = s[rows, self.index]  # (n,)
        window = (j >= self.index[:, None]) & (s <= (s_prog + self._window)[:, None])
        # Of equally near samples the furthest along (a curve of length 0 is all one point).
        k = pts.shape[1]
        nearest = k - 1 - np.argmin(np.where(window, d, np.inf)[:, ::-1], axis=1)
        new_index = np.maximum(self.index, nearest)
        if active is not None:
            new_index = np.where(active, new_index, self.index)
        self.index = new_index.astype(np.intp)
        self.final = self.index >= self.goal_index

        # 2. Target: first visible sample at least the lookahead further along the curve,
        #    the lookahead shrinking towards the goal.
        idx = self.index
        s_prog = s[rows, idx]  # (n,)
        to_goal = np.maximum(s[:, self.goal_index] - s_prog, 0.0)
        ahead = np.clip(to_goal + self.min_lookahead, self.min_lookahead, self.lookahead)
        far = s >= (s_prog + ahead)[:, None]  # (n, k), True from some index on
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
        # Past the end of the sampling there is nothing further: its last point.
        choice = np.where(far.any(axis=1), choice, pts.shape[1] - 1)
        target = pts[rows, choice]  # (n, 2)
        return target[:, 0].copy(), target[:, 1].copy()


class BezierRoutine:
    """The programmed routine `bezier`: each cycle a target on the lane's curve, driven to by
    a routine of the subtask; done once the progress has reached the goal."""

    def __init__(
        self,
        n: int,
        roles: Roles,
        goal_of: Callable[[Any, str], NDArray[np.float64]],
        params: Mapping[str, float],
        subroutine: Routine,
        subgoal: Callable[[NDArray[np.float64], NDArray[np.float64]], Any],
    ) -> None:
        """`goal_of(g, role)` reads the task's goal by role; `subgoal(x, y)` makes the
        subtask's goal from a target point."""
        self.roles = roles
        self.goal_of = goal_of
        self.handle = params["handle"]
        self.arrive_decel = params["arrive_decel"]
        self.nav = BezierNavigator(
            n,
            lookahead=params["lookahead"],
            min_lookahead=params["min_lookahead"],
            beyond=params["beyond"],
        )
        self.sub = subroutine
        self.subgoal = subgoal
        self._v = roles.commands.get("cmd_v")
        self._w = roles.commands.get("cmd_omega")

    def _pose(self, s: Any) -> tuple[NDArray[np.float64], ...]:
        return tuple(self.roles.get(s, r) for r in ("x", "y", "theta"))

    def start(self, mask: NDArray[np.bool_], s: Any, g: Any, t: NDArray[np.float64]) -> None:
        x, y, th = self._pose(s)
        gx, gy, gth = (self.goal_of(g, r) for r in ("x", "y", "theta"))
        path = bezier_paths(
            np.stack([x[mask], y[mask]], axis=1),
            th[mask],
            np.stack([gx[mask], gy[mask]], axis=1),
            gth[mask],
            handle=self.handle,
        )
        self.nav.lay(mask, path, gth[mask])
        self.sub.start(mask, s, self.subgoal(gx, gy), t)

    def step(self, s: Any, g: Any, t: NDArray[np.float64]) -> Commands:
        x, y, th = self._pose(s)
        tx, ty = self.nav.step(x, y, th)
        commands = self.sub.step(s, self.subgoal(tx, ty), t)
        if self.arrive_decel > 0.0 and self._v in commands:
            # Near the goal the robot must be able to stop: v <= sqrt(2 a d). Translation and
            # rotation are scaled together, so the curve keeps its radius.
            d = np.hypot(self.goal_of(g, "x") - x, self.goal_of(g, "y") - y)
            cap = np.sqrt(2.0 * self.arrive_decel * d)
            v = np.asarray(commands[self._v], np.float64)
            scale = np.where(np.abs(v) > cap, cap / np.maximum(np.abs(v), 1e-12), 1.0)
            commands = dict(commands)
            commands[self._v] = v * scale
            if self._w in commands:
                commands[self._w] = np.asarray(commands[self._w], np.float64) * scale
        return commands

    def finished(self, s: Any, g: Any, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        return self.nav.final.copy()

    def curves(self) -> NDArray[np.float64] | None:
        return self.nav.samples[:, : self.nav.n_samples]
