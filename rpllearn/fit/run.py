"""Fit a project's robot to its logs: the estimate, its bootstrap uncertainty, the check.

The uncertainty of every parameter comes from a bootstrap over episodes: ``n_boot``
resamples (with a fixed seed) draw the resampling units (episodes; long ones in chunks of
:data:`rpllearn.fit.estimate.CHUNK` cycles, so that one long recorded stream still
resamples) with replacement, and the whole fit, the latency scan included, is redone on
each. A parameter's standard error is the standard deviation of its resampled values; its
interval is the fitted value ``± INTERVAL_SE`` standard errors, widened where needed to
hold the resamples' central 95 %. ``INTERVAL_SE`` is 2.5 rather than 2 because on simulated
logs the bootstrap's standard errors run up to about 10 % below the estimates' actual
spread (``experiments/fit_coverage.py`` measures how often the interval holds the truth).
The latency's interval is the resamples' central 95 %.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.fit.check import ModelCheck, check_model
from rpllearn.fit.estimate import (
    MIN_CYCLES_PER_LIMIT,
    PARAMETERS,
    Estimate,
    Transitions,
    fit,
    noise_covariance,
    pose_residuals,
    residuals,
    transitions,
)
from rpllearn.fit.logs import CommandTiming, FitError, LogSet, read_logs
from rpllearn.runtime.binding import pioneer_params
from rpllearn.sim import PioneerParams

__all__ = [
    "INTERVAL_SE",
    "FitResult",
    "ParameterFit",
    "QuantityResidual",
    "fit_logs",
    "fit_robot",
    "fitted_params",
]

FloatArray = NDArray[np.float64]

INTERVAL_SE = 2.5  # the interval's half-width in bootstrap standard errors (at least)
_LIMITS = {  # the cycles each limit is estimated on, and what they are
    "max_trans_accel": ("n_accel_v", "acceleration-limited cycles"),
    "max_rot_accel": ("n_accel_w", "acceleration-limited cycles"),
    "max_wheel_speed": ("n_saturated", "cycles with saturated wheels"),
}


@dataclass(frozen=True)
class ParameterFit:
    """One fitted parameter (SI; the latency in cycles) with its uncertainty."""

    name: str
    value: float
    se: float  # bootstrap standard error
    low: float  # the interval
    high: float
    current: float  # the project's value
    identified: bool  # False: the logs do not determine it; `value` is the project's
    note: str


@dataclass(frozen=True)
class QuantityResidual:
    """The residual of one quantity against the model, and what its noise model expects."""

    quantity: str
    unit: str  # SI
    rms: float
    expected: float  # the RMS the fitted noise implies
    n: int


@dataclass(frozen=True)
class FitResult:
    """Everything the fit found; the report and the Robot document are written from it."""

    logs: LogSet
    wheel_base: float
    estimate: Estimate
    parameters: dict[str, ParameterFit]
    latency_share: float  # share of the resamples that chose the fitted latency
    residuals: tuple[QuantityResidual, ...]
    check: ModelCheck
    n_boot: int
    seed: int
    n_units: int
    boot: dict[str, FloatArray]  # the resampled values of every parameter


def fit_robot(
    ir: ProjectIR,
    log_paths: Sequence[Path],
    *,
    command_timing: CommandTiming = "issued",
    n_boot: int = 200,
    seed: int = 0,
) -> FitResult:
    """Read the logs of project `ir` and fit its robot to them."""
    if ir.robot.trans_command != "velocity" or ir.robot.rot_command != "velocity":
        raise FitError(
            "fit-robot fits velocity commands; this project's Robot declares acceleration "
            "commands (trans_command/rot_command)"
        )
    logs = read_logs(ir, log_paths, command_timing=command_timing)
    return fit_logs(ir, logs, n_boot=n_boot, seed=seed)


def fit_logs(ir: ProjectIR, logs: LogSet, *, n_boot: int = 200, seed: int = 0) -> FitResult:
    """Fit, bootstrap and check; `ir` gives the wheel base and the current parameters."""
    tr = transitions(logs, ir.robot.wheel_base)
    est = fit(tr, np.ones(tr.n_units))
    boot = _bootstrap(tr, est, n_boot, seed)
    current = pioneer_params(ir)
    params = {name: _parameter(name, est, boot[name], current) for name in PARAMETERS}
    res = residuals(tr, est.latency, est.limits)
    share = float(np.mean(boot["latency_cycles"] == est.latency)) if n_boot else 1.0
    return FitResult(
        logs=logs,
        wheel_base=ir.robot.wheel_base,
        estimate=est,
        parameters=params,
        latency_share=share,
        residuals=_residual_summary(tr, est),
        check=check_model(tr, res),
        n_boot=n_boot,
        seed=seed,
        n_units=tr.n_units,
        boot=boot,
    )


def _bootstrap(tr: Transitions, est: Estimate, n_boot: int, seed: int) -> dict[str, FloatArray]:
    """Every parameter refitted on `n_boot` resamples of the units."""
    rng = np.random.default_rng(seed)
    out = {name: np.empty(n_boot) for name in PARAMETERS}
    for b in range(n_boot):
        counts = np.bincount(rng.integers(0, tr.n_units, tr.n_units), minlength=tr.n_units)
        again = fit(tr, counts.astype(np.float64), start=est)
        for name in PARAMETERS:
            out[name][b] = again.values[name]
    return out


def _parameter(name: str, est: Estimate, boot: FloatArray, current: PioneerParams) -> ParameterFit:
    """The estimate of one parameter with its standard error and interval."""
    value = est.values[name]
    now = float(getattr(current, name))
    if name == "latency_cycles":
        lo, hi = np.percentile(boot, [2.5, 97.5]) if len(boot) else (value, value)
        share = float(np.mean(boot == value)) if len(boot) else 1.0
        se = float(np.std(boot, ddof=1)) if len(boot) > 1 else 0.0
        note = f"{share:.0%} of the resamples chose it"
        return ParameterFit(name, value, se, float(lo), float(hi), now, True, note)
    if name in _LIMITS:
        count, what = _LIMITS[name]
        n = getattr(est.chosen, count)
        if n < MIN_CYCLES_PER_LIMIT:
            note = f"not identified (only {n} {what}); the project's value is kept"
            return ParameterFit(name, now, math.nan, math.nan, math.nan, now, False, note)
        note = f"from {n} {what}"
    else:
        note = ""
    se = float(np.std(boot, ddof=1)) if len(boot) > 1 else math.nan
    lo, hi = value - INTERVAL_SE * se, value + INTERVAL_SE * se
    if len(boot) > 1:
        q_lo, q_hi = np.percentile(boot, [2.5, 97.5])
        lo, hi = min(lo, float(q_lo)), max(hi, float(q_hi))
    return ParameterFit(name, value, se, max(lo, 0.0), hi, now, True, note)


def _residual_summary(tr: Transitions, est: Estimate) -> tuple[QuantityResidual, ...]:
    """RMS residual per quantity against the RMS the fitted noise model expects."""
    val = est.values
    res = residuals(tr, est.latency, est.limits)
    var = (
        val["actuation_noise"] ** 2,
        val["perception_noise_v"] ** 2,
        val["perception_noise_omega"] ** 2,
    )
    s11, _, s22 = noise_covariance(res, var, tr.wheel_base)
    pose = pose_residuals(tr)
    dt2 = tr.dt**2
    sxy, sth = val["perception_noise_xy"] ** 2, val["perception_noise_theta"] ** 2
    sv, sw = var[1], var[2]
    along = (dt2 * sv + float(np.mean(pose.chord**2)) * (sth + dt2 * sw / 4.0)) / 2.0

    def rms(a: FloatArray) -> float:
        return float(np.sqrt(np.mean(a**2)))

    n, m = len(res.r_v), len(pose.r_x)
    return (
        QuantityResidual("v", "m/s", rms(res.r_v), float(np.sqrt(np.mean(s11))), n),
        QuantityResidual("omega", "rad/s", rms(res.r_w), float(np.sqrt(np.mean(s22))), n),
        QuantityResidual("x", "m", rms(pose.r_x), math.sqrt(2 * sxy + along), m),
        QuantityResidual("y", "m", rms(pose.r_y), math.sqrt(2 * sxy + along), m),
        QuantityResidual("theta", "rad", rms(pose.r_theta), math.sqrt(2 * sth + dt2 * sw), m),
    )


def fitted_params(result: FitResult, current: PioneerParams) -> PioneerParams:
    """The simulator's parameters with the fitted ones in place of `current`'s."""
    p = {name: fit.value for name, fit in result.parameters.items()}
    return dataclasses.replace(
        current,
        control_cycle=result.logs.dt,
        latency_cycles=int(p["latency_cycles"]),
        max_trans_accel=p["max_trans_accel"],
        max_rot_accel=p["max_rot_accel"],
        max_wheel_speed=p["max_wheel_speed"],
        actuation_noise=p["actuation_noise"],
        perception_noise_xy=p["perception_noise_xy"],
        perception_noise_theta=p["perception_noise_theta"],
        perception_noise_v=p["perception_noise_v"],
        perception_noise_omega=p["perception_noise_omega"],
    )
