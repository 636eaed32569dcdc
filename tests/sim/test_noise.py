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


def test_the_draws_are_the_box_muller_transform_of_the_documented_uniforms() -> None:
    count = 41  # numpy's path: float64 radii, float32 angles
    got = _draws(5, count)
    twin = np.random.default_rng(5)
    pairs = (count + 1) // 2
    u = twin.random(pairs)
    w = twin.random(pairs, dtype=np.float32).astype(np.float64)
    r = np.sqrt(-2.0 * np.log(1.0 - u))
    want = np.concatenate([r * np.cos(2 * np.pi * w), (r * np.sin(2 * np.pi * w))[: count - pairs]])
    # The angle is computed in float32: about 1e-7 of the radius.
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 * r.max())
    assert twin.bit_generator.state == _rng_after(5, count)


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
    u, w = twin.random(pairs), twin.random(pairs)  # the angles in float64 too
    r = np.sqrt(-2.0 * np.log(1.0 - u))
    want = np.concatenate([r * np.cos(2 * np.pi * w), (r * np.sin(2 * np.pi * w))[: count - pairs]])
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
    assert d < 1.63 / math.sqrt(m)  # the 1 % critical value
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
    twin = NormalDraws(5 * n).draw(np.random.default_rng(11)).reshape(5, n)
    q = PioneerParams()
    np.testing.assert_array_equal(p.x, twin[0] * q.perception_noise_xy + sim.x)
    np.testing.assert_array_equal(p.y, twin[1] * q.perception_noise_xy + sim.y)
    np.testing.assert_array_equal(p.v, twin[3] * q.perception_noise_v + sim.v)
    np.testing.assert_array_equal(p.omega, twin[4] * q.perception_noise_omega + sim.omega)
