"""Figures of the navigation evaluation in the style of the paper (figs. 6, 7 and 8).

matplotlib is imported inside each function, with the non-interactive Agg backend, so that
importing :mod:`rpllearn.nav` stays cheap and no window is ever opened. Each function writes
one PNG and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from rpllearn.nav.bezier import sample
from rpllearn.nav.drive import NavResult

__all__ = ["plot_accuracy_time", "plot_distribution", "plot_trajectories"]

_DPI = 110


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    _pyplot().close(fig)
    return path


def plot_trajectories(
    results: Mapping[str, NavResult],
    path: Path,
    *,
    n_show: int = 6,
    velocity_scale: float = 0.35,
    every: int = 2,
) -> Path:
    """Fig. 7: one panel per routine with the first ``n_show`` tasks' courses.

    The Bezier curve to follow is drawn as small triangles; the robot's course as short
    lines orthogonal to its heading, ``velocity_scale`` metres long per m/s of translational
    velocity, coloured by the rotational velocity (deg/s, one colour scale for all panels).
    Every ``every``-th control cycle is drawn so that the lines do not overlap.
    """
    plt = _pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    names = list(results)
    if not names:
        raise ValueError("no results to plot")
    omegas = [np.abs(r.omega[:, :n_show]) for r in results.values()]
    finite = [o[np.isfinite(o)] for o in omegas]
    w_max = max((float(f.max()) for f in finite if f.size), default=1.0)
    w_lim = max(math.degrees(w_max), 1.0)
    norm = Normalize(-w_lim, w_lim)
    cmap = plt.get_cmap("coolwarm")

    fig, axes = plt.subplots(
        1, len(names), figsize=(5.0 * len(names), 4.6), squeeze=False, constrained_layout=True
    )
    for ax, name in zip(axes[0], names, strict=True):
        res = results[name]
        k = min(n_show, res.n)
        curve = sample(res.paths, 25)[:k]  # (k, 25, 2)
        ax.plot(
            curve[:, :, 0].ravel(), curve[:, :, 1].ravel(), "^", ms=3.0, color="0.45", ls="none"
        )
        goal = res.tasks.goal[:k]
        ax.quiver(
            goal[:, 0],
            goal[:, 1],
            np.cos(goal[:, 2]),
            np.sin(goal[:, 2]),
            color="k",
            scale=18.0,
            width=0.006,
        )
        x = res.x[::every, :k]
        y = res.y[::every, :k]
        th = res.theta[::every, :k]
        v = res.v[::every, :k]
        w = res.omega[::every, :k]
        ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(th) & np.isfinite(v) & np.isfinite(w)
        half = 0.5 * velocity_scale * np.abs(v[ok])
        nx, ny = -np.sin(th[ok]), np.cos(th[ok])  # unit normal to the heading
        segs = np.stack(
            [
                np.stack([x[ok] - half * nx, y[ok] - half * ny], axis=-1),
                np.stack([x[ok] + half * nx, y[ok] + half * ny], axis=-1),
            ],
            axis=1,
        )  # (m, 2, 2)
        lines = LineCollection(list(segs), cmap=cmap, norm=norm, linewidths=1.2)
        lines.set_array(np.degrees(w[ok]))
        ax.add_collection(lines)
        for lane in range(k):
            ax.plot(res.x[:, lane], res.y[:, lane], lw=0.5, color="0.2")
        ax.set_title(name)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes[0].tolist(), label="rotational velocity [deg/s]", shrink=0.85)
    return _save(fig, path)


def plot_distribution(
    x: ArrayLike, y: ArrayLike, path: Path, xlabel: str, ylabel: str, title: str
) -> Path:
    """Fig. 6: a scatter plot, e.g. of abstract experiences (``d`` against ``phi``)."""
    plt = _pyplot()
    xs = np.asarray(x, dtype=np.float64).ravel()
    ys = np.asarray(y, dtype=np.float64).ravel()
    if xs.shape != ys.shape:
        raise ValueError(f"x and y differ in size: {xs.size} != {ys.size}")
    fig, ax = plt.subplots(figsize=(5.5, 4.5), constrained_layout=True)
    ax.scatter(xs, ys, s=6.0, alpha=0.7, linewidths=0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, lw=0.3)
    return _save(fig, path)


def plot_accuracy_time(
    summaries: Mapping[str, Mapping[str, Any]],
    deviations: Mapping[str, float],
    path: Path,
) -> Path:
    """Fig. 8: (a) goal-angle deviation per routine, (b) time deviation from the average.

    ``summaries`` maps routine names to :func:`~rpllearn.nav.stats.summarize` dicts (bars
    ``angle_error_mean_deg`` with ``angle_error_std_deg`` error bars); ``deviations`` maps
    them to :func:`~rpllearn.nav.stats.time_deviation` values (s, higher = less time).
    """
    plt = _pyplot()
    names = list(summaries)
    pos = np.arange(len(names))
    mean = [float(summaries[k]["angle_error_mean_deg"]) for k in names]
    std = [float(summaries[k]["angle_error_std_deg"]) for k in names]
    dev = [float(deviations.get(k, math.nan)) for k in names]
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(9.0, 4.0), constrained_layout=True)
    ax_a.bar(pos, np.nan_to_num(mean), yerr=np.nan_to_num(std), capsize=4.0, color="tab:blue")
    ax_a.set_xticks(pos, names)
    ax_a.set_ylabel("goal angle deviation [deg]")
    ax_a.set_title("(a) accuracy")
    colors = ["tab:green" if d >= 0 else "tab:red" for d in np.nan_to_num(dev)]
    ax_b.bar(pos, np.nan_to_num(dev), color=colors)
    ax_b.axhline(0.0, color="k", lw=0.8)
    ax_b.set_xticks(pos, names)
    ax_b.set_ylabel("deviation from average time [s]")
    ax_b.set_title("(b) speed (higher = less time)")
    return _save(fig, path)
