"""Tests of the heuristic Bezier curves and the target selection of the `bezier` routine."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from rpllearn.control.bezier import (
    BezierNavigator,
    BezierPath,
    bezier_paths,
    point,
    sample,
    tangent,
)

Arr = NDArray[np.float64]
HANDLE = 0.4


def _paths(n: int = 16, seed: int = 0) -> tuple[BezierPath, Arr, Arr, Arr, Arr]:
    rng = np.random.default_rng(seed)
    start = rng.uniform(-4.0, 4.0, (n, 2))
    goal = rng.uniform(-4.0, 4.0, (n, 2))
    ts = rng.uniform(-math.pi, math.pi, n)
    tg = rng.uniform(-math.pi, math.pi, n)
    return bezier_paths(start, ts, goal, tg, handle=HANDLE), start, ts, goal, tg


def _navigator(
    path: BezierPath,
    goal_theta: Arr,
    *,
    lookahead: float = 0.5,
    min_lookahead: float = 0.2,
    beyond: float = 0.6,
    **kw: float,
) -> BezierNavigator:
    nav = BezierNavigator(
        path.n_lanes, lookahead=lookahead, min_lookahead=min_lookahead, beyond=beyond, **kw
    )
    nav.lay(np.ones(path.n_lanes, bool), path, goal_theta)
    return nav


def _line(x0: float, y0: float, x1: float, y1: float, theta: float) -> BezierPath:
    """A single curve from (x0, y0) to (x1, y1), leaving and arriving with heading theta."""
    return bezier_paths(
        np.array([[x0, y0]]), np.array([theta]), np.array([[x1, y1]]), np.array([theta]),
        handle=HANDLE,
    )  # fmt: skip


def _arc(nav: BezierNavigator) -> Arr:
    """Arc length from the start of every sample of the navigator's dense sampling, (n, k)."""
    seg = np.linalg.norm(np.diff(nav.samples, axis=1), axis=2)
    return np.concatenate([np.zeros((seg.shape[0], 1)), np.cumsum(seg, axis=1)], axis=1)


def _along(nav: BezierNavigator, tx: Arr, ty: Arr) -> Arr:
    """Arc length (from the start) of every lane's target, which is one of its samples."""
    d = np.hypot(nav.samples[:, :, 0] - tx[:, None], nav.samples[:, :, 1] - ty[:, None])
    idx = np.argmin(d, axis=1)
    assert np.allclose(d[np.arange(d.shape[0]), idx], 0.0)  # the target is a sample
    return _arc(nav)[np.arange(d.shape[0]), idx]


# -- the curves -----------------------------------------------------------------------------


def test_endpoints_are_start_and_goal() -> None:
    path, start, _, goal, _ = _paths()
    n = start.shape[0]
    np.testing.assert_allclose(point(path, np.zeros(n)), start, atol=1e-12)
    np.testing.assert_allclose(point(path, np.ones(n)), goal, atol=1e-12)


def test_end_tangents_follow_start_and_goal_headings() -> None:
    path, start, ts, _, tg = _paths()
    n = start.shape[0]
    for u, heading in ((np.zeros(n), ts), (np.ones(n), tg)):
        d = tangent(path, u)
        unit = d / np.linalg.norm(d, axis=1, keepdims=True)
        np.testing.assert_allclose(unit[:, 0], np.cos(heading), atol=1e-9)
        np.testing.assert_allclose(unit[:, 1], np.sin(heading), atol=1e-9)


def test_handles_scale_with_distance() -> None:
    path = bezier_paths(
        np.array([[0.0, 0.0]]),
        np.array([0.0]),
        np.array([[2.0, 0.0]]),
        np.array([math.pi / 2]),
        handle=0.4,
    )
    np.testing.assert_allclose(path.p1, [[0.8, 0.0]])
    np.testing.assert_allclose(path.p2, [[2.0, -0.8]], atol=1e-12)
    wide = bezier_paths(
        np.array([[0.0, 0.0]]),
        np.array([0.0]),
        np.array([[2.0, 0.0]]),
        np.array([math.pi / 2]),
        handle=0.25,
    )
    np.testing.assert_allclose(wide.p1, [[0.5, 0.0]])


def test_handle_is_required() -> None:
    with pytest.raises(TypeError):
        bezier_paths(np.zeros((1, 2)), np.zeros(1), np.ones((1, 2)), np.zeros(1))  # type: ignore[call-arg]


def test_point_and_sample_shapes_agree() -> None:
    path, *_ = _paths(5)
    pts = sample(path, 7)
    assert pts.shape == (5, 7, 2)
    u = np.broadcast_to(np.linspace(0.0, 1.0, 7), (5, 7))
    np.testing.assert_allclose(point(path, u), pts)
    assert tangent(path, u).shape == (5, 7, 2)
    np.testing.assert_allclose(point(path, u[:, 3]), pts[:, 3])


def test_tangent_is_derivative_of_point() -> None:
    path, *_ = _paths(4)
    u = np.full(4, 0.37)
    h = 1e-6
    numeric = (point(path, u + h) - point(path, u - h)) / (2 * h)
    np.testing.assert_allclose(tangent(path, u), numeric, rtol=1e-5, atol=1e-6)


# -- the navigator --------------------------------------------------------------------------


def test_navigator_rejects_bad_parameters() -> None:
    ok = {"lookahead": 0.5, "min_lookahead": 0.2, "beyond": 0.5}
    for name, bad in (
        ("lookahead", 0.0),
        ("lookahead", math.inf),
        ("min_lookahead", -0.1),
        ("beyond", -0.1),
        ("beyond", math.nan),
        ("max_bearing", 0.0),
        ("max_bearing", 4.0),
    ):
        with pytest.raises(ValueError, match=name):
            BezierNavigator(2, **{**ok, name: bad})
    # A minimum lookahead above the lookahead is the lookahead.
    assert BezierNavigator(1, lookahead=0.5, min_lookahead=0.9, beyond=0.0).min_lookahead == 0.5


@pytest.mark.parametrize(("beyond", "spacing"), [(0.6, 0.025), (1.0, 0.1), (0.01, 0.025)])
def test_sampling_past_the_goal_lies_on_the_goal_heading_and_is_beyond_long(
    beyond: float, spacing: float
) -> None:
    path, _, _, goal, tg = _paths(8, seed=5)
    nav = _navigator(path, tg, beyond=beyond, spacing=spacing, n_samples=150)
    k = nav.samples.shape[1]
    assert k == 150 + math.ceil(beyond / spacing)
    np.testing.assert_allclose(nav.samples[:, :150], sample(path, 150))
    assert nav.goal_index == 149
    np.testing.assert_allclose(nav.samples[:, nav.goal_index], goal, atol=1e-12)
    past = nav.samples[:, 150:] - goal[:, None, :]  # (n, b, 2)
    heading = np.stack([np.cos(tg), np.sin(tg)], axis=1)[:, None, :]
    along = (past * heading).sum(axis=2)  # distance ahead of the goal along its heading
    across = past[:, :, 0] * heading[:, :, 1] - past[:, :, 1] * heading[:, :, 0]
    np.testing.assert_allclose(across, 0.0, atol=1e-9)
    assert (along > 0.0).all()
    assert (np.diff(along, axis=1) > 0.0).all()
    assert (np.diff(along, axis=1) <= spacing + 1e-12).all()
    np.testing.assert_allclose(along[:, -1], beyond, atol=1e-12)
    # The arc length past the goal is the straight distance.
    arc = _arc(nav)
    np.testing.assert_allclose(arc[:, 150:] - arc[:, 149:150], along, atol=1e-9)
    np.testing.assert_allclose(nav.arc_length, arc[:, nav.goal_index])


def test_beyond_zero_last_target_is_the_goal_point() -> None:
    path, _, _, goal, tg = _paths(6, seed=2)
    nav = _navigator(path, tg, beyond=0.0, n_samples=200)
    assert nav.samples.shape == (6, 200, 2)
    n = path.n_lanes
    for u in np.linspace(0.0, 1.0, 200):
        xy = point(path, np.full(n, u))
        d = tangent(path, np.full(n, u))
        tx, ty = nav.step(xy[:, 0], xy[:, 1], np.arctan2(d[:, 1], d[:, 0]))
    assert nav.final.all()
    np.testing.assert_array_equal(np.stack([tx, ty], axis=1), goal)
    # Just before the goal the target is the goal point too: nothing lies further.
    nav2 = _navigator(path, tg, beyond=0.0, n_samples=200)
    for u in np.linspace(0.0, 0.97, 150):
        xy = point(path, np.full(n, u))
        d = tangent(path, np.full(n, u))
        tx, ty = nav2.step(xy[:, 0], xy[:, 1], np.arctan2(d[:, 1], d[:, 0]))
    remaining = nav2.arc_length - nav2.progress
    close = remaining < nav2.min_lookahead
    assert close.any()
    np.testing.assert_array_equal(np.stack([tx, ty], axis=1)[close], goal[close])


def test_navigator_on_curve_progress_monotone_target_at_lookahead_final_goal() -> None:
    path, start, _, goal, tg = _paths(16, seed=3)
    n = start.shape[0]
    look, min_look, beyond = 0.5, 0.2, 0.6
    nav = _navigator(path, tg, lookahead=look, min_lookahead=min_look, beyond=beyond)
    # A robot that moves exactly along the curve, heading along its tangent, and then on
    # past the goal along the goal heading.
    heading = np.stack([np.cos(tg), np.sin(tg)], axis=1)
    poses: list[tuple[Arr, Arr, float]] = []
    for u in np.linspace(0.0, 1.0, 120):
        uu = np.full(n, u)
        d = tangent(path, uu)
        poses.append((point(path, uu), np.arctan2(d[:, 1], d[:, 0]), u))
    for e in np.linspace(0.02, 0.2, 6):
        poses.append((goal + e * heading, tg, 1.0 + e))
    last_progress = nav.progress.copy()
    near_ahead: list[bool] = []
    for xy, theta, u in poses:
        tx, ty = nav.step(xy[:, 0], xy[:, 1], theta)
        progress = nav.progress
        assert (progress >= last_progress).all()
        last_progress = progress.copy()
        # final: exactly where the progress has reached the goal; never while far before it.
        np.testing.assert_array_equal(nav.final, nav.index >= nav.goal_index)
        np.testing.assert_array_equal(nav.final, progress >= nav.arc_length)
        if u <= 0.99:
            assert not nav.final.any()
        if u >= 1.0:
            assert nav.final.all()
        # Along the curve the target is the (shrinking) lookahead further than the progress,
        # never less; more only where that point is not visible (a tight bend).
        expected = np.clip(nav.arc_length - progress + min_look, min_look, look)
        along = _along(nav, tx, ty) - progress
        assert (along >= expected - 1e-9).all()
        near_ahead.extend(along - expected < 0.1)
        # Moderately close: in the straight line no further than along the curve (from the
        # progress sample, which may lie a sample spacing from the robot).
        dist = np.hypot(tx - xy[:, 0], ty - xy[:, 1])
        assert (dist <= along + 0.1).all()
    assert np.mean(near_ahead) > 0.9
    assert nav.final.all()
    # Once final, the target lies ahead of the goal on the goal heading line.
    off = np.stack([tx, ty], axis=1) - goal
    np.testing.assert_allclose(off[:, 0] * heading[:, 1] - off[:, 1] * heading[:, 0], 0, atol=1e-9)
    assert ((off * heading).sum(axis=1) > min_look).all()


def test_lookahead_shrinks_near_the_goal() -> None:
    path = _line(0.0, 0.0, 3.0, 1.0, 0.0)
    look, min_look = 0.8, 0.3
    nav = _navigator(path, np.zeros(1), lookahead=look, min_lookahead=min_look, beyond=1.0)
    arc = _arc(nav)[0]
    gi = nav.goal_index
    targets: dict[int, float] = {}
    # Walk the robot along the samples of the curve, heading along the curve.
    for i in range(0, gi, 3):
        p, q = nav.samples[0, i], nav.samples[0, i + 1]
        theta = math.atan2(q[1] - p[1], q[0] - p[0])
        tx, ty = nav.step(p[:1], p[1:], np.array([theta]))
        assert nav.index[0] == i
        targets[i] = float(_along(nav, tx, ty)[0] - arc[i])
    # Far from the goal: the full lookahead ahead along the curve (within a sample).
    far = [i for i in targets if arc[gi] - arc[i] > look]
    assert len(far) > 10
    for i in far:
        assert look <= targets[i] < look + 0.03
    # Just before the goal: about the minimum lookahead (the rest of the curve plus it).
    near = max(targets)
    assert 0.0 < arc[gi] - arc[near] < 0.05
    assert min_look <= targets[near] < min_look + 0.05 + 0.03
    assert targets[near] == pytest.approx(arc[gi] - arc[near] + min_look, abs=0.03)
    # In between, it shrinks as the goal comes nearer.
    order = sorted(targets)
    assert all(targets[a] >= targets[b] - 0.03 for a, b in itertools.pairwise(order))


def test_final_only_once_the_progress_passes_the_goal() -> None:
    path = _line(0.0, 0.0, 2.0, 0.0, 0.0)
    nav = _navigator(path, np.zeros(1), lookahead=0.5, min_lookahead=0.2, beyond=0.5)
    gi = nav.goal_index
    for i in range(0, gi, 4):
        p = nav.samples[0, i]
        nav.step(p[:1], p[1:], np.zeros(1))
        assert not nav.final[0]
        assert nav.progress[0] < nav.arc_length[0]
    # Beside the curve level with the goal, but short of it: not final.
    nav.step(np.array([1.99]), np.array([0.3]), np.zeros(1))
    assert nav.index[0] < gi and not nav.final[0]
    p = nav.samples[0, gi]
    nav.step(p[:1], p[1:], np.zeros(1))
    assert nav.final[0]
    assert nav.progress[0] == pytest.approx(nav.arc_length[0])
    # Past the goal it stays final, and driving back does not undo it.
    nav.step(np.array([2.2]), np.zeros(1), np.zeros(1))
    assert nav.final[0] and nav.progress[0] > nav.arc_length[0]
    nav.step(np.array([1.0]), np.zeros(1), np.zeros(1))
    assert nav.final[0]


def test_navigator_target_is_visible() -> None:
    path = _line(0.0, 0.0, 3.0, 0.0, 0.0)

    def fresh() -> BezierNavigator:
        return _navigator(path, np.zeros(1), lookahead=0.5, max_bearing=math.radians(100))

    nav = fresh()
    # Robot at the start facing along the curve: target straight ahead, 0.5 m away.
    tx, ty = nav.step(np.zeros(1), np.zeros(1), np.zeros(1))
    assert abs(tx[0] - 0.5) < 0.03
    assert abs(ty[0]) < 1e-9
    # A robot driving 0.8 m beside the curve: the target lies further along than the nearest
    # point, so that the robot is led back at an angle.
    for x in np.linspace(0.0, 1.0, 11):
        tx, ty = nav.step(np.array([x]), np.array([0.8]), np.array([0.0]))
    assert tx[0] > 1.4
    assert abs(ty[0]) < 0.05
    # A robot facing away: the target ahead on the curve is behind it, so the next visible
    # sample further along is taken.
    tx0, _ = fresh().step(np.zeros(1), np.zeros(1), np.zeros(1))
    tx1, _ = fresh().step(np.array([0.0]), np.array([-0.5]), np.array([math.radians(-90)]))
    assert tx1[0] > tx0[0] + 0.2
    bearing = math.atan2(0.5, tx1[0]) - math.radians(-90)
    assert abs(bearing) <= math.radians(100) + 1e-9


def test_navigator_nothing_visible_targets_the_lookahead_point() -> None:
    path = _line(0.0, 0.0, 3.0, 0.0, 0.0)
    nav = _navigator(path, np.zeros(1), lookahead=0.5, beyond=0.5, max_bearing=math.radians(30))
    # Facing backwards at the start: no sample ahead is visible.
    tx, ty = nav.step(np.zeros(1), np.zeros(1), np.array([math.pi]))
    assert 0.5 <= tx[0] < 0.53 and abs(ty[0]) < 1e-9


def test_navigator_degenerate_path_targets_goal() -> None:
    path = bezier_paths(np.zeros((2, 2)), np.zeros(2), np.zeros((2, 2)), np.ones(2), handle=HANDLE)
    nav = _navigator(path, np.ones(2), beyond=0.0)
    tx, ty = nav.step(np.zeros(2), np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(tx, 0.0)
    np.testing.assert_array_equal(ty, 0.0)
    # With a continuation, the target lies on it: along the goal heading.
    nav = _navigator(path, np.ones(2), min_lookahead=0.2, beyond=0.6)
    tx, ty = nav.step(np.zeros(2), np.zeros(2), np.ones(2))
    dist = np.hypot(tx, ty)
    assert ((dist >= 0.2 - 1e-9) & (dist < 0.23)).all()
    np.testing.assert_allclose(np.arctan2(ty, tx), 1.0)


def test_navigator_degenerate_path_robot_at_goal_is_final() -> None:
    path = bezier_paths(np.zeros((2, 2)), np.zeros(2), np.zeros((2, 2)), np.ones(2), handle=HANDLE)
    nav = _navigator(path, np.ones(2), beyond=0.0)
    nav.step(np.zeros(2), np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(nav.progress, nav.arc_length)
    assert nav.final.all()


def test_lay_restarts_the_progress() -> None:
    path, _, ts, _, tg = _paths(3)
    nav = _navigator(path, tg)
    for u in (0.05, 0.1, 0.15):
        xy = point(path, np.full(3, u))
        nav.step(xy[:, 0], xy[:, 1], ts)
    assert (nav.progress > 0).all()
    nav.lay(np.ones(3, bool), path, tg)
    assert (nav.progress == 0.0).all()
    assert (nav.index == 0).all() and not nav.final.any()


def test_lay_on_a_subset_leaves_the_other_lanes_untouched() -> None:
    path, *_, tg = _paths(3, seed=7)
    nav = _navigator(path, tg)
    # Drive every lane to the end so that progress and final are set.
    for u in np.linspace(0.0, 1.0, 150):
        xy = point(path, np.full(3, u))
        d = tangent(path, np.full(3, u))
        nav.step(xy[:, 0], xy[:, 1], np.arctan2(d[:, 1], d[:, 0]))
    assert nav.final.all()
    before_pts = nav.samples.copy()
    before_progress = nav.progress.copy()
    before_arc = nav.arc_length.copy()
    new, _, _, _, new_tg = _paths(2, seed=8)
    mask = np.array([True, False, True])
    nav.lay(mask, new, new_tg)
    np.testing.assert_array_equal(nav.samples[1], before_pts[1])
    assert nav.progress[1] == before_progress[1]
    assert nav.arc_length[1] == before_arc[1]
    assert nav.final[1]
    # The masked lanes have the new curves (in order), at their start.
    np.testing.assert_allclose(nav.samples[mask, : nav.n_samples], sample(new, nav.n_samples))
    assert (nav.progress[mask] == 0.0).all()
    assert not nav.final[mask].any()
    assert (nav.arc_length[mask] != before_arc[mask]).all()
    # The number of curves must match the masked lanes.
    with pytest.raises(ValueError):
        nav.lay(mask, path, tg)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    steps=st.integers(1, 40),
    jump=st.floats(0.0, 3.0),
)
def test_progress_never_decreases(seed: int, steps: int, jump: float) -> None:
    path, start, ts, _, tg = _paths(4, seed=seed % 1000)
    nav = _navigator(path, tg)
    rng = np.random.default_rng(seed)
    xy, theta = start.copy(), ts.copy()
    last = nav.progress.copy()
    last_final = nav.final.copy()
    for _ in range(steps):
        # A random walk, with occasional jumps anywhere near the curves.
        xy = xy + rng.normal(0.0, 0.15, xy.shape) + jump * (rng.random((4, 1)) < 0.1)
        theta = theta + rng.normal(0.0, 0.5, 4)
        active = rng.random(4) < 0.8
        nav.step(xy[:, 0], xy[:, 1], theta, active)
        assert (nav.progress >= last).all()
        np.testing.assert_array_equal(nav.progress[~active], last[~active])
        assert (nav.final >= last_final).all()
        last = nav.progress.copy()
        last_final = nav.final.copy()
