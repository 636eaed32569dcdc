"""The arc of a control cycle (:mod:`rpllearn.sim.arc`): its sine and cosine polynomials
against libm, the scalar twin bit for bit, and the lanes that take libm instead."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpllearn.sim.arc import PIO4, SCALAR_LANES, ArcScratch, arc, arc_scalar


def _arc(x, y, theta, v, h, dt=0.1):  # type: ignore[no-untyped-def]
    n = len(theta)
    out = np.empty(n), np.empty(n), np.empty(n)
    with np.errstate(invalid="ignore", over="ignore"):
        arc(*(np.asarray(a, np.float64) for a in (x, y, theta, v, h)), dt, *out, ArcScratch(n))
    return out


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    # Units in the last place of the libm value, and at least one of 2^-53 near zero.
    return np.abs(got - want) / np.maximum(np.spacing(np.abs(want)), 2.0**-53)


def test_cosine_and_sine_of_the_heading_are_within_one_unit_of_libm() -> None:
    rng = np.random.default_rng(1)
    edges = [k * math.pi / 4 for k in range(-5, 6)] + [math.pi, -math.pi, 0.0, -0.0, 1e-300]
    theta = np.concatenate([rng.uniform(-math.pi, math.pi, 400_000), edges])
    theta = np.concatenate([theta, np.nextafter(theta, 9.0), np.nextafter(theta, -9.0)])
    theta = theta[np.abs(theta) <= 5 * math.pi / 4]
    n = len(theta)
    # h = 0 and v dt = 1: the chord is 1 exactly, so x' and y' are cos and sin of theta.
    nx, ny, nth = _arc(np.zeros(n), np.zeros(n), theta, np.full(n, 10.0), np.zeros(n))
    assert _ulps(nx, np.cos(theta)).max() <= 1.0
    assert _ulps(ny, np.sin(theta)).max() <= 1.0
    assert (nth == theta).all()
    # Most are exactly libm's.
    assert (nx == np.cos(theta)).mean() > 0.8 and (ny == np.sin(theta)).mean() > 0.8


def test_the_chord_factor_is_within_one_unit_of_sin_h_over_h() -> None:
    rng = np.random.default_rng(2)
    h = np.concatenate([rng.uniform(-PIO4, PIO4, 200_000), [PIO4, -PIO4, 1e-8, -1e-300]])
    n = len(h)
    # theta = -h puts the mid-arc heading at 0: x' is the chord, v dt = 1.
    nx, ny, _ = _arc(np.zeros(n), np.zeros(n), -h, np.full(n, 10.0), h)
    want = np.sin(h) / h
    assert _ulps(nx, want).max() <= 1.0
    assert (ny == 0.0).all()
    # h = 0: the straight line, exactly.
    nx0, ny0, nth0 = _arc([1.5], [-2.0], [0.0], [1.0], [0.0])
    assert (nx0[0], ny0[0], nth0[0]) == (1.5 + 0.1, -2.0, 0.0)


def _lanes(n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [
        rng.uniform(-5, 5, n),
        rng.uniform(-5, 5, n),
        rng.uniform(-math.pi, math.pi, n),
        rng.uniform(-2, 2, n),
        rng.uniform(-0.5, 0.5, n),
    ]


def test_the_scalar_twin_gives_the_same_bits_on_every_path() -> None:
    x, y, theta, v, h = _lanes(2000, 3)
    h[:40] = rng_h = np.random.default_rng(4).uniform(-40.0, 40.0, 40)  # beyond pi / 4
    assert (np.abs(rng_h) > PIO4).sum() > 30
    h[40:44] = [math.nan, math.inf, -math.inf, 0.0]
    v[44:47] = [math.nan, math.inf, 1e308]
    h[47], theta[48] = -0.0, -0.0
    h[49], h[50] = PIO4, -PIO4
    nx, ny, nth = _arc(x, y, theta, v, h)
    got = np.stack([nx, ny, nth], axis=1)
    for i in range(len(x)):
        want = arc_scalar(float(x[i]), float(y[i]), float(theta[i]), float(v[i]), float(h[i]), 0.1)
        np.testing.assert_array_equal(got[i], want, err_msg=f"lane {i}")
        real = ~np.isnan(got[i])  # the sign of a zero too (a nan's is no value's)
        assert (np.signbit(got[i]) == np.signbit(want))[real].all(), i


def test_lanes_beyond_the_polynomials_take_libm_and_leave_the_others_alone() -> None:
    x, y, theta, v, h = _lanes(500, 5)
    alone = _arc(x, y, theta, v, h)
    far = np.arange(0, 500, 7)
    h2 = h.copy()
    h2[far] = np.random.default_rng(6).uniform(1.0, 30.0, len(far))
    mixed = _arc(x, y, theta, v, h2)
    near = np.setdiff1d(np.arange(500), far)
    for a, b in zip(alone, mixed, strict=True):
        np.testing.assert_array_equal(a[near], b[near])  # bits do not depend on other lanes
    # The far lanes: exactly the libm formula the simulator had before the polynomials.
    hf = h2[far]
    d = (v[far] * 0.1) * (np.sin(hf) / hf)
    a = theta[far] + hf
    np.testing.assert_array_equal(mixed[0][far], x[far] + np.cos(a) * d)
    np.testing.assert_array_equal(mixed[1][far], y[far] + np.sin(a) * d)
    np.testing.assert_array_equal(mixed[2][far], theta[far] + hf * 2.0)


@pytest.mark.parametrize(("v", "h"), [(math.nan, 0.1), (1.0, math.nan), (math.inf, 0.2),
                                      (math.inf, 0.0), (1.0, math.inf)])  # fmt: skip
def test_a_non_finite_speed_reaches_the_position(v: float, h: float) -> None:
    # What the simulator's failure check relies on: x' or y' is not finite.
    nx, ny, _ = _arc([0.5, 0.5], [1.0, 1.0], [0.3, 0.3], [v, 1.0], [h, 0.1])
    assert not (math.isfinite(nx[0]) and math.isfinite(ny[0]))
    assert math.isfinite(nx[1]) and math.isfinite(ny[1])
    sx, sy, _ = arc_scalar(0.5, 1.0, 0.3, v, h, 0.1)
    assert not (math.isfinite(sx) and math.isfinite(sy))


def test_a_few_lanes_are_computed_lane_by_lane_with_the_same_bits() -> None:
    x, y, theta, v, h = _lanes(3 * SCALAR_LANES, 7)
    h[1], h[5], v[2] = 3.0, math.nan, math.inf  # libm's lanes and a failing one
    whole = _arc(x, y, theta, v, h)
    for start in range(0, 3 * SCALAR_LANES, SCALAR_LANES - 1):  # fewer than SCALAR_LANES
        part = slice(start, start + SCALAR_LANES - 1)
        few = _arc(x[part], y[part], theta[part], v[part], h[part])
        for a, b in zip(whole, few, strict=True):
            np.testing.assert_array_equal(a[part], b)


@pytest.mark.parametrize("n", [3, SCALAR_LANES + 2])  # lane by lane, and whole arrays
def test_a_heading_outside_one_turn_is_refused_not_rotated_wrongly(n: int) -> None:
    x, y, theta, v, h = _lanes(n, 8)
    theta[1] = 4.5  # unwrapped: a quarter-turn count of 3 would need another rotation
    with pytest.raises(ValueError, match="theta must be wrapped"):
        _arc(x, y, theta, v, h)
    theta[1], h[1] = 4.5, 2.0  # beyond the polynomials: libm's, whatever the heading
    _arc(x, y, theta, v, h)
