"""Distributions taken from logs: one parameterization per episode of a recorded stream.

As the paper's discussion proposes ("we can generate distributions from the log data of
games"), a `Distribution` may name a log (JSON Lines or the paper's format, read with the
project's percept and control signal vectors) and give every varied parameter as an
expression over `initial(x)` and `final(x)` of the logged variables, the values at the
start and at the end of each episode. The log is read and the values computed when the
specs are checked: a log that cannot be read, an expression that does not fit, or a value
outside its parameter's range is a located error, and the values (with the log's bytes in
the spec hash) are what the compiler lowers, a list whose entries vary together.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import ExprError
from rpllearn.logio import LogFormatError, LogKeys, parse_log
from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.expr import evaluate, name_uses
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.units import UnitEnv, parse_unit, si_factor

__all__ = ["MAX_LOG_BYTES", "check_log_distribution"]

#: A log larger than this is refused (it is read whole, when the specs are checked).
MAX_LOG_BYTES = 64 * 1024 * 1024
_BASE: PathT = ("from_log",)


def check_log_distribution(
    ctx: CheckContext, doc: Checked[m.Distribution], params: dict[str, m.ParameterSpec]
) -> None:
    """Check a `from_log` distribution and record its values (declared units) in the
    project."""
    assert doc.model.from_log is not None
    log = doc.model.from_log
    sv = ctx.p.one(m.StateVariables)
    if sv is None:
        return
    logged = [*sv.model.percept_vector, *sv.model.control_vector]
    units = {v: ctx.units[v] for v in logged if v in ctx.units}
    ok = _parameters_given(ctx, doc, log, params)
    ok = _expressions(ctx, doc, log, params, logged, units) and ok
    episodes = _read(ctx, doc, log, LogKeys.of(sv.model.percept_vector, sv.model.control_vector))
    if not ok or episodes is None:
        return
    initial, final = _ends(episodes, logged, units)
    values: dict[str, tuple[float, ...]] = {}
    for name in log.values:
        got = _values(ctx, doc, name, params[name], initial, final, len(episodes))
        if got is not None:
            values[name] = got
    if len(values) == len(log.values):
        ctx.p.log_values[doc.name] = values


def _parameters_given(
    ctx: CheckContext,
    doc: Checked[m.Distribution],
    log: m.FromLog,
    params: Mapping[str, m.ParameterSpec],
) -> bool:
    """The log gives values to the ranged parameters of the set, and to no others."""
    ok = True
    of = doc.model.of
    for name in log.values:
        path: PathT = (*_BASE, "values", name)
        if name not in params:
            hint = did_you_mean(name, params)
            ctx.err(doc, "E021", f"'{of}' has no parameter '{name}'{hint}", path, key=True)
            ok = False
        elif params[name].range is None:
            msg = f"'{name}' is constant in '{of}' and cannot be varied"
            ctx.err(doc, "E053", msg, path, key=True)
            ok = False
    for name, spec in params.items():
        if spec.range is not None and name not in log.values:
            msg = f"parameter '{name}' has a range in '{of}' but no value from the log"
            ctx.err(doc, "E054", msg, (*_BASE, "values"), key=True)
            ok = False
    return ok


def _expressions(
    ctx: CheckContext,
    doc: Checked[m.Distribution],
    log: m.FromLog,
    params: Mapping[str, m.ParameterSpec],
    logged: Sequence[str],
    units: UnitEnv,
) -> bool:
    """Each value is an expression in its parameter's unit over initial(x) and final(x)
    of the logged variables only."""
    ok = True
    for name, source in log.values.items():
        path: PathT = (*_BASE, "values", name)
        before = len(ctx.diags)
        ctx.expression(doc, path, source, units, unit=_unit(params.get(name)), final=True)
        if len(ctx.diags) > before:
            ok = False
            continue
        for node, around in name_uses(ctx.p.expr(doc, path)):
            if around is None or node.id not in logged:
                what = "the log holds" if around is not None else "read them as"
                ctx.err(
                    doc,
                    "E107",
                    f"'{node.id}': an episode of the log gives initial(x) and final(x) of the "
                    f"variables of the percept and control vectors ({what} initial(x) or "
                    f"final(x)): {', '.join(logged)}",
                    path,
                    offset=node.offset,
                    length=node.length,
                )
                ok = False
                break
    return ok


def _ends(
    episodes: Sequence[Any], logged: Sequence[str], units: UnitEnv
) -> tuple[dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
    """The SI values of the logged variables at the first and the last step of each
    episode."""
    factors = {v: si_factor(u) for v, u in units.items()}
    starts: dict[str, list[float]] = {v: [] for v in logged}
    ends: dict[str, list[float]] = {v: [] for v in logged}
    for exp in episodes:
        first, last = exp.steps[0], exp.steps[-1]
        for v in logged:
            starts[v].append(_value(first, v) * factors[v])
            ends[v].append(_value(last, v) * factors[v])
    initial = {v: np.asarray(x) for v, x in starts.items()}
    final = {v: np.asarray(x) for v, x in ends.items()}
    return initial, final


def _values(
    ctx: CheckContext,
    doc: Checked[m.Distribution],
    name: str,
    spec: m.ParameterSpec,
    initial: Mapping[str, NDArray[np.float64]],
    final: Mapping[str, NDArray[np.float64]],
    n_episodes: int,
) -> tuple[float, ...] | None:
    """One parameter's value of every episode in its declared unit; None (reported) if
    one is outside its range."""
    path: PathT = (*_BASE, "values", name)
    assert spec.range is not None
    factor = si_factor(parse_unit(spec.unit))
    with np.errstate(all="ignore"):
        got = evaluate(ctx.p.expr(doc, path), {}, initial, final)
    declared = np.broadcast_to(np.asarray(got, np.float64) / factor, (n_episodes,))
    lo, hi = spec.range
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    bad = np.flatnonzero(~np.isfinite(declared) | (declared < lo - tol) | (declared > hi + tol))
    if len(bad):
        k = int(bad[0])
        ctx.err(
            doc,
            "E050",
            f"{len(bad)} of {n_episodes} logged episodes give '{name}' outside its range "
            f"[{lo}, {hi}] {spec.unit} (episode {k + 1}: {declared[k]:g})",
            path,
        )
        return None
    return tuple(float(x) for x in declared)


def _unit(spec: m.ParameterSpec | None) -> Any:
    """The unit of a parameter, if it is one."""
    return parse_unit(spec.unit) if spec is not None else None


def _value(step: Any, var: str) -> float:
    """A logged variable's value at a step (NaN if the step lacks it)."""
    value = step.percept.get(var, step.command.get(var))
    return float(value) if value is not None else math.nan


def _read(
    ctx: CheckContext, doc: Checked[m.Distribution], log: m.FromLog, keys: LogKeys
) -> list[Any] | None:
    """The episodes of the log that have steps; None after an E074. The log's bytes are
    recorded for the spec hash."""
    path: PathT = ("from_log", "file")
    file = Path(doc.raw.file).parent / log.file
    try:
        with file.open("rb") as fh:
            data = fh.read(MAX_LOG_BYTES + 1)
    except OSError as exc:
        ctx.err(doc, "E074", f"cannot read the log {file}: {exc.strerror or exc}", path)
        return None
    if len(data) > MAX_LOG_BYTES:
        ctx.err(doc, "E074", f"the log {file} is larger than {MAX_LOG_BYTES} bytes", path)
        return None
    try:
        text = data.decode("utf-8")
        episodes = parse_log(text, keys, paper=file.suffix != ".jsonl")
    except UnicodeDecodeError:
        ctx.err(doc, "E074", f"the log {file} is not UTF-8 text", path)
        return None
    except LogFormatError as exc:
        ctx.err(doc, "E074", f"{file}:{exc.line}: {exc}", path)
        return None
    except ExprError as exc:  # pragma: no cover - the log parser raises LogFormatError only
        ctx.err(doc, "E074", str(exc), path)
        return None
    episodes = [e for e in episodes if e.steps]
    if not episodes:
        ctx.err(doc, "E074", f"the log {file} holds no episode with steps", path)
        return None
    ctx.p.log_files.append((str(file), data))
    return episodes
