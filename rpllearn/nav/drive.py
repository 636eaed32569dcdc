"""Closed-loop execution of the control task ``navigate_with_orientation`` over many lanes.

:func:`run_navigation` drives every lane of a :class:`~rpllearn.sim.pioneer.PioneerSim`
from its start pose towards its goal pose. Each control cycle the programmed part of the
routine (:class:`~rpllearn.nav.bezier.BezierNavigator`) picks an intermediate target on the
lane's Bezier curve, and an *approach* routine for ``navigate_without_orientation`` -- learned
or programmed (:func:`~rpllearn.nav.pursuit.pure_pursuit`) -- turns the percept and the target
into a command. The *conditions* decide when a lane has succeeded or failed; finished lanes
stop, are frozen in place and are no longer recorded.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import SimError
from rpllearn.nav.bezier import BezierNavigator, BezierPath, bezier_paths
from rpllearn.sim.pioneer import Percept, PioneerSim, wrap_angle

__all__ = [
    "Approach",
    "Conditions",
    "NavResult",
    "NavTasks",
    "goal_conditions",
    "random_tasks",
    "run_navigation",
]

#: A routine for ``navigate_without_orientation``: ``(percept, target_x, target_y)`` ->
#: ``(c_trans, c_rot)`` in m/s and rad/s, every array of shape ``(n,)``.
Approach = Callable[
    [Percept, NDArray[np.float64], NDArray[np.float64]],
    tuple[NDArray[np.float64], NDArray[np.float64]],
]
#: ``(percept, t)`` -> ``(success, failure)`` bool masks of shape ``(n,)``; ``t`` is the time
#: since the lane's start in seconds.
Conditions = Callable[[Percept, NDArray[np.float64]], tuple[NDArray[np.bool_], NDArray[np.bool_]]]


@dataclass(frozen=True)
class NavTasks:
    """Navigation tasks, one per lane: ``start`` and ``goal`` poses, each ``(n, 3)`` x, y, theta."""

    start: NDArray[np.float64]  # (n, 3) m, m, rad
    goal: NDArray[np.float64]  # (n, 3) m, m, rad

    def __post_init__(self) -> None:
        """Check that start and goal are finite ``(n, 3)`` arrays of the same ``n``."""
        for name in ("start", "goal"):
            arr = getattr(self, name)
            if arr.ndim != 2 or arr.shape[1] != 3 or not np.isfinite(arr).all():
                raise ValueError(f"NavTasks.{name} must be finite with shape (n, 3)")
        if self.start.shape != self.goal.shape:
            raise ValueError(f"start {self.start.shape} and goal {self.goal.shape} differ")

    @property
    def n(self) -> int:
        """Number of tasks (lanes)."""
        return int(self.start.shape[0])

    def paths(self, *, handle: float = 0.4) -> BezierPath:
        """The heuristic Bezier curve of every task."""
        return bezier_paths(
            self.start[:, :2], self.start[:, 2], self.goal[:, :2], self.goal[:, 2], handle=handle
        )


def random_tasks(
    n: int,
    rng: np.random.Generator,
    field_x: tuple[float, float],
    field_y: tuple[float, float],
    *,
    margin: float = 1.0,
    min_distance: float = 1.5,
    max_distance: float = 5.0,
) -> NavTasks:
    """``n`` random navigation tasks, reproducible from ``rng``.

    Start positions are uniform in the field shrunk by ``margin`` on every side; the goal
    lies at a distance uniform in ``[min_distance, max_distance]`` in a uniform direction and
    is redrawn (for the offending lanes only) until it lies inside the shrunk field too.
    Start and goal headings are uniform in ``[-pi, pi)``.
    """
    x0, x1 = field_x[0] + margin, field_x[1] - margin
    y0, y1 = field_y[0] + margin, field_y[1] - margin
    if not (x0 < x1 and y0 < y1):
        raise ValueError(f"margin {margin} leaves no room in the field {field_x} x {field_y}")
    if not (0.0 <= min_distance <= max_distance):
        raise ValueError(
            f"need 0 <= min_distance <= max_distance, got {min_distance}, {max_distance}"
        )
    if min_distance > math.hypot(x1 - x0, y1 - y0):
        raise ValueError(f"min_distance {min_distance} does not fit into the field")
    start = np.empty((n, 3))
    start[:, 0] = rng.uniform(x0, x1, n)
    start[:, 1] = rng.uniform(y0, y1, n)
    start[:, 2] = rng.uniform(-math.pi, math.pi, n)
    goal = np.empty((n, 3))
    redo = np.ones(n, np.bool_)
    for _ in range(10_000):
        m = int(redo.sum())
        if m == 0:
            break
        dist = rng.uniform(min_distance, max_distance, m)
        bearing = rng.uniform(-math.pi, math.pi, m)
        goal[redo, 0] = start[redo, 0] + dist * np.cos(bearing)
        goal[redo, 1] = start[redo, 1] + dist * np.sin(bearing)
        gx, gy = goal[:, 0], goal[:, 1]
        redo = redo & ((gx < x0) | (gx > x1) | (gy < y0) | (gy > y1))
    else:
        raise ValueError("could not place goals inside the field; widen it or shorten tasks")
    goal[:, 2] = rng.uniform(-math.pi, math.pi, n)
    return NavTasks(start, goal)


def goal_conditions(
    tasks: NavTasks,
    *,
    tolerance: float = 0.15,
    field_x: tuple[float, float] | None = None,
    field_y: tuple[float, float] | None = None,
    timeout: float | None = None,
) -> Conditions:
    """The usual conditions: success once the perceived position is within ``tolerance``.

    A lane fails when it leaves the field rectangle (if given) or when ``t`` exceeds
    ``timeout`` seconds (if given). Orientation is not part of success: how well it is
    reached is the accuracy measured afterwards (paper fig. 8a).
    """
    gx = tasks.goal[:, 0].copy()
    gy = tasks.goal[:, 1].copy()

    def conditions(
        percept: Percept, t: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        success = np.hypot(percept.x - gx, percept.y - gy) <= tolerance
        failure = np.zeros_like(success)
        if field_x is not None:
            failure |= (percept.x < field_x[0]) | (percept.x > field_x[1])
        if field_y is not None:
            failure |= (percept.y < field_y[0]) | (percept.y > field_y[1])
        if timeout is not None:
            failure |= t > timeout
        return success, failure & ~success

    return conditions


@dataclass(frozen=True)
class NavResult:
    """Outcome and (optionally) recorded course of one batch of navigation tasks.

    Per lane, shape ``(n,)``: ``success``, ``failed`` (a failure condition held or the
    simulator failed the lane; lanes with neither ran out of steps), ``time`` to success in
    seconds (NaN otherwise), ``final_xy_error`` (m) and ``final_angle_error`` (abs wrapped,
    rad) of the true pose at the end (when the lane finished, else after the last step).

    Recorded course, shape ``(T, n)`` per control cycle, the true state when the command was
    given and the command itself, NaN after a lane finished: ``x, y, theta, v, omega,
    c_trans, c_rot``; ``targets`` ``(T, n, 2)`` the intermediate targets. With
    ``record=False`` these have ``T == 0``.
    """

    success: NDArray[np.bool_]
    failed: NDArray[np.bool_]
    time: NDArray[np.float64]
    final_xy_error: NDArray[np.float64]
    final_angle_error: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    v: NDArray[np.float64]
    omega: NDArray[np.float64]
    c_trans: NDArray[np.float64]
    c_rot: NDArray[np.float64]
    targets: NDArray[np.float64]
    paths: BezierPath
    tasks: NavTasks
    dt: float  # s, control cycle

    @property
    def n(self) -> int:
        """Number of tasks (lanes)."""
        return int(self.success.shape[0])


_TRACE = ("x", "y", "theta", "v", "omega", "c_trans", "c_rot")


def run_navigation(
    sim: PioneerSim,
    tasks: NavTasks,
    approach: Approach,
    conditions: Conditions,
    *,
    max_steps: int,
    use_bezier: bool = True,
    lookahead: float = 0.5,
    handle: float = 0.4,
    record: bool = True,
) -> NavResult:
    """Run ``navigate_with_orientation`` on every lane for at most ``max_steps`` cycles.

    All lanes are reset to their start poses. Each cycle: observe, pick the targets -- on
    the Bezier curve, or just the goal point when ``use_bezier`` is false -- evaluate
    ``conditions`` (lanes that succeed or fail stop, are put at rest where they are and are
    excluded from then on), call ``approach`` and step the simulator; unfinished lanes get
    one last check of the conditions after the final step. With the Bezier curve, success
    counts only once the navigator targets the goal itself (the last stretch of the curve).
    Finished lanes are commanded 0 and, having been put at rest, do not move. ``lookahead``
    (m) is the navigator's, ``handle`` that of :func:`~rpllearn.nav.bezier.bezier_paths`.
    Deterministic for a given simulator seed.
    """
    n = sim.n_lanes
    if tasks.n != n:
        raise SimError(f"{tasks.n} tasks for a simulator with {n} lanes")
    if max_steps < 0:
        raise ValueError(f"max_steps must be >= 0, got {max_steps}")
    sim.reset(np.ones(n, np.bool_), tasks.start[:, 0], tasks.start[:, 1], tasks.start[:, 2])
    paths = tasks.paths(handle=handle)
    navigator = BezierNavigator(paths, lookahead=lookahead) if use_bezier else None
    goal_x = tasks.goal[:, 0].copy()
    goal_y = tasks.goal[:, 1].copy()

    steps_alloc = max_steps if record else 0
    trace = {name: np.full((steps_alloc, n), np.nan) for name in _TRACE}
    targets = np.full((steps_alloc, n, 2), np.nan)

    active = np.ones(n, np.bool_)
    success = np.zeros(n, np.bool_)
    failed = np.zeros(n, np.bool_)
    time = np.full(n, np.nan)
    zeros = np.zeros(n)
    steps_done = 0
    for step in range(max_steps + 1):
        percept = sim.observe()
        if navigator is not None:
            tx, ty = navigator.step(percept.x, percept.y, percept.theta, active)
        else:
            tx, ty = goal_x, goal_y
        ok, bad = conditions(percept, sim.t.copy())
        ok = np.asarray(ok, np.bool_) & active & ~sim.failed
        if navigator is not None:
            # The routine completes only at the end of its curve: a curve bending round to
            # arrive with the goal heading may pass the goal position earlier on its way.
            ok &= navigator.final
        bad = (np.asarray(bad, np.bool_) | sim.failed) & active & ~ok
        done = ok | bad
        if done.any():
            success |= ok
            failed |= bad
            time[ok] = sim.t[ok]
            # Freeze finished robots where they are (at rest), so that the final pose is the
            # pose at finishing; lanes the simulator failed are frozen by it already.
            freeze = done & ~sim.failed
            sim.teleport(freeze, sim.x, sim.y, sim.theta)
            active &= ~done
        if step == max_steps or not active.any():
            break
        c_trans, c_rot = approach(percept, tx, ty)
        c_trans = np.where(active, np.asarray(c_trans, np.float64), zeros)
        c_rot = np.where(active, np.asarray(c_rot, np.float64), zeros)
        if record:
            row = {
                "x": sim.x,
                "y": sim.y,
                "theta": sim.theta,
                "v": sim.v,
                "omega": sim.omega,
                "c_trans": c_trans,
                "c_rot": c_rot,
            }
            for name in _TRACE:
                np.copyto(trace[name][step], row[name], where=active)
            targets[step, active, 0] = tx[active]
            targets[step, active, 1] = ty[active]
        sim.step(c_trans, c_rot)
        steps_done = step + 1

    angle = sim.theta - tasks.goal[:, 2]
    wrap_angle(angle)
    t_rec = steps_done if record else 0
    return NavResult(
        success=success,
        failed=failed,
        time=time,
        final_xy_error=np.hypot(sim.x - goal_x, sim.y - goal_y),
        final_angle_error=np.abs(angle),
        x=trace["x"][:t_rec].copy(),
        y=trace["y"][:t_rec].copy(),
        theta=trace["theta"][:t_rec].copy(),
        v=trace["v"][:t_rec].copy(),
        omega=trace["omega"][:t_rec].copy(),
        c_trans=trace["c_trans"][:t_rec].copy(),
        c_rot=trace["c_rot"][:t_rec].copy(),
        targets=targets[:t_rec].copy(),
        paths=paths,
        tasks=tasks,
        dt=sim.params.control_cycle,
    )
