"""Tests that the evaluation figures are written as valid PNG files."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from rpllearn.nav.drive import NavResult, goal_conditions, random_tasks, run_navigation
from rpllearn.nav.plots import plot_accuracy_time, plot_distribution, plot_trajectories
from rpllearn.nav.pursuit import pure_pursuit_approach
from rpllearn.nav.stats import summarize, time_deviation
from rpllearn.sim import PioneerParams, PioneerSim

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_png(path: Path) -> None:
    assert path.exists() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200


@pytest.fixture(scope="module")
def results() -> dict[str, NavResult]:
    params = PioneerParams()
    tasks = random_tasks(8, np.random.default_rng(0), params.field_x, params.field_y)
    out = {}
    for name, bez in (("bezier", True), ("direct", False)):
        sim = PioneerSim(8, params, np.random.default_rng(1))
        out[name] = run_navigation(
            sim,
            tasks,
            pure_pursuit_approach(),
            goal_conditions(tasks),
            max_steps=300,
            use_bezier=bez,
        )
    return out


def test_plot_trajectories(results: dict[str, NavResult], tmp_path: Path) -> None:
    # The lanes finish at different times, so the records are NaN-padded.
    assert np.isnan(results["bezier"].x).any()
    path = plot_trajectories(results, tmp_path / "fig7.png", n_show=4)
    assert path == tmp_path / "fig7.png"
    _check_png(path)


def test_plot_distribution(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    d, phi = rng.uniform(0, 1, 300), rng.uniform(-180, 180, 300)
    path = plot_distribution(d, phi, tmp_path / "sub" / "fig6.png", "d [m]", "phi [deg]", "exp")
    _check_png(path)


def test_plot_accuracy_time(results: dict[str, NavResult], tmp_path: Path) -> None:
    summaries = {k: summarize(k, r) for k, r in results.items()}
    path = plot_accuracy_time(summaries, time_deviation(results), tmp_path / "fig8.png")
    _check_png(path)
