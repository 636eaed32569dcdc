"""Passive mode: the critic over a recorded percept/command stream.

The agent performed whatever it performed (a control task, a game); the critic reads the
stream, detects the start and end of each episode, applies the failure conditions and
stores the recognised episodes as in active mode. Detect parameters come from the
constants of the class's distribution parameters, or from `--param name=value`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import EpisodeBatch
from rpllearn.errors import SimError, StorageError
from rpllearn.runtime.abstraction import abstract_episodes
from rpllearn.runtime.recorder import STATUS_ABORTED, STATUS_FAILED, STATUS_SUCCEEDED

__all__ = ["detect_episodes", "read_log"]

FloatArray = NDArray[np.float64]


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


def _detect_params(
    compiled: Compiled, experience_class: str, overrides: Mapping[str, float]
) -> dict[str, float]:
    """SI values of the parameters the detect method needs."""
    cls = compiled.ir.experience_class(experience_class)
    params = {
        p.name: p for d in compiled.ir.distributions if d.of == cls.parameters for p in d.parameters
    }
    values: dict[str, float] = {}
    for name, p in params.items():
        if name in overrides:
            values[name] = overrides[name] * p.si_factor
        elif p.constant_si is not None:
            values[name] = p.constant_si
        elif name in cls.detect.parameters:
            raise SimError(
                f"detect parameter '{name}' of '{experience_class}' varies; passive mode needs "
                f"its value: --param {name}=<value in {p.unit or '1'}>"
            )
        else:
            values[name] = float("nan")  # not known from a recorded stream
    unknown = set(overrides) - set(params)
    if unknown:
        raise SimError(f"unknown parameter(s) {', '.join(sorted(unknown))} of '{experience_class}'")
    return values


def detect_episodes(
    compiled: Compiled,
    experience_class: str,
    streams: list[Any],
    overrides: Mapping[str, float] | None = None,
) -> EpisodeBatch:
    """Recognise the episodes of every stream; one batch in declared units."""
    ir = compiled.ir
    exp = compiled.experience(experience_class)
    state_mod = compiled.state()
    pvalues = _detect_params(compiled, experience_class, overrides or {})
    names = list(exp.PARAMETERS)
    factors = {v.name: v.si_factor for v in ir.variables}
    raw_cols = list(ir.raw_columns)
    rows: list[tuple[str, str | None, FloatArray]] = []
    for stream in streams:
        n = len(stream.steps)
        if n == 0:
            continue
        t = np.array([st.t for st in stream.steps])
        cols = {
            c: np.array([(st.percept | st.command)[c] for st in stream.steps]) * factors[c]
            for c in raw_cols
        }
        for v in ir.variables:
            cols.setdefault(v.name, np.full(n, np.nan))
        s_all = state_mod.state_from_mapping(cols)
        p_all = exp.params_from_mapping({k: np.full(n, pvalues[k]) for k in names})
        started = exp.start(s_all, p_all, t, np.full(n, t[0]))
        pos = 0
        while True:
            nxt = np.flatnonzero(started[pos:])
            if len(nxt) == 0:
                break
            i = pos + int(nxt[0])
            seg = slice(i, n)
            s = state_mod.state_from_mapping({k: v[seg] for k, v in cols.items()})
            p = exp.params_from_mapping({k: np.full(n - i, pvalues[k]) for k in names})
            ts, t_start = t[seg], np.full(n - i, t[i])
            # The episode ends at the first cycle where a failure or the end condition holds.
            stop = np.full(n - i, False)
            why = np.full(n - i, -1)
            for k, (_name, _handler, cond) in enumerate(exp.FAILURES):
                hit = cond(s, p, ts, t_start) & ~stop
                why[hit] = k
                stop |= hit
            ended = exp.end(s, p, ts, t_start) & ~stop
            stop |= ended
            idx = np.flatnonzero(stop)
            if len(idx) == 0:
                break  # the stream ends before the episode does: not an episode
            j = int(idx[0])
            steps = np.column_stack(
                [ts[: j + 1] - t[i]] + [cols[c][seg][: j + 1] for c in raw_cols]
            )
            if why[j] >= 0:
                name, handler, _ = exp.FAILURES[why[j]]
                rows.append(
                    (STATUS_FAILED if handler == "restart" else STATUS_ABORTED, name, steps)
                )
            else:
                informative = bool(exp.informative(s, p, ts, t_start)[j])
                rows.append((STATUS_SUCCEEDED if informative else "uninformative", None, steps))
            pos = i + j + 1
    return _batch(compiled, experience_class, names, pvalues, rows)


def _batch(
    compiled: Compiled,
    experience_class: str,
    names: list[str],
    pvalues: Mapping[str, float],
    rows: list[tuple[str, str | None, FloatArray]],
) -> EpisodeBatch:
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
    lengths = np.array([len(r[2]) for r in rows], np.int64)
    stacked = (
        np.concatenate([r[2] for r in rows]) if rows else np.empty((0, 1 + len(ir.raw_columns)))
    )
    status = [r[0] if r[0] != "uninformative" else STATUS_SUCCEEDED for r in rows]
    episodes: dict[str, Any] = {
        "param_index": np.arange(n, dtype=np.int64),
        **{f"param_{k}": np.full(n, pvalues[k] / pfactor[k]) for k in names},
        "status": status,
        "failure": [r[1] for r in rows],
        "attempts": np.ones(n, np.int32),
        "informative": np.array([r[0] == STATUS_SUCCEEDED for r in rows], np.bool_),
        "n_steps": lengths.astype(np.int32),
        "duration": np.array([float(r[2][-1, 0]) for r in rows]),
    }
    raw: dict[str, Any] = {
        "episode": np.repeat(np.arange(n, dtype=np.int64), lengths),
        "step": np.concatenate([np.arange(k, dtype=np.int32) for k in lengths])
        if n
        else np.empty(0, np.int32),
        "t": stacked[:, 0],
        **{c: stacked[:, 1 + j] / factors[c] for j, c in enumerate(ir.raw_columns)},
    }
    batch = EpisodeBatch(experience_class, episodes, raw, {}, int(lengths.sum()))
    abstract_episodes(compiled, batch)
    return batch
