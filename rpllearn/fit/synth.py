"""Logs simulated with known dynamics: the fit's test bench.

:func:`simulate_pioneer` drives :class:`rpllearn.sim.pioneer.PioneerSim` itself with random
piecewise-constant commands (held for a random number of cycles, sometimes a stop), so a fit
of its logs should give back its parameters. :func:`simulate_lag` gives dynamics the
simulator cannot express, a first-order lag of the velocities towards the saturated
targets, ``v' = (T_v - v) / tau`` (exactly discretised: ``v_{k+1} = v_k + (1 - exp(-dt/tau))
(T_v - v_k)``), with the simulator's latency, wheel noise and perception noise, so a fit of
its logs should say that the model does not fit. Both record, each cycle, the percept and
then the command given in response (the ``issued`` timing of :mod:`rpllearn.fit.logs`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rpllearn.angles import wrap_angle
from rpllearn.compiler.ir import ProjectIR
from rpllearn.fit.logs import PERCEPT_ROLES, Signals, bind_roles
from rpllearn.fit.model import arc_step, targets, wheels
from rpllearn.logio import LogKeys, RawExperience, RawStep, write_jsonl
from rpllearn.sim import PioneerParams, PioneerSim

__all__ = [
    "Trace",
    "experiences",
    "random_commands",
    "random_params",
    "simulate_lag",
    "simulate_pioneer",
    "write_log",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Trace(Signals):
    """Perceived quantities and the commands given, shape ``(steps, lanes)`` each, SI."""


def random_params(rng: np.random.Generator, base: PioneerParams) -> PioneerParams:
    """`base` with every fitted parameter drawn from a plausible range for a Pioneer."""
    return dataclasses.replace(
        base,
        max_trans_accel=float(rng.uniform(0.8, 2.5)),
        max_rot_accel=float(rng.uniform(3.0, 10.0)),
        max_wheel_speed=float(rng.uniform(0.8, 1.4)),
        latency_cycles=int(rng.integers(0, 4)),
        actuation_noise=float(rng.uniform(0.01, 0.05)),
        perception_noise_xy=float(rng.uniform(0.002, 0.01)),
        perception_noise_theta=float(rng.uniform(0.001, 0.005)),
        perception_noise_v=float(rng.uniform(0.002, 0.01)),
        perception_noise_omega=float(rng.uniform(0.003, 0.02)),
    )


def random_commands(
    rng: np.random.Generator,
    steps: int,
    lanes: int,
    max_v: float,
    max_omega: float,
    hold: tuple[int, int] = (3, 25),
    p_stop: float = 0.15,
) -> tuple[FloatArray, FloatArray]:
    """Piecewise-constant commands, uniform in ``±max_v``, ``±max_omega``, each held for
    ``hold`` cycles (uniform, inclusive); with probability ``p_stop`` a stop ``(0, 0)``."""
    c_v = np.empty((steps, lanes))
    c_w = np.empty((steps, lanes))
    for lane in range(lanes):
        k = 0
        while k < steps:
            n = int(rng.integers(hold[0], hold[1] + 1))
            stop = rng.random() < p_stop
            c_v[k : k + n, lane] = 0.0 if stop else rng.uniform(-max_v, max_v)
            c_w[k : k + n, lane] = 0.0 if stop else rng.uniform(-max_omega, max_omega)
            k += n
    return c_v, c_w


def _starts(
    rng: np.random.Generator, params: PioneerParams, lanes: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    (x0, x1), (y0, y1) = params.field_x, params.field_y
    return (
        rng.uniform(x0 / 2, x1 / 2, lanes),
        rng.uniform(y0 / 2, y1 / 2, lanes),
        rng.uniform(-math.pi, math.pi, lanes),
    )


def simulate_pioneer(
    params: PioneerParams, c_v: FloatArray, c_w: FloatArray, rng: np.random.Generator
) -> Trace:
    """Drive one PioneerSim lane per column of the commands, from rest, at random poses."""
    steps, lanes = c_v.shape
    sim = PioneerSim(lanes, params, rng)
    sim.reset(np.ones(lanes, np.bool_), *_starts(rng, params, lanes))
    rec = {q: np.empty((steps, lanes)) for q in PERCEPT_ROLES}
    for k in range(steps):
        p = sim.observe()
        for q, arr in rec.items():
            arr[k] = getattr(p, q)
        sim.step(c_v[k], c_w[k])
    t = np.repeat(np.arange(steps)[:, None] * params.control_cycle, lanes, axis=1)
    return Trace(t=t, cmd_v=c_v, cmd_omega=c_w, **rec)


def simulate_lag(
    params: PioneerParams,
    c_v: FloatArray,
    c_w: FloatArray,
    rng: np.random.Generator,
    tau: tuple[float, float] = (0.3, 0.15),
) -> Trace:
    """Like :func:`simulate_pioneer`, but the velocities follow a first-order lag with time
    constants ``tau`` (s; translation, rotation) instead of the acceleration limits."""
    steps, lanes = c_v.shape
    dt, b = params.control_cycle, params.wheel_base
    gain_v, gain_w = 1.0 - math.exp(-dt / tau[0]), 1.0 - math.exp(-dt / tau[1])
    x, y, th = _starts(rng, params, lanes)
    v, w = np.zeros(lanes), np.zeros(lanes)
    lat = params.latency_cycles
    rec = {q: np.empty((steps, lanes)) for q in PERCEPT_ROLES}
    sig = (
        params.perception_noise_xy,
        params.perception_noise_xy,
        params.perception_noise_theta,
        params.perception_noise_v,
        params.perception_noise_omega,
    )
    for k in range(steps):
        for arr, s, true in zip(rec.values(), sig, (x, y, th, v, w), strict=True):
            arr[k] = true + s * rng.standard_normal(lanes)
        wrap_angle(rec["theta"][k])
        j = k - lat
        a_v = c_v[j] if j >= 0 else np.zeros(lanes)
        a_w = c_w[j] if j >= 0 else np.zeros(lanes)
        t_v, t_w, _ = targets(a_v, a_w, params.max_wheel_speed, b)
        v1 = v + gain_v * (t_v - v)
        w1 = w + gain_w * (t_w - w)
        left, right = wheels(v1, w1, b)
        noise = 1.0 + params.actuation_noise * rng.standard_normal((2, lanes))
        left, right = left * noise[0], right * noise[1]
        v, w = (left + right) / 2.0, (right - left) / b
        x, y, th = arc_step(x, y, th, v, w, dt)
        wrap_angle(th)
    t = np.repeat(np.arange(steps)[:, None] * dt, lanes, axis=1)
    return Trace(t=t, cmd_v=c_v, cmd_omega=c_w, **rec)


def experiences(ir: ProjectIR, trace: Trace) -> list[RawExperience]:
    """One raw experience per lane, in the project's declared units (other variables of its
    vectors, such as a kick, are logged as 0)."""
    roles = bind_roles(ir)
    logged = {var: (role, factor) for role, (var, factor) in roles.items()}
    out = []
    for lane in range(trace.t.shape[1]):
        exp = RawExperience("fit_log", lane, "succeeded")
        for k in range(trace.t.shape[0]):

            def value(var: str, k: int = k, lane: int = lane) -> float:
                if var not in logged:
                    return 0.0
                role, factor = logged[var]
                return float(getattr(trace, role)[k, lane]) / factor

            exp.steps.append(
                RawStep(
                    float(trace.t[k, lane]),
                    {n: value(n) for n in ir.percept},
                    {n: value(n) for n in ir.control},
                )
            )
        out.append(exp)
    return out


def write_log(path: Path, ir: ProjectIR, exps: Sequence[RawExperience]) -> Path:
    """Write the experiences as JSON Lines (``rpllearn.logio.write_jsonl``)."""
    keys = LogKeys.of(ir.percept, ir.control)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(write_jsonl(e, keys) for e in exps), encoding="utf-8")
    return path
