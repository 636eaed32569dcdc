"""Recorded logs for the fit: read, checked, bound to the simulator's quantities, in SI.

A log holds a project's percept and control signal vectors (JSON Lines for ``.jsonl``,
else the paper's format), in the project's declared units. The fit needs the state
variables that denote the robot's ``x``, ``y``, ``theta``, ``v``, ``omega`` (perceived) and
``cmd_v``, ``cmd_omega`` (commanded), found by their meaning, whatever their names.

The timing of a step's command: ``issued`` (the default) means the command of step ``k`` was
given at ``t_k``, in response to the percept of step ``k`` (the paper's order: a ``Percept``,
then its ``Command``; the course logs of ``rpllearn evaluate`` are written so).
``in-force`` means it was the command in force while that percept was taken, given one
cycle earlier (how ``rpllearn collect`` records experiences); it is shifted back by one.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.errors import RpllearnError
from rpllearn.logio import LogFormatError, LogKeys, RawExperience, parse_log

__all__ = [
    "COMMAND_ROLES",
    "COMMAND_TIMINGS",
    "LATENCY_MAX",
    "MIN_LOG_CYCLES",
    "PERCEPT_ROLES",
    "CommandTiming",
    "Episode",
    "FitError",
    "FitLogError",
    "LogSet",
    "Signals",
    "bind_roles",
    "read_logs",
]

FloatArray = NDArray[np.float64]
CommandTiming = Literal["issued", "in-force"]
COMMAND_TIMINGS: dict[str, CommandTiming] = {"issued": "issued", "in-force": "in-force"}

PERCEPT_ROLES = ("x", "y", "theta", "v", "omega")
COMMAND_ROLES = ("cmd_v", "cmd_omega")
LATENCY_MAX = 5  # latencies 0..LATENCY_MAX cycles are scanned
MIN_EPISODE_STEPS = LATENCY_MAX + 3  # shorter episodes give no transition to fit
MIN_LOG_CYCLES = 50  # a log with fewer usable cycles is too short
DT_TOLERANCE = 0.01  # relative deviation of a time step from the control cycle

_MEANING = {
    "x": "position(robot), dim x",
    "y": "position(robot), dim y",
    "theta": "orientation(robot)",
    "v": "velocity(robot), dim translational",
    "omega": "velocity(robot), dim rotational",
    "cmd_v": "command(robot), dim translational",
    "cmd_omega": "command(robot), dim rotational",
}


class FitError(RpllearnError):
    """The logs or the project cannot be fitted."""


class FitLogError(FitError):
    """A log that cannot be used, located by its file and line."""

    def __init__(self, path: Path | str, line: int, message: str) -> None:
        super().__init__(f"{path}:{line}: {message}")
        self.path = str(path)
        self.line = line


@dataclass(frozen=True)
class Signals:
    """Time, the perceived quantities (:data:`PERCEPT_ROLES`) and the commands given
    (:data:`COMMAND_ROLES`), SI, one array each."""

    t: FloatArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    v: FloatArray
    omega: FloatArray
    cmd_v: FloatArray
    cmd_omega: FloatArray


@dataclass(frozen=True)
class Episode(Signals):
    """One recorded episode (or stream): its signals per step, and where it was read."""

    file: str
    line: int  # the line of its first step

    @property
    def n(self) -> int:
        """Number of steps."""
        return len(self.t)


@dataclass(frozen=True)
class LogSet:
    """Every usable episode of the logs, with their common control cycle."""

    episodes: tuple[Episode, ...]
    dt: float  # s, the control cycle the time stamps give
    files: tuple[tuple[str, int, int], ...]  # (path, episodes, steps) per log
    skipped: tuple[tuple[str, int, int], ...]  # (path, line, steps) of too-short episodes


def bind_roles(ir: ProjectIR) -> dict[str, tuple[str, float]]:
    """Role -> (state variable, SI factor) of the seven quantities the fit needs."""
    by_role = {v.role: v for v in ir.variables if v.role is not None}
    missing = []
    out: dict[str, tuple[str, float]] = {}
    for role in PERCEPT_ROLES + COMMAND_ROLES:
        var = by_role.get(role)
        vector = ir.percept if role in PERCEPT_ROLES else ir.control
        if var is None or var.name not in vector:
            which = "percept" if role in PERCEPT_ROLES else "control signal"
            what = f"'{var.name}' is not in the {which} vector" if var else "no state variable"
            missing.append(f"{_MEANING[role]} ({what})")
        else:
            out[role] = (var.name, var.si_factor)
    if missing:
        raise FitError(
            "fit-robot needs the robot's pose, velocities and velocity commands in the logs; "
            "missing: " + "; ".join(missing)
        )
    return out


def read_logs(
    ir: ProjectIR, paths: Sequence[Path], *, command_timing: CommandTiming = "issued"
) -> LogSet:
    """Read and check every log; raise :class:`FitLogError` naming the file and line."""
    if not paths:
        raise FitError("no log given (--log FILE)")
    roles = bind_roles(ir)
    keys = LogKeys.of(ir.percept, ir.control)
    episodes: list[Episode] = []
    files: list[tuple[str, int, int]] = []
    skipped: list[tuple[str, int, int]] = []
    dts: list[tuple[float, str, int]] = []
    for path in paths:
        text = _read_text(path)
        paper = path.suffix != ".jsonl"
        try:
            raws = parse_log(text, keys, paper=paper)
        except LogFormatError as exc:
            message = str(exc).partition(": ")[2]
            raise FitLogError(path, exc.line, message) from None
        mine: list[Episode] = []
        for whole in map(_commanded, raws):
            whole_lines = [st.line for st in whole.steps]
            for raw, step_lines in _courses(whole, whole_lines):
                ep = _episode(path, raw, step_lines, roles, command_timing)
                if ep.n < MIN_EPISODE_STEPS:
                    skipped.append((str(path), ep.line, ep.n))
                    continue
                dts.append((_cycle(path, ep, step_lines), str(path), ep.line))
                mine.append(ep)
        cycles = sum(ep.n - LATENCY_MAX - 1 for ep in mine)
        if cycles < MIN_LOG_CYCLES:
            last = max(1, len(text.splitlines()))
            raise FitLogError(
                path,
                last,
                f"too short: {cycles} usable cycles (episodes of at least {MIN_EPISODE_STEPS} "
                f"steps, less the first {LATENCY_MAX + 1} of each); fit-robot needs at least "
                f"{MIN_LOG_CYCLES} per log",
            )
        episodes.extend(mine)
        files.append((str(path), len(mine), sum(ep.n for ep in mine)))
    return LogSet(tuple(episodes), _common_cycle(dts), tuple(files), tuple(skipped))


def _courses(raw: RawExperience, lines: list[int]) -> list[tuple[RawExperience, list[int]]]:
    """A stream without experience markers (a passively recorded log, or the courses
    `rpllearn evaluate` writes one after another) is cut where its time stamps go back: each
    piece is an episode. A marked experience is one episode whatever its time stamps."""
    if raw.exp_class is not None or raw.exp_id is not None or len(raw.steps) < 2:
        return [(raw, lines)]
    t = [st.t for st in raw.steps]
    cuts = [0, *(k + 1 for k in range(len(t) - 1) if t[k + 1] < t[k]), len(t)]
    return [(RawExperience(steps=raw.steps[a:b]), lines[a:b]) for a, b in itertools.pairwise(cuts)]


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FitError(f"cannot read log {path}: {exc}") from None


def _commanded(raw: RawExperience) -> RawExperience:
    """The experience without its steps that have no command (the paper's last Percept of
    an experience): a step of the fit pairs a percept with its command."""
    if all(st.command for st in raw.steps):
        return raw
    return dataclasses.replace(raw, steps=[st for st in raw.steps if st.command])


def _episode(
    path: Path,
    raw: RawExperience,
    lines: list[int],
    roles: dict[str, tuple[str, float]],
    timing: CommandTiming,
) -> Episode:
    """One experience's steps as SI arrays; a non-finite value is an error at its line."""
    cols: dict[str, FloatArray] = {}
    for role, (var, factor) in roles.items():
        values = np.array(
            [(st.percept if role in PERCEPT_ROLES else st.command)[var] for st in raw.steps],
            dtype=np.float64,
        )
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise FitLogError(path, lines[int(bad[0])], f"'{var}' is not finite")
        cols[role] = values * factor
    t = np.array([st.t for st in raw.steps], dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(t))
    if len(bad):
        raise FitLogError(path, lines[int(bad[0])], "the time stamp is not finite")
    if timing == "in-force" and len(t):
        # The command given at t_k is the one in force at step k + 1.
        t = t[:-1]
        cols = {r: (a[1:] if r in COMMAND_ROLES else a[:-1]) for r, a in cols.items()}
    return Episode(t=t, **cols, file=str(path), line=lines[0] if lines else 1)


def _cycle(path: Path, ep: Episode, lines: list[int]) -> float:
    """The episode's control cycle; its time stamps must advance by it at every step."""
    steps = np.diff(ep.t)
    dt = float(np.median(steps))
    if not dt > 0.0:
        raise FitLogError(path, ep.line, f"time stamps do not advance (median step {dt} s)")
    off = np.flatnonzero(np.abs(steps - dt) > DT_TOLERANCE * dt)
    if len(off):
        k = int(off[0])
        raise FitLogError(
            path,
            lines[k + 1],
            f"irregular time stamps: t = {ep.t[k + 1]:g} s comes {steps[k]:g} s after the step "
            f"before, the control cycle is {dt:g} s (fit-robot needs one step per cycle)",
        )
    return dt


def _common_cycle(dts: list[tuple[float, str, int]]) -> float:
    """The control cycle shared by every episode."""
    dt = float(np.median([d for d, _, _ in dts]))
    for d, path, line in dts:
        if abs(d - dt) > DT_TOLERANCE * dt:
            raise FitLogError(
                path, line, f"this episode's control cycle is {d:g} s, the others' {dt:g} s"
            )
    return dt
