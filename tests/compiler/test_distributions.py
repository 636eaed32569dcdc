"""Distributions of parameterizations: sizes, values, cross products and joint groups."""

from __future__ import annotations

from types import ModuleType

import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled


def _pairs(a: np.ndarray, b: np.ndarray, scale: float = 1e6) -> set[tuple[int, int]]:
    return set(zip(np.rint(a * scale).astype(int), np.rint(b * scale).astype(int), strict=True))


def _check_curves(cols: dict[str, np.ndarray], translations: np.ndarray) -> None:
    rotations = np.arange(20, 181, 4)  # deg/s
    n = len(rotations) * len(translations)
    assert all(len(v) == n for v in cols.values())
    # rotation in SI (rad/s): radians of 20..180 step 4
    np.testing.assert_allclose(np.unique(cols["rotation"]), np.radians(rotations), rtol=1e-12)
    np.testing.assert_allclose(np.unique(cols["translation"]), translations, rtol=1e-12)
    pairs = _pairs(np.degrees(cols["rotation"]), cols["translation"])
    assert len(pairs) == n  # each pair exactly once
    expected = {(r * 10**6, round(v * 10**6)) for r in rotations for v in translations}
    assert pairs == expected
    # inside the parameters' ranges: rotation [1, 180] deg/s, translation [0, 1.2] m/s
    assert cols["rotation"].min() >= np.radians(1.0)
    assert cols["rotation"].max() <= np.radians(180.0)
    # (enumerated as 0.6 + k * 0.05 in the declared unit: 1.2 may come out a rounding above)
    assert cols["translation"].min() >= 0.0 and cols["translation"].max() <= 1.2 + 1e-12
    # constants broadcast
    for name, value in {"x_s": -5.0, "y_s": -2.5, "theta_s": 0.0}.items():
        np.testing.assert_array_equal(cols[name], np.full(n, value))
    np.testing.assert_allclose(cols["theta_end"], np.full(n, np.radians(170.0)), rtol=1e-15)


def test_medium_curves(agilo: dict[str, ModuleType]) -> None:
    dists = agilo["distributions"]
    assert dists.SIZES["medium_curves"] == 861 == 41 * 21
    cols = dists.DISTRIBUTIONS["medium_curves"]()
    assert list(cols) == ["x_s", "y_s", "theta_s", "theta_end", "rotation", "translation"]
    _check_curves(cols, np.round(np.arange(0.2, 1.2001, 0.05), 10))
    assert cols["rotation"][-1] == np.radians(180.0)
    assert cols["translation"][-1] == 1.2


def test_medium_curves_fast(agilo: dict[str, ModuleType]) -> None:
    dists = agilo["distributions"]
    assert dists.SIZES["medium_curves_fast"] == 533 == 41 * 13
    cols = dists.medium_curves_fast()
    _check_curves(cols, np.round(np.arange(0.6, 1.2001, 0.05), 10))


def test_spins(spin: dict[str, ModuleType]) -> None:
    dists = spin["distributions"]
    assert dists.SIZES == {"spins": 90, "paired_spins": 5}
    cols = dists.spins()
    assert all(len(v) == 90 for v in cols.values())
    rates = np.unique(cols["spin"])
    assert len(rates) == 30
    assert rates.min() >= -2.5 and rates.max() < 2.5  # the parameter's range, rad/s
    # seed-reproducible: the same seed gives the same samples, in the same order
    np.testing.assert_array_equal(
        cols["spin"][::3], np.random.default_rng(11).uniform(-2.5, 2.5, 30)
    )
    np.testing.assert_array_equal(dists.spins()["spin"], cols["spin"])
    np.testing.assert_allclose(np.unique(cols["run_time"]), [1.0, 1.5, 2.0])
    assert len(_pairs(cols["spin"], cols["run_time"], 1e12)) == 90
    np.testing.assert_array_equal(cols["home_x"], np.zeros(90))
    np.testing.assert_array_equal(cols["home_heading"], np.full(90, 0.5))


def test_paired_spins_are_zipped(spin: dict[str, ModuleType]) -> None:
    cols = spin["distributions"].paired_spins()
    assert all(len(v) == 5 for v in cols.values())
    pairs = list(zip(cols["spin"].tolist(), cols["run_time"].tolist(), strict=True))
    assert pairs == [(-2.0, 2.0), (-1.0, 2.5), (0.5, 1.5), (1.5, 1.0), (2.5, 0.8)]


def test_kitchen_sink_cross_of_a_joint_group(sink: dict[str, ModuleType]) -> None:
    dists = sink["distributions"]
    grid = dists.grid()
    assert dists.SIZES["grid"] == 24  # 2 speeds x 4 random turns x 3 holds
    np.testing.assert_allclose(np.unique(grid["hold"]), [0.1, 1.05, 2.0])  # ms -> s
    assert np.all(np.abs(grid["turn"]) < np.radians(45.0))
    np.testing.assert_array_equal(
        np.unique(grid["turn"]),
        np.sort(np.random.default_rng(3).uniform(-45, 45, 4) * (np.pi / 180)),
    )
    np.testing.assert_array_equal(grid["x0"], np.full(24, 0.1))  # 100 mm
    zipped = dists.zipped()  # (speed, hold) zipped, crossed with turn: 3 x 3
    assert dists.SIZES["zipped"] == 9
    triples = set(
        zip(zipped["speed"], zipped["hold"], np.rint(np.degrees(zipped["turn"])), strict=True)
    )
    assert triples == {
        (s, h, a) for s, h in [(0.3, 0.5), (0.6, 1.0), (0.9, 1.5)] for a in (-30.0, 0.0, 30.0)
    }


@pytest.mark.parametrize("project", ["agilo", "spin_skill", "kitchen_sink"])
def test_sizes_agree_with_the_ir(project: str, packages: dict[str, Compiled]) -> None:
    from rpllearn.compiler.pipeline import import_generated

    compiled = packages[project]
    dists = import_generated(compiled.out, compiled.ir)["distributions"]
    for d in compiled.ir.distributions:
        cols = dists.DISTRIBUTIONS[d.name]()
        assert dists.SIZES[d.name] == d.size
        assert list(cols) == [p.name for p in d.parameters]
        assert {len(v) for v in cols.values()} == {d.size}
        assert all(v.dtype == np.float64 for v in cols.values())
