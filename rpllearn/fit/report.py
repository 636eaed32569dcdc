"""What `rpllearn fit-robot` writes: the Robot document and the fit report beside it.

``robot.yaml`` (``--out``) is a ``Robot`` document in the units of the project's own, with
the fitted parameters and, as YAML comments, the logs, the model check's verdict, the
residuals and every parameter's uncertainty. Beside it, ``robot.fit.md``, ``robot.fit.json``
and ``robot.fit.png``: the same in full, the latency scan, the model check's statistics and
a plot of logged against simulated velocities (the logged commands replayed open loop
through :class:`rpllearn.sim.pioneer.PioneerSim`, without noise, from each episode's first
percept, with the fitted and with the project's current parameters).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from rpllearn.figure import pyplot, save_figure
from rpllearn.fit.logs import Episode
from rpllearn.fit.run import FitResult, ParameterFit, fitted_params
from rpllearn.sim import PioneerParams, PioneerSim
from rpllearn.spec import models as m
from rpllearn.spec.units import parse_unit, si_factor

__all__ = ["robot_document", "summary_lines", "write_fit"]

FloatArray = NDArray[np.float64]

#: The Robot document's field of each fitted parameter.
ROBOT_FIELDS = {
    "latency_cycles": "command_latency",
    "max_trans_accel": "max_trans_accel",
    "max_rot_accel": "max_rot_accel",
    "max_wheel_speed": "max_wheel_speed",
    "actuation_noise": "actuation_noise",
    "perception_noise_xy": "perception_noise_xy",
    "perception_noise_theta": "perception_noise_theta",
    "perception_noise_v": "perception_noise_v",
    "perception_noise_omega": "perception_noise_omega",
}
_NUMBER = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*(.*?)\s*$")
_PLOTTED_EPISODES = 3
_PLOTTED_STEPS = 150


def write_fit(
    result: FitResult, robot: m.Robot | None, current: PioneerParams, out: Path
) -> list[Path]:
    """Write the Robot document to `out` and the report beside it; the paths written."""
    robot = robot or m.Robot(kind="Robot", name="pioneer_default")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(robot_document(result, robot), encoding="utf-8")
    png = _plot(result, current, out.with_suffix(".fit.png"))
    md = out.with_suffix(".fit.md")
    md.write_text(_markdown(result, robot, png.name), encoding="utf-8")
    js = out.with_suffix(".fit.json")
    js.write_text(json.dumps(_json(result, robot), indent=2) + "\n", encoding="utf-8")
    return [out, md, js, png]


def summary_lines(result: FitResult, robot: m.Robot | None) -> list[str]:
    """The fitted parameters, one line each, for a terminal."""
    robot = robot or m.Robot(kind="Robot", name="pioneer_default")
    units = _Units(robot, result.logs.dt)
    out = [f"control_cycle: {_fmt(result.logs.dt)} s (from the time stamps)"]
    for name, p in result.parameters.items():
        now = f"{_fmt(units.value(name, p.current))} {units.unit(name)}".strip()
        out.append(f"{ROBOT_FIELDS[name]}: {_uncertainty(units, p)}   (project's: {now})")
    return out


# -- units --------------------------------------------------------------------------------


class _Units:
    """The project's unit of every field of its Robot document, and conversions from SI."""

    def __init__(self, robot: m.Robot, dt: float) -> None:
        self.robot = robot
        self.dt = dt

    def unit(self, name: str) -> str:
        """The unit text the project writes the parameter `name` in ("" for a number)."""
        text = getattr(self.robot, ROBOT_FIELDS.get(name, name))
        if not isinstance(text, str):
            return ""
        match = _NUMBER.match(text)
        return match.group(1) if match else ""

    def value(self, name: str, si: float) -> float:
        """`si` (the latency in cycles) in the project's unit."""
        if name == "latency_cycles":
            si = si * self.dt
        unit = self.unit(name)
        return si / si_factor(parse_unit(unit)) if unit else si

    def text(self, name: str, si: float) -> str:
        """`si` as the Robot document writes it, e.g. ``1.504 m/s**2``."""
        unit = self.unit(name)
        return f"{_fmt(self.value(name, si), 5)} {unit}".strip()


def _fmt(x: float, digits: int = 4) -> str:
    if not math.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _uncertainty(units: _Units, p: ParameterFit) -> str:
    """``value ± s.e. unit [low, high]`` in the project's unit."""
    if not p.identified:
        return p.note
    unit = units.unit(p.name)
    lo, hi = units.value(p.name, p.low), units.value(p.name, p.high)
    if p.name == "latency_cycles":
        return (
            f"{units.text(p.name, p.value)} ({int(p.value)} cycles) "
            f"[{_fmt(lo)}, {_fmt(hi)}]; {p.note}"
        )
    se = units.value(p.name, p.se)
    value = units.value(p.name, p.value)
    return f"{_fmt(value)} ± {_fmt(se, 2)} {unit}".rstrip() + f" [{_fmt(lo)}, {_fmt(hi)}]"


# -- the Robot document -------------------------------------------------------------------


def robot_document(result: FitResult, robot: m.Robot) -> str:
    """The fitted Robot document (YAML) with its comment."""
    units = _Units(robot, result.logs.dt)
    fields: dict[str, Any] = {}
    fitted = {ROBOT_FIELDS[n]: p for n, p in result.parameters.items()}
    for name in m.Robot.model_fields:
        if name == "control_cycle":
            unit = units.unit("control_cycle")
            fields[name] = f"{_fmt(result.logs.dt / si_factor(parse_unit(unit)))} {unit}"
        elif name in fitted and fitted[name].identified:
            p = fitted[name]
            fields[name] = (
                round(p.value, 6) if name == "actuation_noise" else units.text(p.name, p.value)
            )
        elif name in robot.model_fields_set or name in ("kind", "name") or name in fitted:
            fields[name] = getattr(robot, name)
    body = yaml.safe_dump(fields, sort_keys=False, allow_unicode=True)
    return "\n".join(f"# {line}".rstrip() for line in _comment(result, units)) + "\n" + body


def _comment(result: FitResult, units: _Units) -> list[str]:
    logs = result.logs
    lines = [
        "Fitted by `rpllearn fit-robot` from "
        + ", ".join(f"{path} ({n} episodes, {steps} steps)" for path, n, steps in logs.files)
    ]
    if not result.check.fits:
        lines += textwrap.wrap("WARNING: " + result.check.summary() + ".", 96)
        lines.append("The numbers below are the simulator's best approximation, not the robot's.")
    else:
        lines.append("Model check: " + result.check.summary() + ".")
    lines.append("Residuals one cycle ahead, RMS (what the fitted noise implies):")
    text = ", ".join(
        f"{r.quantity} {_fmt(r.rms)} ({_fmt(r.expected)}) {r.unit}" for r in result.residuals
    )
    lines += textwrap.wrap(text, 96, initial_indent="  ", subsequent_indent="  ")
    lines.append(
        f"Uncertainty: bootstrap over {result.n_units} episodes or chunks, {result.n_boot} "
        f"resamples, seed {result.seed}; value ± s.e. [interval]:"
    )
    for name, p in result.parameters.items():
        lines.append(f"  {ROBOT_FIELDS[name]}: {_uncertainty(units, p)}")
    lines.append(f"control_cycle: from the time stamps ({_fmt(logs.dt)} s); wheel_base: kept.")
    return lines


# -- the report ---------------------------------------------------------------------------


def _json(result: FitResult, robot: m.Robot) -> dict[str, Any]:
    units = _Units(robot, result.logs.dt)
    return {
        "logs": [{"path": p, "episodes": n, "steps": s} for p, n, s in result.logs.files],
        "skipped_episodes": [
            {"path": p, "line": ln, "steps": s} for p, ln, s in result.logs.skipped
        ],
        "control_cycle_s": result.logs.dt,
        "wheel_base_m": result.wheel_base,
        "model_fits": result.check.fits,
        "model_check": [
            {"statistic": s.name, "z": s.value, "fails_when": s.threshold, "failed": s.failed}
            for s in result.check.statistics
        ],
        "parameters": {
            ROBOT_FIELDS[name]: {
                "value": units.value(name, p.value),
                "se": units.value(name, p.se),
                "low": units.value(name, p.low),
                "high": units.value(name, p.high),
                "unit": units.unit(name),
                "current": units.value(name, p.current),
                "identified": p.identified,
                "note": p.note,
                "value_si": p.value,
            }
            for name, p in result.parameters.items()
        },
        "residuals": [
            {
                "quantity": r.quantity,
                "unit": r.unit,
                "rms": r.rms,
                "expected": r.expected,
                "cycles": r.n,
            }
            for r in result.residuals
        ],
        "latency_scan": [
            {
                "latency_cycles": lat,
                "mse_wheel": f.mse,
                "max_trans_accel": f.limits.trans_accel,
                "max_rot_accel": f.limits.rot_accel,
                "max_wheel_speed": f.limits.wheel_speed,
            }
            for lat, f in enumerate(result.estimate.by_latency)
        ],
        "bootstrap": {"resamples": result.n_boot, "seed": result.seed, "units": result.n_units},
    }


def _markdown(result: FitResult, robot: m.Robot, png: str) -> str:
    units = _Units(robot, result.logs.dt)
    out = [f"# Robot fit: {robot.name}", ""]
    if not result.check.fits:
        out += [
            f"**WARNING: {result.check.summary()}.** The parameters below are the "
            "simulator's best approximation of these logs, not the robot's; their "
            "intervals do not hold.",
            "",
        ]
    else:
        out += [f"Model check: {result.check.summary()}.", ""]
    out += ["| log | episodes | steps |", "|---|---|---|"]
    out += [f"| {path} | {n} | {steps} |" for path, n, steps in result.logs.files]
    for path, line, steps in result.logs.skipped:
        out.append(f"\nSkipped: the episode at {path}:{line} ({steps} steps, too short).")
    out += [
        "",
        f"Control cycle from the time stamps: {_fmt(result.logs.dt)} s. Uncertainty: "
        f"bootstrap over {result.n_units} episodes (long ones in chunks), {result.n_boot} "
        f"resamples, seed {result.seed}.",
        "",
    ]
    out += [
        "| parameter | fitted | ± s.e. | interval | project's | note |",
        "|---|---|---|---|---|---|",
    ]
    for name, p in result.parameters.items():
        unit = units.unit(name)
        if p.identified:
            se, lo, hi = (units.value(name, x) for x in (p.se, p.low, p.high))
            cells = [units.text(name, p.value), _fmt(se, 2), f"[{_fmt(lo)}, {_fmt(hi)}]"]
        else:
            cells = ["not identified", "", ""]
        now = f"{_fmt(units.value(name, p.current))} {unit}".strip()
        out.append(f"| {ROBOT_FIELDS[name]} | " + " | ".join(cells) + f" | {now} | {p.note} |")
    out += [
        "",
        "Residuals one cycle ahead (velocities: against the model's prediction; pose: "
        "against the pose integrated along the perceived velocities):",
        "",
        "| quantity | RMS residual | the fitted noise implies | cycles |",
        "|---|---|---|---|",
    ]
    out += [
        f"| {r.quantity} | {_fmt(r.rms)} {r.unit} | {_fmt(r.expected)} {r.unit} | {r.n} |"
        for r in result.residuals
    ]
    out += [
        "",
        "Latency scan (the fitted latency has the smallest wheel-speed residual):",
        "",
        "| latency [cycles] | RMS wheel residual [m/s] | A [m/s^2] | R [rad/s^2] | V [m/s] |",
        "|---|---|---|---|---|",
    ]
    for lat, f in enumerate(result.estimate.by_latency):
        mark = " **(fitted)**" if lat == result.estimate.latency else ""
        out.append(
            f"| {lat}{mark} | {_fmt(math.sqrt(f.mse / 2))} | {_fmt(f.limits.trans_accel)} "
            f"| {_fmt(f.limits.rot_accel)} | {_fmt(f.limits.wheel_speed)} |"
        )
    out += [
        "",
        "Model check (see `rpllearn.fit.check`):",
        "",
        "| statistic | z | fails when | |",
        "|---|---|---|---|",
    ]
    out += [
        f"| {s.name} | {s.value:+.1f} | {s.threshold} | {'FAILS' if s.failed else 'ok'} |"
        for s in result.check.statistics
    ]
    out += ["", f"![logged and simulated velocities]({png})", ""]
    return "\n".join(out)


# -- the plot -----------------------------------------------------------------------------


def replay(params: PioneerParams, ep: Episode, steps: int) -> tuple[FloatArray, FloatArray]:
    """The velocities of PioneerSim under the episode's logged commands, open loop, without
    noise, from its first percept; entry ``k`` is the velocity at step ``k + 1``."""
    sim = PioneerSim(1, dataclasses.replace(params, actuation_noise=0.0), np.random.default_rng(0))
    sim.reset(np.ones(1, np.bool_), ep.x[0], ep.y[0], ep.theta[0], v=ep.v[0], omega=ep.omega[0])
    v, w = np.empty(steps - 1), np.empty(steps - 1)
    for k in range(steps - 1):
        sim.step(ep.cmd_v[k : k + 1], ep.cmd_omega[k : k + 1])
        v[k], w[k] = sim.v[0], sim.omega[0]
    return v, w


def _plot(result: FitResult, current: PioneerParams, path: Path) -> Path:
    plt = pyplot()
    fitted = fitted_params(result, current)
    eps = result.logs.episodes[:_PLOTTED_EPISODES]
    fig, axes = plt.subplots(2, len(eps), figsize=(4.5 * len(eps), 5.5), squeeze=False)
    for j, ep in enumerate(eps):
        n = min(ep.n, _PLOTTED_STEPS)
        t = ep.t[1:n] - ep.t[0]
        sims = {"fitted": replay(fitted, ep, n), "project's": replay(current, ep, n)}
        for i, (logged, label, unit) in enumerate(
            ((ep.v, "v", "m/s"), (ep.omega, "omega", "rad/s"))
        ):
            ax = axes[i][j]
            ax.plot(t, logged[1:n], color="0.7", lw=2.6, label="logged")
            for (name, sim), style in zip(sims.items(), ("-", "--"), strict=True):
                ax.plot(t, sim[i], style, lw=1.1, label=f"simulated, {name}")
            ax.set_ylabel(f"{label} [{unit}]")
            if i == 1:
                ax.set_xlabel("t [s]")
            if i == 0:
                ax.set_title(f"{Path(ep.file).name}:{ep.line}", fontsize=9)
    axes[0][0].legend(fontsize=7, loc="best")
    verdict = "model fits" if result.check.fits else "MODEL DOES NOT FIT"
    fig.suptitle(f"Logged and simulated velocities (open loop, logged commands) - {verdict}")
    fig.tight_layout()
    return save_figure(fig, path)
