"""What every figure of rpllearn shares: matplotlib on demand (the Agg backend, so that no
window is ever opened and importing rpllearn stays cheap), an atomic PNG writer, one legend
below the panels and one range for panels that compare."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rpllearn.errors import RpllearnError
from rpllearn.fileio import write_atomic

__all__ = ["CI", "figure_legend", "pyplot", "save_figure", "share_limits"]

DPI = 110
CI = "95% CI"


def pyplot() -> Any:
    """matplotlib.pyplot with the non-interactive Agg backend; a clear error without it."""
    try:
        import matplotlib
    except ImportError as exc:  # the core install has no matplotlib
        raise RpllearnError("plots need matplotlib: pip install 'rpllearn[plots]'") from exc

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path) -> Path:
    """Write a figure as a PNG at `path` (atomically: a reader never sees half a file),
    close it and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        write_atomic(path, lambda fh: fig.savefig(fh, dpi=DPI, format="png"))
    finally:
        pyplot().close(fig)
    return path


def figure_legend(fig: Any, handles: Sequence[Any], ncols: int, title: str | None = None) -> None:
    """One legend for the whole figure, below its panels, so that no panel is covered."""
    fig.legend(
        handles=list(handles),
        loc="outside lower center",
        ncols=max(1, min(ncols, len(handles))),
        fontsize="small",
        title=title,
        title_fontsize="small",
        frameon=False,
    )


def share_limits(axes: Sequence[Any], equal: bool) -> float:
    """One x and one y range for every panel, the union of what they draw with a margin
    (arrows and ticks reach past their data points), so that routines compare at a glance;
    with `equal`, a unit is as long across as up. Returns the ranges' height / width."""
    boxes = [ax.dataLim for ax in axes if np.isfinite(ax.dataLim.get_points()).all()]
    if not boxes:
        return 1.0
    x0, x1 = min(b.x0 for b in boxes), max(b.x1 for b in boxes)
    y0, y1 = min(b.y0 for b in boxes), max(b.y1 for b in boxes)
    pad = 0.08 * max(x1 - x0, y1 - y0) or 0.5
    for ax in axes:
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(y0 - pad, y1 + pad)
        if equal:
            ax.set_aspect("equal", adjustable="box")
    return float((y1 - y0 + 2 * pad) / (x1 - x0 + 2 * pad))
