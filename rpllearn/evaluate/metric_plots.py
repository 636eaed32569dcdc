"""Fig. 8 of the paper for any metrics: per routine a bar, its 95% interval and the median,
with the success rates first; and the least value a metric can take, where its intervals
are clipped."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.evaluate.stats import bounded_mean_interval, wilson_interval
from rpllearn.figure import CI, figure_legend, pyplot
from rpllearn.spec.expr.tree import Binary, Call, Expr, IfExp, Name, Num

__all__ = ["metric_floor", "metrics_figure"]


@dataclass(frozen=True)
class _Bars:
    """One panel of the metrics figure: per routine a bar, its interval and a median."""

    ylabel: str
    centre: list[float]
    lo: list[float]
    hi: list[float]
    median: list[float] | None
    ylim: tuple[float, float] | None = None


def metrics_figure(
    values: Mapping[str, Mapping[str, NDArray[np.float64]]],
    metrics: Sequence[tuple[str, str]],
    *,
    success: Mapping[str, tuple[int, int]] | None = None,
    floors: Mapping[str, float] | None = None,
    title: str = "",
) -> Any:
    """Fig. 8, for any metrics: per metric, every routine's mean over all tasks (a bar) with
    its 95% interval and the median (a dot); with ``success`` (routine -> (successes,
    tasks)), first the success rates with their Wilson intervals. ``values`` maps routine
    -> metric -> per-task values in the metric's unit; ``floors`` the least value a metric
    can take (see :func:`metric_floor`), where its intervals are clipped."""
    plt = pyplot()
    names = list(values)
    if not names or not metrics:
        raise ValueError("nothing to plot")
    panels = [_success_bars(success, names)] if success is not None else []
    floors = floors or {}
    panels += [_metric_bars(values, names, m, u, floors.get(m, -math.inf)) for m, u in metrics]
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(3.4 * len(panels) + 1.0, 4.4),
        squeeze=False,
        layout="constrained",
    )
    for ax, panel in zip(axes[0], panels, strict=True):
        _bar_panel(ax, names, panel)
    clipped = any(math.isfinite(floors.get(m, -math.inf)) for m, _ in metrics)
    figure_legend(
        fig, _metrics_key(success is not None, clipped), ncols=3 if len(panels) > 3 else 1
    )
    if title:
        fig.suptitle(title)
    return fig


def _success_bars(success: Mapping[str, tuple[int, int]], names: Sequence[str]) -> _Bars:
    """Success rates with Wilson 95% intervals, which stay in [0, 1]."""
    rates, lo, hi = [], [], []
    for name in names:
        k, n = success[name]
        a, b = wilson_interval(k, n)
        rates.append(k / n if n else math.nan)
        lo.append(a)
        hi.append(b)
    return _Bars(f"success rate [1]\nrate, Wilson {CI}", rates, lo, hi, None, (0.0, 1.05))


def _metric_bars(
    values: Mapping[str, Mapping[str, NDArray[np.float64]]],
    names: Sequence[str],
    metric: str,
    unit: str,
    floor: float,
) -> _Bars:
    """A metric's means with 95% Student-t intervals clipped at its least value, and its
    medians, over all tasks (failed ones scoring what they scored)."""
    means, lo, hi, medians = [], [], [], []
    for name in names:
        v = np.asarray(values[name][metric], np.float64)
        iv = bounded_mean_interval(v, lower=floor)
        means.append(iv.mean)
        lo.append(iv.lo)
        hi.append(iv.hi)
        finite = v[np.isfinite(v)]
        medians.append(float(np.median(finite)) if finite.size else math.nan)
    what = f"mean, {CI}" + (f" (>= {floor:g})" if math.isfinite(floor) else "")
    return _Bars(f"{metric} [{unit or '1'}]\n{what}", means, lo, hi, medians)


def _bar_panel(ax: Any, names: Sequence[str], bars: _Bars) -> None:
    """Bars with asymmetric error bars (an interval's ends, not a spread around the centre)
    and, for metrics, the medians as dots."""
    pos = np.arange(len(names))
    centre = np.asarray(bars.centre, np.float64)
    lo, hi = np.asarray(bars.lo, np.float64), np.asarray(bars.hi, np.float64)
    # An end a rounding error inside the centre (a Wilson bound of 0.9999999999999999 at
    # every task succeeded) is the centre.
    below = np.where(np.isfinite(lo), np.maximum(centre - lo, 0.0), 0.0)
    above = np.where(np.isfinite(hi), np.maximum(hi - centre, 0.0), 0.0)
    ax.bar(pos, np.nan_to_num(centre), color="tab:blue", alpha=0.75)
    ax.errorbar(pos, centre, yerr=[below, above], fmt="none", ecolor="k", capsize=4.0, lw=1.2)
    if bars.median is not None:
        ax.plot(pos, bars.median, "o", color="k", ms=4.5)
    ax.set_xticks(pos, names, rotation=20, ha="right")
    ax.set_ylabel(bars.ylabel)
    if bars.ylim is not None:
        ax.set_ylim(*bars.ylim)
    ax.grid(True, axis="y", lw=0.3)


def _metrics_key(rates: bool, clipped: bool) -> list[Any]:
    """What a bar, an error bar and a dot are."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    bar = "bar: mean over all tasks" + (" (success: rate)" if rates else "")
    ci = f"error bar: {CI} (" + ("success rate: Wilson; " if rates else "")
    ci += "means: Student t" + (", clipped to the metric's range)" if clipped else ")")
    return [
        Patch(color="tab:blue", alpha=0.75, label=bar),
        Line2D([], [], color="k", marker="_", ms=8.0, lw=1.2, label=ci),
        Line2D([], [], color="k", marker="o", ms=4.5, ls="none", label="median over all tasks"),
    ]


# -- the range of a metric ------------------------------------------------------------------

_NONNEGATIVE_CALLS = frozenset({"abs", "hypot", "sqrt", "exp", "acos", "min_travel_time"})
_NONNEGATIVE_NAMES = frozenset({"t", "time_limit"})


def metric_floor(*trees: Expr | None) -> float:
    """The least value a metric can take: 0 when its expression and its `on_failure`
    value (the trees given) are non-negative by their form (a distance, an absolute
    deviation, a time since the task started), else -inf (nothing known). Its intervals
    are clipped there, so that no error bar claims a negative distance."""
    known = [t for t in trees if t is not None]
    if known and len(known) == len(trees) and all(_nonnegative(t) for t in known):
        return 0.0
    return -math.inf


def _nonnegative(e: Expr) -> bool:
    """Whether an expression cannot be negative, by its form alone (conservative: False
    when unsure)."""
    match e:
        case Num(value=value):
            return value >= 0.0
        case Name(id=name):
            return name in _NONNEGATIVE_NAMES
        case Call(func=func, args=args):
            if func in _NONNEGATIVE_CALLS:
                return True
            if func in {"min", "initial", "final"}:
                return all(_nonnegative(a) for a in args)
            if func == "max":
                return any(_nonnegative(a) for a in args)
            return False
        case Binary(op="-", left=Name(id="t"), right=Name(id="t_start")):
            return True  # the time since the task started
        case Binary(op="**", left=base, right=Num(value=power)):
            return (power.is_integer() and power % 2 == 0) or _nonnegative(base)
        case Binary(op="+" | "*" | "/", left=left, right=right):
            return _nonnegative(left) and _nonnegative(right)
        case IfExp(body=body, orelse=orelse):
            return _nonnegative(body) and _nonnegative(orelse)
    return False
