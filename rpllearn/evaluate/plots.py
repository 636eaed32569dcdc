"""Figures of an evaluation, in the style of the paper (figs. 6, 7 and 8).

matplotlib is imported inside each function, with the non-interactive Agg backend, so that
importing :mod:`rpllearn.evaluate` stays cheap and no window is ever opened. Each function
writes one PNG and returns its path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.evaluate.episodes import Episodes
from rpllearn.evaluate.stats import mean_interval
from rpllearn.fileio import write_atomic

__all__ = ["plot_courses", "plot_distribution", "plot_metrics", "plot_trajectories"]

_DPI = 110


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, lambda fh: fig.savefig(fh, dpi=_DPI, format="png"))
    _pyplot().close(fig)
    return path


def plot_trajectories(
    results: Mapping[str, Episodes],
    path: Path,
    *,
    xy: tuple[str, str],
    heading: str | None,
    velocity: tuple[str, str] | None,
    goals: Sequence[tuple[float, float, float | None]],
    n_show: int = 6,
    velocity_scale: float = 0.35,
    every: int = 2,
) -> Path:
    """Fig. 7: one panel per routine with the first ``n_show`` tasks' courses.

    ``xy`` names the position variables, ``heading`` the orientation and ``velocity`` the
    (translational, rotational) velocity variables (SI traces). A path the routine followed
    (a Bezier curve) is drawn as small triangles; with a heading and velocities, the
    robot's course as short lines orthogonal to its heading, ``velocity_scale`` metres long
    per m/s, coloured by the rotational velocity (deg/s, one scale for all panels); else
    as a line. ``goals`` are the goal positions (and headings) of the tasks shown.
    """
    plt = _pyplot()
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    names = list(results)
    if not names:
        raise ValueError("no results to plot")
    norm = cmap = None
    if heading is not None and velocity is not None:
        omegas = [np.abs(r.trace[velocity[1]][:, :n_show]) for r in results.values()]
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
        k = min(n_show, res.n_recorded)
        _draw_path_and_goals(ax, res, goals[:k], k)
        x = res.trace[xy[0]][:, :k]
        y = res.trace[xy[1]][:, :k]
        if norm is not None and heading is not None and velocity is not None:
            ticks = _velocity_ticks(res, x, y, k, (heading, *velocity), every, velocity_scale)
            lines = LineCollection(ticks[0], cmap=cmap, norm=norm, linewidths=1.2)
            lines.set_array(ticks[1])
            ax.add_collection(lines)
        for lane in range(k):
            ax.plot(x[:, lane], y[:, lane], lw=0.5, color="0.2")
        ax.set_title(name)
        ax.set_xlabel(f"{xy[0]} [m]")
        ax.set_ylabel(f"{xy[1]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
    if norm is not None:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=axes[0].tolist(), label="rotational velocity [deg/s]", shrink=0.85)
    return _save(fig, path)


def plot_courses(
    results: Mapping[str, Episodes],
    path: Path,
    *,
    variables: Sequence[tuple[str, str, float]],
    goals: Mapping[str, NDArray[np.float64]],
    n_show: int = 6,
) -> Path:
    """The courses of the first ``n_show`` tasks over time: one row per variable ``(name,
    unit, si_factor)``, one column per routine; a goal bound to a variable is drawn dashed
    (``goals`` maps variable names to per-task goal values, SI)."""
    plt = _pyplot()
    names = list(results)
    if not names or not variables:
        raise ValueError("nothing to plot")
    fig, axes = plt.subplots(
        len(variables),
        len(names),
        figsize=(4.6 * len(names), 2.6 * len(variables)),
        squeeze=False,
        constrained_layout=True,
        sharex=True,
    )
    colors = plt.get_cmap("tab10")
    for col, name in enumerate(names):
        res = results[name]
        k = min(n_show, res.n_recorded)
        for row, (var, unit, factor) in enumerate(variables):
            ax = axes[row][col]
            trace = res.trace[var][:, :k] / factor
            t = np.arange(trace.shape[0]) * res.dt
            for lane in range(k):
                ax.plot(t, trace[:, lane], lw=0.9, color=colors(lane % 10))
                if var in goals:
                    ax.axhline(goals[var][lane] / factor, lw=0.7, ls="--", color=colors(lane % 10))
            if row == 0:
                ax.set_title(name)
            if col == 0:
                ax.set_ylabel(f"{var} [{unit or '1'}]")
            if row == len(variables) - 1:
                ax.set_xlabel("t [s]")
            ax.grid(True, lw=0.3)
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


def plot_metrics(
    values: Mapping[str, Mapping[str, NDArray[np.float64]]],
    metrics: Sequence[tuple[str, str]],
    path: Path,
) -> Path:
    """Fig. 8, for any metrics: per metric, the mean over all tasks of every routine with
    its 95% interval (bars) and the median (a dot). ``values`` maps routine -> metric ->
    per-task values in the metric's unit."""
    plt = _pyplot()
    names = list(values)
    if not names or not metrics:
        raise ValueError("nothing to plot")
    pos = np.arange(len(names))
    fig, axes = plt.subplots(
        1,
        len(metrics),
        figsize=(3.6 * len(metrics) + 1.0, 3.8),
        squeeze=False,
        constrained_layout=True,
    )
    for ax, (metric, unit) in zip(axes[0], metrics, strict=True):
        means: list[float] = []
        medians: list[float] = []
        err: list[list[float]] = [[], []]
        for name in names:
            iv = mean_interval(values[name][metric])
            means.append(iv.mean)
            err[0].append(iv.mean - iv.lo if math.isfinite(iv.lo) else 0.0)
            err[1].append(iv.hi - iv.mean if math.isfinite(iv.hi) else 0.0)
            v = values[name][metric]
            finite = v[np.isfinite(v)]
            medians.append(float(np.median(finite)) if finite.size else math.nan)
        ax.bar(pos, np.nan_to_num(means), yerr=err, capsize=4.0, color="tab:blue", alpha=0.8)
        ax.plot(pos, medians, "o", color="k", ms=4.0, label="median")
        ax.set_xticks(pos, names, rotation=20)
        ax.set_ylabel(f"{metric} [{unit or '1'}]")
        ax.set_title(f"{metric}: mean (95% CI), median")
    return _save(fig, path)


def _draw_path_and_goals(
    ax: Any, res: Episodes, goals: Sequence[tuple[float, float, float | None]], k: int
) -> None:
    """The path the routine followed (small triangles), the goal poses (arrows) or
    positions (crosses)."""
    if res.curves is not None:
        pts = res.curves[:k]
        step = max(1, pts.shape[1] // 25)
        ax.plot(
            pts[:, ::step, 0].ravel(),
            pts[:, ::step, 1].ravel(),
            "^",
            ms=3.0,
            color="0.45",
            ls="none",
        )
    for gx, gy, gth in goals[:k]:
        if gth is None:
            ax.plot([gx], [gy], "kx", ms=6.0)
        else:
            ax.quiver(
                [gx], [gy], [math.cos(gth)], [math.sin(gth)], color="k", scale=18.0, width=0.006
            )


def _velocity_ticks(
    res: Episodes,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    k: int,
    names: tuple[str, str, str],
    every: int,
    velocity_scale: float,
) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
    """Every `every`-th cycle's short line orthogonal to the heading, as long as the speed
    (`velocity_scale` m per m/s), and the rotational velocity (deg/s) that colours it."""
    sl = slice(None, None, every)
    th, v, w = (res.trace[n][sl, :k] for n in names)
    xs, ys = x[sl], y[sl]
    ok = np.isfinite(xs) & np.isfinite(ys) & np.isfinite(th) & np.isfinite(v)
    ok &= np.isfinite(w)
    half = 0.5 * velocity_scale * np.abs(v[ok])
    nx, ny = -np.sin(th[ok]), np.cos(th[ok])  # unit normal to the heading
    segs = np.stack(
        [
            np.stack([xs[ok] - half * nx, ys[ok] - half * ny], axis=-1),
            np.stack([xs[ok] + half * nx, ys[ok] + half * ny], axis=-1),
        ],
        axis=1,
    )  # (m, 2, 2)
    return list(segs), np.degrees(w[ok])
