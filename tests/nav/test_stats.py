"""Tests of the accuracy and speed statistics of navigation routines."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rpllearn.nav.drive import NavResult, NavTasks
from rpllearn.nav.stats import summarize, time_deviation, wilson_interval


@pytest.mark.parametrize(
    ("k", "n", "lo", "hi"),
    [
        # By hand: z^2 = 3.8416, denominator 1 + z^2/n.
        (0, 10, 0.0, 0.38416 / 1.38416),  # 0.277546
        (10, 10, 1.0 / 1.38416, 1.0),  # 0.722454
        # p = 0.5: half-width 1.96 / 1.38416 * sqrt(0.025 + 0.009604) = 0.263410.
        (5, 10, 0.236590, 0.763410),
        # p = 0.05: centre (0.05 + 0.09604) / 1.19208, half-width
        # 1.96 / 1.19208 * sqrt(0.0475 / 20 + 3.8416 / 1600).
        (1, 20, 0.008882, 0.236136),
    ],
)
def test_wilson_interval_known_values(k: int, n: int, lo: float, hi: float) -> None:
    got = wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=2e-6)
    assert got[1] == pytest.approx(hi, abs=2e-6)


def test_wilson_interval_edge_cases() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(3, 7)
    assert 0.0 <= lo < 3 / 7 < hi <= 1.0
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def _result(time: np.ndarray, angle: np.ndarray, xy: np.ndarray) -> NavResult:
    n = time.shape[0]
    tasks = NavTasks(np.zeros((n, 3)), np.ones((n, 3)))
    empty = np.zeros((0, n))
    return NavResult(
        success=np.isfinite(time),
        failed=~np.isfinite(time),
        time=time,
        final_xy_error=xy,
        final_angle_error=angle,
        x=empty,
        y=empty,
        theta=empty,
        v=empty,
        omega=empty,
        c_trans=empty,
        c_rot=empty,
        targets=np.zeros((0, n, 2)),
        paths=tasks.paths(),
        tasks=tasks,
        dt=0.1,
    )


def test_summarize() -> None:
    r = _result(
        np.array([2.0, 4.0, np.nan, 6.0]),
        np.radians([10.0, 20.0, 170.0, 30.0]),
        np.array([0.1, 0.1, 2.0, 0.1]),
    )
    s = summarize("pp", r)
    assert s["name"] == "pp" and s["n"] == 4 and s["successes"] == 3
    assert s["success_rate"] == 0.75
    assert (s["success_ci_lo"], s["success_ci_hi"]) == wilson_interval(3, 4)
    assert s["angle_error_mean_deg"] == pytest.approx(20.0)  # failures excluded
    assert s["angle_error_std_deg"] == pytest.approx(np.std([10.0, 20.0, 30.0]))
    assert s["time_mean"] == pytest.approx(4.0)
    assert s["time_median"] == pytest.approx(4.0)
    assert s["xy_error_mean"] == pytest.approx(0.575)
    assert s["xy_error_median"] == pytest.approx(0.1)


def test_time_deviation_sums_to_zero_and_rewards_speed() -> None:
    rng = np.random.default_rng(0)
    base = rng.uniform(3.0, 8.0, 40)
    fast = base * 0.8
    slow = base * 1.3
    slow[3] = np.nan  # not finished: task 3 is left out for all routines
    results = {
        "fast": _result(fast, np.zeros(40), np.zeros(40)),
        "base": _result(base, np.zeros(40), np.zeros(40)),
        "slow": _result(slow, np.zeros(40), np.zeros(40)),
    }
    dev = time_deviation(results)
    assert list(dev) == ["fast", "base", "slow"]
    assert sum(dev.values()) == pytest.approx(0.0, abs=1e-12)
    assert dev["fast"] > dev["base"] > 0 > dev["slow"]
    keep = np.arange(40) != 3
    avg = (fast[keep] + base[keep] + slow[keep]) / 3
    assert dev["fast"] == pytest.approx(float(np.mean(avg - fast[keep])))


def test_time_deviation_edge_cases() -> None:
    assert time_deviation({}) == {}
    none = _result(np.full(3, np.nan), np.zeros(3), np.zeros(3))
    ok = _result(np.ones(3), np.zeros(3), np.zeros(3))
    assert all(math.isnan(v) for v in time_deviation({"a": none, "b": ok}).values())
    with pytest.raises(ValueError):
        time_deviation({"a": ok, "b": _result(np.ones(4), np.zeros(4), np.zeros(4))})
    # Replacing fields keeps the dataclass frozen semantics usable in tests.
    assert dataclasses.replace(ok, dt=0.2).dt == 0.2
