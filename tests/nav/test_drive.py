"""Tests of the closed-loop runner of navigate_with_orientation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rpllearn.errors import SimError
from rpllearn.nav.drive import (
    NavResult,
    NavTasks,
    goal_conditions,
    random_tasks,
    run_navigation,
)
from rpllearn.nav.pursuit import pure_pursuit_approach
from rpllearn.sim import Percept, PioneerParams, PioneerSim

PARAMS = PioneerParams()
N = 32


def _tasks(n: int = N, seed: int = 7) -> NavTasks:
    return random_tasks(n, np.random.default_rng(seed), PARAMS.field_x, PARAMS.field_y)


def _run(tasks: NavTasks, *, seed: int = 11, use_bezier: bool = True, **kw: object) -> NavResult:
    sim = PioneerSim(tasks.n, PARAMS, np.random.default_rng(seed))
    cond = goal_conditions(tasks, field_x=PARAMS.field_x, field_y=PARAMS.field_y)
    return run_navigation(
        sim,
        tasks,
        pure_pursuit_approach(),
        cond,
        max_steps=400,
        use_bezier=use_bezier,
        **kw,  # type: ignore[arg-type]
    )


@pytest.fixture(scope="module")
def tasks() -> NavTasks:
    return _tasks()


@pytest.fixture(scope="module")
def with_bezier(tasks: NavTasks) -> NavResult:
    return _run(tasks)


@pytest.fixture(scope="module")
def without_bezier(tasks: NavTasks) -> NavResult:
    return _run(tasks, use_bezier=False)


def test_random_tasks_reproducible_and_inside_field() -> None:
    a, b = _tasks(200, 3), _tasks(200, 3)
    np.testing.assert_array_equal(a.start, b.start)
    np.testing.assert_array_equal(a.goal, b.goal)
    (x0, x1), (y0, y1) = PARAMS.field_x, PARAMS.field_y
    for pose in (a.start, a.goal):
        assert (pose[:, 0] >= x0 + 1.0).all() and (pose[:, 0] <= x1 - 1.0).all()
        assert (pose[:, 1] >= y0 + 1.0).all() and (pose[:, 1] <= y1 - 1.0).all()
        assert (np.abs(pose[:, 2]) <= math.pi).all()
    dist = np.hypot(*(a.goal[:, :2] - a.start[:, :2]).T)
    assert (dist >= 1.5 - 1e-12).all() and (dist <= 5.0 + 1e-12).all()


def test_pure_pursuit_with_bezier_succeeds(with_bezier: NavResult) -> None:
    r = with_bezier
    assert r.success.mean() >= 0.9
    assert not (r.success & r.failed).any()
    assert np.isfinite(r.time[r.success]).all() and np.isnan(r.time[~r.success]).all()
    assert (r.final_xy_error[r.success] <= 0.15 + 0.05).all()
    assert (r.final_angle_error >= 0).all() and (r.final_angle_error <= math.pi).all()


def test_recorded_shapes_and_padding(with_bezier: NavResult) -> None:
    r = with_bezier
    t = r.x.shape[0]
    for name in ("x", "y", "theta", "v", "omega", "c_trans", "c_rot"):
        assert getattr(r, name).shape == (t, N)
    assert r.targets.shape == (t, N, 2)
    # A lane's record is finite up to when it finished and NaN afterwards.
    steps = np.isfinite(r.x).sum(axis=0)
    for lane in range(N):
        assert np.isfinite(r.x[: steps[lane], lane]).all()
        assert np.isnan(r.x[steps[lane] :, lane]).all()
    done = r.success
    np.testing.assert_allclose(steps[done] * r.dt, r.time[done], atol=1e-9)
    # The first record is the start pose.
    np.testing.assert_allclose(r.x[0], r.tasks.start[:, 0])
    np.testing.assert_allclose(r.y[0], r.tasks.start[:, 1])


def test_deterministic_for_a_seed(tasks: NavTasks, with_bezier: NavResult) -> None:
    again = _run(tasks)
    for f in dataclasses.fields(NavResult):
        a, b = getattr(with_bezier, f.name), getattr(again, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
    other = _run(tasks, seed=12)
    assert not np.array_equal(other.x, with_bezier.x, equal_nan=True)


def test_bezier_reaches_goal_orientation_better(
    with_bezier: NavResult, without_bezier: NavResult
) -> None:
    ok = with_bezier.success & without_bezier.success
    assert ok.sum() >= 28
    with_b = np.degrees(with_bezier.final_angle_error[ok]).mean()
    without = np.degrees(without_bezier.final_angle_error[ok]).mean()
    # Without the curve the goal heading is reached by chance (about 90 deg on average);
    # with it, far better. Measured: about 35 vs 90 deg.
    assert with_b < without - 25.0
    assert without_bezier.success.mean() >= 0.9


def test_without_bezier_targets_goal(without_bezier: NavResult) -> None:
    r = without_bezier
    m = np.isfinite(r.targets[:, :, 0])
    goal = np.broadcast_to(r.tasks.goal[None, :, :2], r.targets.shape)
    np.testing.assert_array_equal(r.targets[m], goal[m])


def test_failure_condition_stops_lanes(tasks: NavTasks) -> None:
    sim = PioneerSim(tasks.n, PARAMS, np.random.default_rng(0))
    fail_odd = np.arange(tasks.n) % 2 == 1

    def conditions(p: Percept, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(tasks.n, bool), fail_odd & (t >= 1.0 - 1e-9)

    r = run_navigation(sim, tasks, pure_pursuit_approach(), conditions, max_steps=30)
    np.testing.assert_array_equal(r.failed, fail_odd)
    assert not r.success.any() and np.isnan(r.time).all()
    steps = np.isfinite(r.x).sum(axis=0)
    assert (steps[fail_odd] == 10).all() and (steps[~fail_odd] == 30).all()
    # Failed lanes are frozen at rest.
    assert (sim.v[fail_odd] == 0.0).all()


def test_record_false_and_lane_mismatch(tasks: NavTasks) -> None:
    r = _run(tasks, record=False)
    assert r.x.shape == (0, N) and r.targets.shape == (0, N, 2)
    assert r.success.mean() >= 0.9
    sim = PioneerSim(N + 1, PARAMS, np.random.default_rng(0))
    with pytest.raises(SimError):
        run_navigation(sim, tasks, pure_pursuit_approach(), goal_conditions(tasks), max_steps=1)
