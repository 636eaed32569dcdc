"""Passive mode: the critic over a recorded percept/command stream.

The agent performed whatever it performed (a control task, a game); the critic reads the
stream, detects the start and end of each episode, applies the failure conditions and
stores the recognised episodes as in active mode.

The critic looks at one recording at a time: an experience between start and end markers,
or a passive stream (a stream whose time stamps go back is several recordings logged one
after another, as the courses of an evaluation are). Each parameter of the experience class
takes, for a recording, the value of `--param name=value` if given, else the value the
recording's start marker holds (`:PARAMS` / `"params"`, declared units), else the constant
the spec declares. A detect parameter known from none of them is an error; another
parameter is unknown (stored as NULL), not invented.

A step without a command (an experience's last Percept, as the paper prints it) is taken
with the command in force: the one given at the step before.

What the critic found, and with which parameter values from where, is a :class:`Detection`;
when it found nothing, :meth:`Detection.explain` says why.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ParameterIR, PlanIR, ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import EpisodeBatch
from rpllearn.errors import SimError, StorageError
from rpllearn.logio import RawExperience, RawStep, lisp_key
from rpllearn.runtime.recorder import STATUS_ABORTED, STATUS_FAILED, STATUS_SUCCEEDED

__all__ = [
    "FROM_LOG",
    "FROM_OPTION",
    "FROM_SPEC",
    "Detection",
    "ParamUse",
    "detect_episodes",
    "read_log",
    "start_state_parameters",
]

FloatArray = NDArray[np.float64]
FROM_OPTION = "--param"
FROM_LOG = "log"
FROM_SPEC = "spec"
# How a value's source reads: for one parameter, for several.
_SOURCE = {
    FROM_OPTION: ("given with --param", "given with --param"),
    FROM_LOG: ("recorded in the log", "recorded in the log"),
    FROM_SPEC: ("the spec's constant", "the spec's constants"),
}


def read_log(compiled: Compiled, path: Path) -> list[Any]:
    """Parse a log in the paper's format or, for `.jsonl`, JSON Lines."""
    log = compiled.log()
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StorageError(f"cannot read log {path}: {exc}") from None
    try:
        if path.suffix == ".jsonl":
            return list(log.parse_jsonl(text))
        return list(log.parse_paper(text))
    except log.LogFormatError as exc:
        raise StorageError(f"{path}: {exc}") from None


def _first_go_to(plan: PlanIR) -> PlanIR | None:
    if plan.op == "go_to":
        return plan
    for child in plan.children:
        found = _first_go_to(child)
        if found is not None:
            return found
    return None


def start_state_parameters(ir: ProjectIR) -> dict[str, tuple[str, float]]:
    """The detect parameters a recording's start state gives, for a log to record them.

    They are those an experience class's collect plan sets the start state from (`go_to:
    pose: {x: x_s}`): each with its variable and the factor from the variable's declared
    unit to the parameter's. A name two classes bind differently is left out.
    """
    found: dict[str, tuple[str, float]] = {}
    clash: set[str] = set()
    recorded = set(ir.raw_columns)
    for cls in ir.classes:
        go_to = _first_go_to(cls.plan)
        specs = {
            p.name: p for d in ir.distributions if d.of == cls.parameters for p in d.parameters
        }
        for var, expr in go_to.bindings if go_to is not None else ():
            name = expr.source.strip()
            if expr.names != (name,) or name not in cls.detect.parameters or var not in recorded:
                continue
            entry = (var, ir.variable(var).si_factor / specs[name].si_factor)
            if found.setdefault(name, entry) != entry:
                clash.add(name)
    return {n: e for n, e in found.items() if n not in clash}


@dataclass
class ParamUse:
    """The values a detect parameter took over the recordings, by where they came from."""

    name: str
    unit: str
    values: dict[str, list[float]] = field(default_factory=dict)  # source -> declared values

    def describe(self, sources: bool = True) -> str:
        """`x_s = -5 m (the spec's constant)`, `x_s = -4.9 .. 4.1 m (recorded in the log, 10
        recordings)`; without `sources`, the values only."""
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        parts = []
        for source, values in self.values.items():
            lo, hi = min(values), max(values)
            shown = f"{lo:g}{unit}" if lo == hi else f"{lo:g} .. {hi:g}{unit}"
            if sources:
                many = len(self.values) > 1 or lo != hi
                count = f", {len(values)} recording{'s' * (len(values) != 1)}" if many else ""
                shown += f" ({_SOURCE[source][0]}{count})"
            parts.append(shown)
        return f"{self.name} = " + "; ".join(parts)


@dataclass
class Detection:
    """What the critic found in a log, and what it looked with."""

    experience_class: str
    start: str  # the detect conditions, as the spec writes them
    end: str
    batch: EpisodeBatch | None = None
    recordings: int = 0
    steps: int = 0
    start_cycles: int = 0  # cycles at which the start condition held
    unfinished: int = 0  # episodes that started but whose recording ended first
    params: dict[str, ParamUse] = field(default_factory=dict)

    @property
    def n_episodes(self) -> int:
        return self.batch.n_episodes if self.batch is not None else 0

    def parameters(self) -> str:
        """The detect parameters used and where their values came from."""
        used = [p for p in self.params.values() if p.values]
        if not used:
            return "none"
        sources = {s for p in used for s in p.values}
        if len(sources) == 1 and all(len(set(v)) == 1 for p in used for v in p.values.values()):
            (source,) = sources
            label = _SOURCE[source][len(used) > 1]
            return ", ".join(p.describe(sources=False) for p in used) + f" ({label})"
        return ", ".join(p.describe() for p in used)

    def remarks(self) -> list[str]:
        """Notes on what was detected: episodes that are a single cycle (the end condition,
        or a failure, held where they started: detected as the spec says, but likely not
        what the log's author meant), and episodes left out because their recording ended
        before they did."""
        if self.batch is None or not self.n_episodes:
            return []
        notes = []
        single = int(np.count_nonzero(self.batch.episodes["n_steps"] == 1))
        if single:
            notes.append(
                f"{single} of {self.n_episodes} episodes are a single cycle: the end condition "
                f"`{self.end}` (or a failure) held where they started"
            )
        if self.unfinished:
            one = self.unfinished == 1
            notes.append(
                f"{self.unfinished} more episode{'' if one else 's'} started but "
                f"{'its' if one else 'their'} recording ended before the end condition "
                f"`{self.end}` or a failure held, so {'it is' if one else 'they are'} not "
                "stored (an active run ends such episodes as plan_finished or too_long)"
            )
        return notes

    def explain(self) -> str | None:
        """Why no episode was detected (None if some were), which detect parameters were
        used, and what the user can do."""
        if self.n_episodes:
            return None
        recordings = f"{self.recordings} recording{'s' * (self.recordings != 1)}"
        if self.steps == 0:
            why = "the log holds no steps"
        elif self.start_cycles == 0:
            why = f"the start condition `{self.start}` never held in its {self.steps} steps"
            why += f" ({recordings})"
        else:
            why = (
                f"the start condition held at {self.start_cycles} of {self.steps} cycles "
                f"({recordings}), but none of the {self.unfinished} episodes it started ended "
                f"(`{self.end}`, or a failure) before its recording did"
            )
        return (
            f"no {self.experience_class} episode detected: {why}\n"
            f"  detect parameters: {self.parameters()}\n"
            "  give their values with --param NAME=VALUE (declared units), or record them in "
            'the log\'s start markers: :PARAMS (:NAME value ...), or "params": {"name": value}'
        )


@dataclass
class _Episode:
    status: str
    failure: str | None
    steps: FloatArray  # t since the start, then the raw columns (SI)
    params: dict[str, float]  # SI


def _recordings(streams: Sequence[RawExperience]) -> Iterator[tuple[RawExperience, list[RawStep]]]:
    """Each experience, and each piece of a passive stream between its time stamps going
    back (recordings logged one after another): the critic looks at one at a time."""
    for stream in streams:
        steps = stream.steps
        if stream.marked or len(steps) < 2:
            if steps:
                yield stream, steps
            continue
        back = [k + 1 for k in range(len(steps) - 1) if steps[k + 1].t < steps[k].t]
        for a, b in itertools.pairwise([0, *back, len(steps)]):
            yield stream, steps[a:b]


class _Critic:
    """The detect method of one experience class over recordings, with its parameters."""

    def __init__(
        self, compiled: Compiled, experience_class: str, overrides: Mapping[str, float]
    ) -> None:
        ir = compiled.ir
        self.compiled = compiled
        self.cls = ir.experience_class(experience_class)
        self.exp = compiled.experience(experience_class)
        self.state = compiled.state()
        self.specs: dict[str, ParameterIR] = {
            p.name: p for d in ir.distributions if d.of == self.cls.parameters for p in d.parameters
        }
        unknown = set(overrides) - set(self.specs)
        if unknown:
            raise SimError(
                f"unknown parameter(s) {', '.join(sorted(unknown))} of '{experience_class}'"
            )
        self.overrides = dict(overrides)
        self.names = list(self.exp.PARAMETERS)
        self.factors = {v.name: v.si_factor for v in ir.variables}
        self.raw_cols = list(ir.raw_columns)
        self.detection = Detection(
            experience_class, self.cls.detect.start.source, self.cls.detect.end.source
        )
        for name in self.cls.detect.parameters:
            self.detection.params[name] = ParamUse(name, self.specs[name].unit)

    def values(self, rec: RawExperience, steps: list[RawStep]) -> dict[str, float]:
        """SI values of the parameters for one recording; notes where the detect
        parameters' values came from."""
        logged = {lisp_key(k): v for k, v in rec.params.items()}
        out: dict[str, float] = {}
        for name, p in self.specs.items():
            if name in self.overrides:
                declared, source = self.overrides[name], FROM_OPTION
            elif lisp_key(name) in logged:
                declared, source = logged[lisp_key(name)], FROM_LOG
            elif p.constant_si is not None:
                out[name] = p.constant_si
                self.note(name, FROM_SPEC, p.constant_si / p.si_factor)
                continue
            elif name in self.cls.detect.parameters:
                where = f" (the recording at line {steps[0].line})" if steps[0].line else ""
                raise SimError(
                    f"detect parameter '{name}' of '{self.cls.name}' varies and the log does "
                    f"not record it{where}; passive mode needs its value: --param "
                    f"{name}=<value in {p.unit or '1'}>, or :PARAMS in the start markers"
                )
            else:
                out[name] = float("nan")  # not known from a recorded stream
                continue
            out[name] = declared * p.si_factor
            self.note(name, source, declared)
        return out

    def note(self, name: str, source: str, declared: float) -> None:
        """Remember a detect parameter's value for a recording, and where it came from."""
        if name in self.detection.params:
            self.detection.params[name].values.setdefault(source, []).append(declared)

    def columns(self, steps: list[RawStep]) -> dict[str, FloatArray]:
        """SI columns of a recording; a step without a command keeps the one in force."""
        in_force: dict[str, float] = {}
        merged = []
        for st in steps:
            if st.command:
                in_force = st.command
            merged.append(st.percept | in_force)
        nan = float("nan")
        return {
            c: np.array([m.get(c, nan) for m in merged], np.float64) * self.factors[c]
            for c in self.raw_cols
        }

    def scan(self, steps: list[RawStep], pvalues: dict[str, float]) -> list[_Episode]:
        """The episodes of one recording: from each cycle the start condition holds, to the
        first cycle a failure or the end condition holds."""
        exp, n = self.exp, len(steps)
        t = np.array([st.t for st in steps], np.float64)
        cols = self.columns(steps)
        for v in self.compiled.ir.variables:
            cols.setdefault(v.name, np.full(n, np.nan))
        p_all = exp.params_from_mapping({k: np.full(n, pvalues[k]) for k in self.names})
        started = exp.start(self.state.state_from_mapping(cols), p_all, t, np.full(n, t[0]))
        self.detection.start_cycles += int(np.count_nonzero(started))
        found: list[_Episode] = []
        pos = 0
        while True:
            nxt = np.flatnonzero(started[pos:])
            if len(nxt) == 0:
                break
            i = pos + int(nxt[0])
            episode = self.episode(cols, t, i, pvalues)
            if episode is None:
                self.detection.unfinished += 1
                break  # the recording ends before the episode does: not an episode
            found.append(episode)
            pos = i + len(episode.steps)
        return found

    def episode(
        self, cols: dict[str, FloatArray], t: FloatArray, i: int, pvalues: dict[str, float]
    ) -> _Episode | None:
        """The episode started at cycle `i`, or None if the recording ends first."""
        exp, n = self.exp, len(t)
        seg = slice(i, n)
        s = self.state.state_from_mapping({k: v[seg] for k, v in cols.items()})
        p = exp.params_from_mapping({k: np.full(n - i, pvalues[k]) for k in self.names})
        ts, t_start = t[seg], np.full(n - i, t[i])
        # The episode ends at the first cycle where a failure or the end condition holds.
        stop = np.full(n - i, False)
        why = np.full(n - i, -1)
        for k, (_name, _handler, cond) in enumerate(exp.FAILURES):
            hit = cond(s, p, ts, t_start) & ~stop
            why[hit] = k
            stop |= hit
        stop |= exp.end(s, p, ts, t_start) & ~stop
        idx = np.flatnonzero(stop)
        if len(idx) == 0:
            return None
        j = int(idx[0])
        steps = np.column_stack(
            [ts[: j + 1] - t[i]] + [cols[c][seg][: j + 1] for c in self.raw_cols]
        )
        if why[j] >= 0:
            name, handler, _ = exp.FAILURES[why[j]]
            status = STATUS_FAILED if handler == "restart" else STATUS_ABORTED
            return _Episode(status, name, steps, pvalues)
        informative = bool(exp.informative(s, p, ts, t_start)[j])
        return _Episode(STATUS_SUCCEEDED if informative else "uninformative", None, steps, pvalues)


def detect_episodes(
    compiled: Compiled,
    experience_class: str,
    streams: list[Any],
    overrides: Mapping[str, float] | None = None,
) -> Detection:
    """Recognise the episodes of every recording: one batch in declared units, with what
    the critic read and the parameter values it used."""
    critic = _Critic(compiled, experience_class, overrides or {})
    det = critic.detection
    found: list[_Episode] = []
    for rec, steps in _recordings(streams):
        det.recordings += 1
        det.steps += len(steps)
        found.extend(critic.scan(steps, critic.values(rec, steps)))
    det.batch = _batch(compiled, experience_class, critic.names, found)
    return det


def _batch(
    compiled: Compiled,
    experience_class: str,
    names: list[str],
    rows: list[_Episode],
) -> EpisodeBatch:
    """The episodes found, column-wise in declared units, abstracted."""
    ir = compiled.ir
    cls = ir.experience_class(experience_class)
    pfactor = {
        p.name: p.si_factor
        for d in ir.distributions
        if d.of == cls.parameters
        for p in d.parameters
    }
    factors = {v.name: v.si_factor for v in ir.variables}
    n = len(rows)
    lengths = np.array([len(r.steps) for r in rows], np.int64)
    stacked = (
        np.concatenate([r.steps for r in rows]) if rows else np.empty((0, 1 + len(ir.raw_columns)))
    )
    episodes: dict[str, Any] = {
        "param_index": np.arange(n, dtype=np.int64),
        **{
            f"param_{k}": np.array([r.params[k] / pfactor[k] for r in rows], np.float64)
            for k in names
        },
        "status": [r.status if r.status != "uninformative" else STATUS_SUCCEEDED for r in rows],
        "failure": [r.failure for r in rows],
        "attempts": np.ones(n, np.int32),
        "informative": np.array([r.status == STATUS_SUCCEEDED for r in rows], np.bool_),
        "n_steps": lengths.astype(np.int32),
        "duration": np.array([float(r.steps[-1, 0]) for r in rows], np.float64),
    }
    raw: dict[str, Any] = {
        "episode": np.repeat(np.arange(n, dtype=np.int64), lengths),
        "step": np.concatenate([np.arange(k, dtype=np.int32) for k in lengths])
        if n
        else np.empty(0, np.int32),
        "t": stacked[:, 0],
        **{c: stacked[:, 1 + j] / factors[c] for j, c in enumerate(ir.raw_columns)},
    }
    return EpisodeBatch(experience_class, episodes, raw, {}, int(lengths.sum()))
