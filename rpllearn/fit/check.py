"""The model check: do the residuals look like the noise the model says they are?

When the simulator's model holds, the one-step residuals of the velocities are noise: the
wheel noise of the cycle and the perception noise of the velocities, independent from one
cycle to the next (but for a weak negative correlation through the perceived ``v_k`` an
acceleration-limited prediction starts from) and unrelated to the command. Dynamics the
model cannot express (a first-order lag, a drag, a dead band) leave structure behind:

* **Runs test** (Wald-Wolfowitz) on the signs of the residuals of ``v`` and of ``omega``, in
  time order within each episode, pooled over episodes: residuals that stay on one side for
  cycles on end give far fewer runs than ``E[R] = 1 + 2 n+ n- / n`` (``z < RUNS_Z``).
* **Command error**: the residual regressed on the change the command asks for, ``T - v_k``,
  separately on the acceleration-limited cycles (the model says the change is ``±A dt``
  whatever the target) and on the others (it says the target is reached): a slope far from
  0, ``|z| > SLOPE_Z`` with standard errors clustered by resampling unit, is structure.

Either failing means the fitted numbers describe the logs badly, whatever their bootstrap
intervals say. The thresholds are far out in the tails (a false alarm on logs of the model
itself is very rare); the logs of a first-order lag miss them by orders of magnitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpllearn.fit.estimate import Residuals, Transitions

__all__ = ["RUNS_Z", "SLOPE_Z", "ModelCheck", "check_model"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

RUNS_Z = -5.0  # fewer runs than this many standard deviations below their expectation
SLOPE_Z = 6.0  # a slope on the command error this many standard errors away from 0


@dataclass(frozen=True)
class Statistic:
    """One test statistic of the check."""

    name: str
    value: float  # the z score
    threshold: str  # e.g. "< -5"
    failed: bool
    meaning: str


@dataclass(frozen=True)
class ModelCheck:
    """The statistics and the verdict."""

    statistics: tuple[Statistic, ...]

    @property
    def fits(self) -> bool:
        """Whether no statistic shows structure the model cannot explain."""
        return not any(s.failed for s in self.statistics)

    def summary(self) -> str:
        """One line: the verdict and the failing statistics."""
        if self.fits:
            return "the simulator's model fits the logs (no structure left in the residuals)"
        bad = [s for s in self.statistics if s.failed]
        meanings = "; ".join(dict.fromkeys(s.meaning for s in bad))
        scores = ", ".join(f"{s.name} z = {s.value:+.1f}" for s in bad)
        return (
            f"THE SIMULATOR'S MODEL DOES NOT FIT THE LOGS: {meanings} ({len(bad)} of "
            f"{len(self.statistics)} statistics: {scores})"
        )


def check_model(tr: Transitions, res: Residuals) -> ModelCheck:
    """The runs tests and the command-error slopes of the residuals at the chosen fit."""
    stats = []
    for name, r in (("v", res.r_v), ("omega", res.r_w)):
        z = runs_z(r, tr.episode)
        stats.append(
            Statistic(
                f"runs of the {name} residuals",
                z,
                f"z < {RUNS_Z:g}",
                z < RUNS_Z,
                "residuals stay on one side for cycles on end",
            )
        )
    for name, r, err, c in (
        ("v", res.r_v, res.error_v, res.c_v),
        ("omega", res.r_w, res.error_w, res.c_w),
    ):
        for limited, what in ((True, "acceleration-limited"), (False, "other")):
            mask = (c > 1.5) == limited
            z = slope_z(r[mask], err[mask], tr.unit[mask])
            stats.append(
                Statistic(
                    f"{name} residual ~ command error, {what} cycles",
                    z,
                    f"abs(z) > {SLOPE_Z:g}",
                    abs(z) > SLOPE_Z,
                    "the residual depends on how far the command asks to go",
                )
            )
    return ModelCheck(tuple(stats))


def runs_z(r: FloatArray, episode: IntArray) -> float:
    """The pooled Wald-Wolfowitz z score of the residual signs (zeros left out)."""
    runs = expected = variance = 0.0
    for e in np.unique(episode):
        s = np.sign(r[episode == e])
        s = s[s != 0]
        n_pos, n_neg = float(np.sum(s > 0)), float(np.sum(s < 0))
        n = n_pos + n_neg
        if n_pos == 0 or n_neg == 0:
            continue
        runs += 1.0 + float(np.sum(s[1:] != s[:-1]))
        expected += 1.0 + 2.0 * n_pos * n_neg / n
        variance += 2.0 * n_pos * n_neg * (2.0 * n_pos * n_neg - n) / (n * n * (n - 1.0))
    return (runs - expected) / math.sqrt(variance) if variance > 0 else 0.0


def slope_z(r: FloatArray, x: FloatArray, unit: IntArray) -> float:
    """The z score of the least-squares slope of ``r`` on ``x`` (with an intercept), with a
    standard error clustered by unit (the sandwich estimator)."""
    if len(r) < 10:
        return 0.0
    xc = x - x.mean()
    sxx = float(np.sum(xc * xc))
    if sxx <= 0.0:
        return 0.0
    slope = float(np.sum(xc * r)) / sxx
    u = (r - r.mean()) - slope * xc
    per_unit = np.bincount(unit, weights=xc * u)
    se = math.sqrt(float(np.sum(per_unit**2))) / sxx
    return slope / se if se > 0 else 0.0
