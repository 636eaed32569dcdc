"""Tests of the heuristic Bezier curves and the target selection of navigate_with_orientation."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpllearn.nav.bezier import BezierNavigator, BezierPath, bezier_paths, point, sample, tangent

Arr = NDArray[np.float64]


def _paths(n: int = 16, seed: int = 0) -> tuple[BezierPath, Arr, Arr, Arr, Arr]:
    rng = np.random.default_rng(seed)
    start = rng.uniform(-4.0, 4.0, (n, 2))
    goal = rng.uniform(-4.0, 4.0, (n, 2))
    ts = rng.uniform(-math.pi, math.pi, n)
    tg = rng.uniform(-math.pi, math.pi, n)
    return bezier_paths(start, ts, goal, tg), start, ts, goal, tg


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
        np.array([[0.0, 0.0]]), np.array([0.0]), np.array([[2.0, 0.0]]), np.array([math.pi / 2])
    )
    np.testing.assert_allclose(path.p1, [[0.8, 0.0]])
    np.testing.assert_allclose(path.p2, [[2.0, -0.8]], atol=1e-12)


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


def test_navigator_on_curve_progress_monotone_target_at_lookahead_final_goal() -> None:
    path, start, _, goal, _ = _paths(16, seed=3)
    n = start.shape[0]
    nav = BezierNavigator(path, lookahead=0.5)
    # A robot that moves exactly along the curve, heading along its tangent.
    u_robot = np.linspace(0.0, 1.0, 120)
    last_progress = nav.progress.copy()
    ever_final = np.zeros(n, bool)
    near_lookahead: list[bool] = []
    for u in u_robot:
        uu = np.full(n, u)
        xy = point(path, uu)
        d = tangent(path, uu)
        theta = np.arctan2(d[:, 1], d[:, 0])
        tx, ty = nav.step(xy[:, 0], xy[:, 1], theta)
        progress = nav.progress
        assert (progress >= last_progress).all()
        last_progress = progress.copy()
        dist = np.hypot(tx - xy[:, 0], ty - xy[:, 1])
        on_goal = np.isclose(tx, goal[:, 0]) & np.isclose(ty, goal[:, 1])
        # Moderately close: never further than the lookahead (plus one sample spacing).
        assert (dist <= 0.5 + 0.1).all()
        # Away from the end it is about the lookahead away (closer only in tight bends).
        near_lookahead.extend(np.abs(dist[~nav.final] - 0.5) < 0.05)
        assert (on_goal[nav.final]).all()
        ever_final |= nav.final
    assert ever_final.all()
    assert np.mean(near_lookahead) > 0.9
    assert nav.final.all()
    np.testing.assert_allclose(np.stack([tx, ty], axis=1), goal)


def test_navigator_target_is_visible() -> None:
    path = bezier_paths(
        np.array([[0.0, 0.0]]), np.array([0.0]), np.array([[3.0, 0.0]]), np.array([0.0])
    )
    nav = BezierNavigator(path, lookahead=0.5, max_bearing=math.radians(100))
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
    nav.reset()
    tx0, _ = nav.step(np.zeros(1), np.zeros(1), np.zeros(1))
    nav.reset()
    tx1, _ = nav.step(np.array([0.0]), np.array([-0.5]), np.array([math.radians(-90)]))
    assert tx1[0] > tx0[0] + 0.2


def test_navigator_degenerate_path_targets_goal() -> None:
    path = bezier_paths(np.zeros((2, 2)), np.zeros(2), np.zeros((2, 2)), np.ones(2))
    nav = BezierNavigator(path)
    tx, ty = nav.step(np.zeros(2), np.zeros(2), np.zeros(2))
    np.testing.assert_array_equal(tx, 0.0)
    np.testing.assert_array_equal(ty, 0.0)
    assert nav.final.all()


def test_navigator_reset() -> None:
    path, _, ts, *_ = _paths(3)
    nav = BezierNavigator(path)
    mid = point(path, np.full(3, 0.5))
    nav.step(mid[:, 0], mid[:, 1], ts)
    assert (nav.progress > 0).any()
    nav.reset(np.array([True, False, False]))
    assert nav.progress[0] == 0.0
    nav.reset()
    assert (nav.progress == 0.0).all()
