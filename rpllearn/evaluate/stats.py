"""Accuracy and speed of navigation routines (paper sec. 4, fig. 8).

:func:`summarize` condenses one :class:`~rpllearn.nav.drive.NavResult` (success rate with a
Wilson 95% interval, final position error, goal-angle deviation, time to goal);
:func:`time_deviation` compares routines run on the same tasks the way fig. 8b does: the
deviation of each routine's time from the average time of all routines, positive when the
routine is faster ("higher values denote less time").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpllearn.nav.drive import NavResult

__all__ = ["summarize", "time_deviation", "wilson_interval"]


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval ``(lo, hi)`` for a success probability from ``successes`` of ``n``.

    Unlike the normal approximation it stays inside [0, 1] and is sensible at 0 or ``n``
    successes, which small evaluation batches produce. ``n == 0`` gives ``(0.0, 1.0)``.
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    center = (p + z2 / (2.0 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    # Clip rounding noise at the ends (e.g. 0 successes gives lo = 1e-17).
    return max(0.0, center - half), min(1.0, center + half)


def _stat(values: NDArray[np.float64], fn: str) -> float:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return math.nan
    return float(getattr(np, fn)(v))


def summarize(name: str, result: NavResult) -> dict[str, float | int | str]:
    """Summary of one routine's run, as a flat dict (one row of a results table).

    Keys: ``name``, ``n``, ``successes``, ``success_rate``, ``success_ci_lo``,
    ``success_ci_hi`` (Wilson 95%), ``xy_error_mean``, ``xy_error_median``, ``xy_error_std``
    (m, final position error over all tasks), ``angle_error_mean_deg``,
    ``angle_error_std_deg`` (final goal-angle deviation over successful tasks, fig. 8a),
    ``time_mean``, ``time_median`` (s, over successful tasks). Statistics over no tasks are
    NaN.
    """
    n = result.n
    k = int(result.success.sum())
    lo, hi = wilson_interval(k, n)
    angle_deg = np.degrees(np.where(result.success, result.final_angle_error, np.nan))
    return {
        "name": name,
        "n": n,
        "successes": k,
        "success_rate": k / n if n else math.nan,
        "success_ci_lo": lo,
        "success_ci_hi": hi,
        "xy_error_mean": _stat(result.final_xy_error, "mean"),
        "xy_error_median": _stat(result.final_xy_error, "median"),
        "xy_error_std": _stat(result.final_xy_error, "std"),
        "angle_error_mean_deg": _stat(angle_deg, "mean"),
        "angle_error_std_deg": _stat(angle_deg, "std"),
        "time_mean": _stat(result.time, "mean"),
        "time_median": _stat(result.time, "median"),
    }


def time_deviation(results: dict[str, NavResult]) -> dict[str, float]:
    """Per routine, the mean deviation of its time from the routines' average (fig. 8b).

    Only tasks that every routine completed count: for each such task the average time of
    all routines minus the routine's own time, averaged over those tasks. Positive means
    faster than average; the values sum to zero. NaN for every routine if no task was
    completed by all of them. All results must be over the same tasks.
    """
    if not results:
        return {}
    names = list(results)
    ns = {results[k].n for k in names}
    if len(ns) != 1:
        raise ValueError(f"results cover different numbers of tasks: {sorted(ns)}")
    times = np.stack([results[k].time for k in names])  # (routines, n) s
    common = np.all(np.isfinite(times), axis=0)  # (n,)
    if not common.any():
        return {k: math.nan for k in names}
    t = times[:, common]
    dev = t.mean(axis=0, keepdims=True) - t  # (routines, tasks)
    return {k: float(d) for k, d in zip(names, dev.mean(axis=1), strict=True)}
