"""The simulator's standard normal draws (:mod:`rpllearn.sim.noise`): N(0, 1), seeded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpllearn.sim import PioneerParams, PioneerSim
from rpllearn.sim.noise import SMALL, NormalDraws

N = 1_000_001  # odd: one sine half is left unused


def _draws(seed: int = 0, count: int = N) -> np.ndarray:
    return NormalDraws(count).draw(np.random.default_rng(seed))


def _normal_cdf(x: np.ndarray) -> np.ndarray:
    erf = np.frompyfunc(math.erf, 1, 1)
    return 0.5 * (1.0 + erf(x / math.sqrt(2.0)).astype(np.float64))


def test_same_seed_same_bytes_and_other_seeds_other_draws() -> None:
    assert _draws(3, 1001).tobytes() == _draws(3, 1001).tobytes()
    assert _draws(3, 1001).tobytes() != _draws(4, 1001).tobytes()
    # A reused NormalDraws continues the generator's stream; the scratch carries nothing over.
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    reused = NormalDraws(7)
    first, second = reused.draw(rng_a), reused.draw(rng_a)
    assert first.tobytes() == NormalDraws(7).draw(rng_b).tobytes()
    assert second.tobytes() == NormalDraws(7).draw(rng_b).tobytes()


def _uniforms(words: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # The documented uniforms of a pair's word: u = 1 - k / 2^40 from its top 40 bits, the
    # angle 2 pi j / 2^23 from its low 23 bits (exact in float64).
    k = (words >> np.uint64(24)).astype(np.float64)
    j = (words & np.uint64(0x7FFFFF)).astype(np.float64)
    return 1.0 - k * 2.0**-40, 2 * np.pi * (j * 2.0**-23)


def test_the_draws_are_the_box_muller_transform_of_the_documented_uniforms() -> None:
    count = 41  # numpy's path: float32 radii and angles
    got = _draws(5, count)
    twin = np.random.default_rng(5)
    pairs = (count + 1) // 2
    u, phi = _uniforms(twin.bit_generator.random_raw(pairs))
    r = np.sqrt(-2.0 * np.log(u))
    want = np.concatenate([r * np.cos(phi), (r * np.sin(phi))[: count - pairs]])
    # Computed in float32: about 1e-7 of the radius (2.5e-4 only below a radius of 3.5e-4).
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 * r.max())
    assert twin.bit_generator.state == _rng_after(5, count)


def test_the_extreme_words_give_the_extreme_radii_and_angles() -> None:
    # k = 2^40 - 1 (u = 2^-40) gives the largest radius, k = 0 (u = 1) a radius of 0; the low
    # bits j = 0 the angle 0, j = 2^23 - 1 the angle just below 2 pi.
    top, low = np.uint64(0xFFFFFFFFFF000000), np.uint64(0x7FFFFF)
    words = np.array([top, top | low, np.uint64(0), low, np.uint64(1 << 24)], np.uint64)
    out = np.empty(10)
    NormalDraws(10).transform(words, out)
    cos_half, sin_half = out[:5], out[5:]
    largest = math.sqrt(-2.0 * math.log(2.0**-40))  # 7.4456
    assert cos_half[0] == pytest.approx(largest, rel=1e-6) and sin_half[0] == 0.0
    last = 2 * math.pi * (1 - 2.0**-23)
    assert cos_half[1] == pytest.approx(largest * math.cos(last), rel=1e-6)
    # (an absolute 1e-7 of the radius: the angle itself is a float32)
    assert sin_half[1] == pytest.approx(largest * math.sin(last), abs=largest * 1e-6)
    assert sin_half[1] < 0  # just below 2 pi
    assert cos_half[2] == sin_half[2] == cos_half[3] == sin_half[3] == 0.0
    # k = 1: u = 1 - 2^-40 rounds to 1 in float32, so the radius is 0 there too; the
    # smallest radius drawn above 0 is 3.5e-4 (u = 1 - 2^-24 after rounding).
    assert cos_half[4] == 0.0
    assert np.abs(NormalDraws(2).values(np.random.default_rng(0))).max() < largest


def test_scales_multiply_each_row() -> None:
    n = 40
    rows = [0.5, 0.0, 2.0, 1e-3, 7.0]
    got = NormalDraws(5 * n, rows).draw(np.random.default_rng(3)).reshape(5, n)
    unit = NormalDraws(5 * n).draw(np.random.default_rng(3)).reshape(5, n)
    for k, sigma in enumerate(rows):
        # Applied in float32, to the float32 trigonometry: within 1e-7 of sigma N.
        np.testing.assert_allclose(got[k], unit[k] * sigma, rtol=2e-7, atol=0)
    assert not got[1].any()  # a zero deviation draws zeros
    one = NormalDraws(2 * n, 0.25).draw(np.random.default_rng(3))
    np.testing.assert_allclose(one, NormalDraws(2 * n).draw(np.random.default_rng(3)) * 0.25,
                               rtol=2e-7, atol=0)  # fmt: skip
    small = NormalDraws(5, rows).values(np.random.default_rng(4))
    small_unit = NormalDraws(5).values(np.random.default_rng(4))
    assert small == [z * s for z, s in zip(small_unit, rows, strict=True)]  # float64, exact
    with pytest.raises(ValueError, match="3 scales for 10 numbers"):
        NormalDraws(10, [1.0, 2.0, 3.0])


def _rng_after(seed: int, count: int) -> dict[str, object]:
    rng = np.random.default_rng(seed)
    NormalDraws(count).draw(rng)
    state: dict[str, object] = rng.bit_generator.state
    return state


@pytest.mark.parametrize("count", [1, 2, 5, SMALL - 1])
def test_small_draws_are_the_same_transform_in_python_floats(count: int) -> None:
    got = NormalDraws(count).values(np.random.default_rng(6))
    twin = np.random.default_rng(6)
    pairs = (count + 1) // 2
    u, phi = _uniforms(twin.bit_generator.random_raw(pairs))  # float64 throughout
    r = np.sqrt(-2.0 * np.log(u))
    want = np.concatenate([r * np.cos(phi), (r * np.sin(phi))[: count - pairs]])
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)
    assert twin.bit_generator.state == _rng_after(6, count)
    # fill() writes the same numbers.
    out = np.empty(count)
    NormalDraws(count).fill(np.random.default_rng(6), out)
    assert out.tolist() == got


def test_draws_are_standard_normal() -> None:
    z = _draws()
    assert abs(z.mean()) < 5 / math.sqrt(N)  # five standard errors
    assert abs(z.var() - 1.0) < 5 * math.sqrt(2 / N)
    assert abs((z**4).mean() - 3.0) < 5 * math.sqrt(96 / N)  # kurtosis of a normal
    # Kolmogorov-Smirnov distance to the normal CDF, on a sorted subsample of 1e5.
    sub = np.sort(z[::10])
    m = len(sub)
    cdf = _normal_cdf(sub)
    d = max((np.arange(1, m + 1) / m - cdf).max(), (cdf - np.arange(m) / m).max())
    # The 0.1 % critical value: a seed's statistic is one draw of its distribution (this
    # seed's is 1.645 / sqrt(m), its 5 % quantile; seeds 1 to 5 give 0.71 to 1.14).
    assert d < 1.95 / math.sqrt(m)
    # Tails: the share beyond 3 and 4 standard deviations.
    for k, p in ((3.0, 2.6998e-3), (4.0, 6.3342e-5)):
        share = float((np.abs(z) > k).mean())
        assert abs(share - p) < 5 * math.sqrt(p / N), (k, share)


def test_small_draws_are_standard_normal() -> None:
    rng = np.random.default_rng(1)
    small = NormalDraws(5)  # the reference's observation
    z = np.array([small.values(rng) for _ in range(40_000)])  # (40000, 5)
    m = z.size
    assert abs(z.mean()) < 5 / math.sqrt(m)
    assert abs(z.var() - 1.0) < 5 * math.sqrt(2 / m)
    sub = np.sort(z.reshape(-1))
    cdf = _normal_cdf(sub)
    d = max((np.arange(1, m + 1) / m - cdf).max(), (cdf - np.arange(m) / m).max())
    assert d < 1.63 / math.sqrt(m)
    # Each of the five positions (cosine and sine halves) is N(0, 1), uncorrelated.
    assert np.abs(z.var(axis=0) - 1.0).max() < 5 * math.sqrt(2 / len(z))
    corr = np.corrcoef(z.T) - np.eye(5)
    assert np.abs(corr).max() < 5 / math.sqrt(len(z))


def test_pair_halves_and_consecutive_draws_are_uncorrelated() -> None:
    z = _draws()
    pairs = (N + 1) // 2
    cos_half, sin_half = z[: N - pairs], z[pairs:]
    bound = 5 / math.sqrt(N - pairs)
    assert abs(np.corrcoef(cos_half, sin_half)[0, 1]) < bound
    assert abs(np.corrcoef(cos_half**2, sin_half**2)[0, 1]) < bound  # not only linearly
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 5 / math.sqrt(N)


@pytest.mark.parametrize("n", [1, 2, 7])
def test_perception_noise_of_every_lane_is_its_rows_of_the_draws(n: int) -> None:
    sim = PioneerSim(n, PioneerParams(), np.random.default_rng(11))
    rng = np.random.default_rng(12)
    sim.reset(np.ones(n, bool), *rng.uniform(-2, 2, (3, n)))
    p = sim.observe()
    q = PioneerParams()
    xy, th, v, omega = (q.perception_noise_xy, q.perception_noise_theta,
                        q.perception_noise_v, q.perception_noise_omega)  # fmt: skip
    scales = [xy, xy, th, v, omega]
    twin = NormalDraws(5 * n, scales).draw(np.random.default_rng(11)).reshape(5, n)
    np.testing.assert_array_equal(p.x, twin[0] + sim.x)
    np.testing.assert_array_equal(p.y, twin[1] + sim.y)
    np.testing.assert_array_equal(p.v, twin[3] + sim.v)
    np.testing.assert_array_equal(p.omega, twin[4] + sim.omega)
