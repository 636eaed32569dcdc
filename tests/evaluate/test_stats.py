"""Tests of the evaluation statistics: Wilson intervals, t intervals, summaries."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rpllearn.evaluate.stats import (
    Interval,
    mean_interval,
    paired_difference,
    summary,
    t_quantile,
    wilson_interval,
)

# -- wilson_interval ------------------------------------------------------------------------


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
    got = wilson_interval(k, n, z=1.96)
    assert got[0] == pytest.approx(lo, abs=2e-6)
    assert got[1] == pytest.approx(hi, abs=2e-6)
    # The default is the exact 97.5% normal quantile 1.95996..., a hair below 1.96.
    default = wilson_interval(k, n)
    assert default[0] == pytest.approx(lo, abs=2e-5)
    assert default[1] == pytest.approx(hi, abs=2e-5)
    assert default[1] - default[0] <= got[1] - got[0]


def test_wilson_interval_edge_cases() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(3, 7)
    assert 0.0 <= lo < 3 / 7 < hi <= 1.0
    with pytest.raises(ValueError):
        wilson_interval(11, 10)
    with pytest.raises(ValueError):
        wilson_interval(-1, 10)


# -- t_quantile -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("df", "expected"),
    [(1, 12.7062), (2, 4.3027), (10, 2.2281), (30, 2.0423), (40, 2.0211), (100, 1.9840),
     (1000, 1.9623)],
)  # fmt: skip
def test_t_quantile_known_values(df: int, expected: float) -> None:
    assert t_quantile(df) == pytest.approx(expected, abs=1e-3)


def test_t_quantile_decreases_with_df_towards_the_normal_quantile() -> None:
    q = [t_quantile(df) for df in range(1, 2001)]
    assert all(a > b for a, b in itertools.pairwise(q))
    assert q[-1] > 1.959963984540054
    assert q[-1] == pytest.approx(1.96115, abs=1e-4)  # t_{0.975} with 2000 df


def test_t_quantile_rejects_df_below_one() -> None:
    with pytest.raises(ValueError):
        t_quantile(0)


# -- mean_interval and paired_difference ----------------------------------------------------


def test_paired_difference_by_hand() -> None:
    # Differences 2, 3, 2, 3: mean 2.5, sd sqrt(1/3) = 0.57735, half width t(3) sd / 2.
    d = paired_difference([3.0, 5.0, 4.0, 6.0], [1.0, 2.0, 2.0, 3.0])
    assert isinstance(d, Interval)
    assert d.n == 4
    assert d.mean == pytest.approx(2.5)
    half = 3.182446305284263 * math.sqrt(1.0 / 3.0) / 2.0
    assert half == pytest.approx(0.9187, abs=1e-4)
    assert d.lo == pytest.approx(2.5 - half, abs=1e-9)
    assert d.hi == pytest.approx(2.5 + half, abs=1e-9)
    assert d.excludes_zero


def test_a_paired_difference_of_successes_stays_between_minus_one_and_one() -> None:
    # 39 of 40 tasks: a succeeded and b failed; one both succeeded. The t interval of the
    # mean difference 0.975 reaches past 1, which no difference of successes can.
    a, b = [1.0] * 40, [0.0] * 39 + [1.0]
    free = paired_difference(a, b)
    assert free.hi > 1.0
    d = paired_difference(a, b, within=(0.0, 1.0))
    assert (d.mean, d.lo, d.n) == (free.mean, free.lo, free.n)
    assert d.hi == 1.0
    d = paired_difference(b, a, within=(0.0, 1.0))
    assert d.lo == -1.0 and d.hi == pytest.approx(-free.lo)


def test_paired_difference_leaves_out_tasks_missing_on_either_side() -> None:
    a = [3.0, 5.0, math.nan, 4.0, 6.0, 100.0, math.inf]
    b = [1.0, 2.0, 7.0, 2.0, 3.0, math.nan, 1.0]
    d = paired_difference(a, b)
    assert d == paired_difference([3.0, 5.0, 4.0, 6.0], [1.0, 2.0, 2.0, 3.0])
    assert d.n == 4


def test_paired_difference_needs_the_same_tasks() -> None:
    with pytest.raises(ValueError):
        paired_difference([1.0, 2.0, 3.0], [1.0, 2.0])


def test_excludes_zero() -> None:
    assert not paired_difference([1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0]).excludes_zero
    neg = paired_difference([1.0, 2.0, 1.0, 2.0], [3.0, 3.1, 2.9, 3.0])
    assert neg.hi < 0.0 and neg.excludes_zero
    assert not Interval(1.0, math.nan, math.nan, 1).excludes_zero


def test_mean_interval() -> None:
    one = mean_interval([4.0])
    assert one.mean == 4.0 and one.n == 1
    assert math.isnan(one.lo) and math.isnan(one.hi)
    none = mean_interval([math.nan, math.inf])
    assert none.n == 0 and math.isnan(none.mean)
    assert math.isnan(none.lo) and math.isnan(none.hi)
    # Two values 1, 3: mean 2, sd sqrt(2), half width t(1) sqrt(2) / sqrt(2) = t(1).
    two = mean_interval([1.0, math.nan, 3.0])
    assert two.n == 2 and two.mean == 2.0
    assert two.lo == pytest.approx(2.0 - 12.706204736174707)
    assert two.hi == pytest.approx(2.0 + 12.706204736174707)


def test_mean_interval_shrinks_with_more_values() -> None:
    rng = np.random.default_rng(0)
    values = rng.normal(1.0, 1.0, 400)
    small, large = mean_interval(values[:20]), mean_interval(values)
    assert large.hi - large.lo < small.hi - small.lo
    assert large.lo < 1.0 < large.hi
    assert large.mean == pytest.approx(float(values.mean()))


# -- summary --------------------------------------------------------------------------------


def test_summary_over_all_and_over_successful_tasks() -> None:
    values = [2.0, 4.0, 9.0, 6.0, 10.0]
    succeeded = [True, True, False, True, False]
    s = summary(values, succeeded)
    assert set(s) == {"mean", "median", "mean_succeeded", "median_succeeded", "n_missing"}
    # Failed tasks count with what they scored.
    assert s["mean"] == pytest.approx(6.2)
    assert s["median"] == pytest.approx(6.0)
    assert s["mean_succeeded"] == pytest.approx(4.0)
    assert s["median_succeeded"] == pytest.approx(4.0)
    assert s["n_missing"] == 0


def test_summary_counts_non_finite_values_as_missing() -> None:
    values = [2.0, 4.0, math.nan, 6.0, 10.0, math.inf]
    succeeded = [True, True, False, True, False, True]
    s = summary(values, succeeded)
    assert s["mean"] == pytest.approx(5.5)
    assert s["median"] == pytest.approx(5.0)
    assert s["mean_succeeded"] == pytest.approx(4.0)
    assert s["median_succeeded"] == pytest.approx(4.0)
    assert s["n_missing"] == 2


def test_summary_without_successes_or_values() -> None:
    s = summary([1.0, 3.0], [False, False])
    assert s["mean"] == 2.0
    assert math.isnan(s["mean_succeeded"]) and math.isnan(s["median_succeeded"])
    empty = summary([math.nan], [True])
    assert math.isnan(empty["mean"]) and math.isnan(empty["median"])
    assert empty["n_missing"] == 1
    with pytest.raises(ValueError):
        summary([1.0, 2.0], [True])
