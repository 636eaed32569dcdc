"""Statistics of an evaluation that hide nothing: every task counts, failures included.

- :func:`wilson_interval`: a success rate's 95% interval, sensible at 0 and n successes.
- :func:`summary`: a metric's mean and median over all tasks (failed tasks score what they
  scored), and, labelled, over the successful ones.
- :func:`paired_difference`: routine a minus routine b on the same tasks, the mean
  difference with a 95% Student-t interval.
- :func:`bounded_mean_interval`: a mean's 95% interval kept inside the range the values
  can take (a distance, an angle deviation or a time is never negative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Interval",
    "bounded_mean_interval",
    "mean_interval",
    "paired_difference",
    "summary",
    "t_quantile",
    "wilson_interval",
]

# Two-sided 95% quantiles t_{0.975} of Student's t for 1..30 degrees of freedom.
_T975 = (
    12.706204736174707, 4.302652729749464, 3.182446305284263, 2.7764451051977934,
    2.5705818356363146, 2.4469118511449692, 2.3646242515927844, 2.306004135204166,
    2.262157162798205, 2.2281388519862744, 2.200985160082949, 2.1788128296634177,
    2.1603686564610127, 2.1447866879169273, 2.131449545559323, 2.1199052992210112,
    2.1098155778331806, 2.10092204024096, 2.093024054408263, 2.085963447265837,
    2.079613844727662, 2.0738730679040147, 2.0686576104190406, 2.0638985616280205,
    2.0595385527532946, 2.055529438642871, 2.0518305164802833, 2.048407141795244,
    2.045229642132703, 2.0422724563012373,
)  # fmt: skip
_Z975 = 1.959963984540054


def t_quantile(df: int) -> float:
    """The 97.5% quantile of Student's t with `df` degrees of freedom (for 95% intervals).

    Exact (tabulated) up to 30 degrees of freedom; beyond, the Cornish-Fisher expansion
    around the normal quantile, accurate to about 1e-5 there.
    """
    if df < 1:
        raise ValueError(f"need df >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975
    return (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
    )


def wilson_interval(successes: int, n: int, z: float = _Z975) -> tuple[float, float]:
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


@dataclass(frozen=True)
class Interval:
    """A mean with its 95% interval over `n` values (NaN bounds below two values)."""

    mean: float
    lo: float
    hi: float
    n: int

    @property
    def excludes_zero(self) -> bool:
        """Whether the interval lies wholly on one side of 0."""
        return bool(self.lo > 0.0 or self.hi < 0.0)


def _finite(values: ArrayLike) -> NDArray[np.float64]:
    v = np.asarray(values, np.float64).ravel()
    out: NDArray[np.float64] = v[np.isfinite(v)]
    return out


def mean_interval(values: ArrayLike) -> Interval:
    """The mean of the finite values with a 95% Student-t interval."""
    v = _finite(values)
    n = int(v.size)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = float(v.mean())
    if n < 2:
        return Interval(mean, math.nan, math.nan, n)
    half = t_quantile(n - 1) * float(v.std(ddof=1)) / math.sqrt(n)
    return Interval(mean, mean - half, mean + half, n)


def bounded_mean_interval(
    values: ArrayLike, lower: float = -math.inf, upper: float = math.inf
) -> Interval:
    """The mean of the finite values with its 95% Student-t interval clipped to the range
    ``[lower, upper]`` the values can take.

    The mean of values in a range lies in it, so the clipped interval holds the true mean
    whenever the unclipped one does (its coverage is no lower) and, unlike the symmetric
    one, never claims impossible values: a small mean of a non-negative metric gets an
    asymmetric interval ending at 0.
    """
    if lower > upper:
        raise ValueError(f"need lower <= upper, got [{lower}, {upper}]")
    iv = mean_interval(values)
    if iv.n < 2:
        return iv
    lo = min(max(iv.lo, lower), upper)
    hi = max(min(iv.hi, upper), lower)
    return Interval(iv.mean, lo, hi, iv.n)


def paired_difference(
    a: ArrayLike, b: ArrayLike, within: tuple[float, float] = (-math.inf, math.inf)
) -> Interval:
    """Routine a minus routine b, task by task (both arrays over the same tasks), over the
    tasks where both values are finite: the mean difference with its 95% interval, clipped
    to the differences possible when every value lies `within` a range (success, 0 or 1:
    from -1 to 1)."""
    x = np.asarray(a, np.float64).ravel()
    y = np.asarray(b, np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"paired values need the same tasks: {x.size} != {y.size}")
    lo, hi = within
    return bounded_mean_interval(x - y, lo - hi, hi - lo)


def summary(values: ArrayLike, succeeded: ArrayLike) -> dict[str, float]:
    """Mean and median over all tasks, and (labelled `_succeeded`) over the successful ones.

    Non-finite values (a simulator failure) are left out and counted in `n_missing`.
    """
    v = np.asarray(values, np.float64).ravel()
    ok = np.asarray(succeeded, np.bool_).ravel()
    if v.shape != ok.shape:
        raise ValueError(f"{v.size} values for {ok.size} tasks")
    every = _finite(v)
    won = _finite(v[ok])

    def stat(x: NDArray[np.float64], fn: str) -> float:
        return float(getattr(np, fn)(x)) if x.size else math.nan

    return {
        "mean": stat(every, "mean"),
        "median": stat(every, "median"),
        "mean_succeeded": stat(won, "mean"),
        "median_succeeded": stat(won, "median"),
        "n_missing": float(v.size - every.size),
    }
