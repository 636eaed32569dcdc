"""Export and maintenance of the episode database: list, show, delete, export.

Episodes are named `RUN:INDEX` (the run's ordinal, the parameterization's index) besides
their stored id; every value is shown with its declared unit, which the column comments of
the schema carry (and Parquet exports carry as field metadata).
"""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ddl import Table, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import STATUSES
from rpllearn.db.store import EpisodeStore, command, episode_id, episode_label
from rpllearn.defaults import ExportFormat, StorageLayout, choose
from rpllearn.errors import StorageError
from rpllearn.logio import SIGNIFICANT_DIGITS
from rpllearn.spec.expr.sql import sql_quote as _q

__all__ = [
    "Deleted",
    "Episode",
    "RunSummary",
    "column_meta",
    "count_matching",
    "delete_episodes",
    "export",
    "format_deleted",
    "format_episode",
    "format_runs",
    "list_runs",
    "resolve_episode",
    "resolve_run",
    "show_episode",
]

_UNIT = re.compile(r"(?P<description>.*?)\s*\[(?P<unit>[^\[\]]+)\]")


@dataclass(frozen=True)
class ColumnMeta:
    """What a column holds: its description and declared unit (None: no unit declared)."""

    description: str | None
    unit: str | None


def _column_meta(table: Table) -> dict[str, ColumnMeta]:
    out = {}
    for c in table.columns:
        match = _UNIT.fullmatch(c.comment or "")
        if match:
            out[c.name] = ColumnMeta(match["description"] or None, match["unit"])
        else:
            out[c.name] = ColumnMeta(c.comment, None)
    return out


def column_meta(ir: ProjectIR) -> dict[str, dict[str, ColumnMeta]]:
    """Per table and column, its description and unit, from the schema's column comments."""
    return {t.name: _column_meta(t) for t in tables(ir)}


def _number(value: float) -> str:
    """A stored number as the spec declares it: 12 significant digits, as logs write it."""
    return f"{value:.{SIGNIFICANT_DIGITS}g}"


def _value(value: Any, unit: str | None) -> str:
    """A value for reading, with its unit (none for a dimensionless one)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, (bool, np.bool_)):
        text = "yes" if value else "no"
    elif isinstance(value, (float, np.floating)):
        text = _number(float(value))
    else:
        text = str(value)
    return f"{text} {unit}" if unit and unit != "1" else text


# --- list -------------------------------------------------------------------------------


@dataclass
class RunSummary:
    """A collection run as `experiences list` shows it."""

    ordinal: int
    key: str
    mode: str
    source: str | None
    episodes: int
    succeeded: int
    aborted: int
    failed: int
    informative: int
    ranges: list[tuple[int, int]] = field(default_factory=list)  # parameterization indices

    def ids(self, limit: int | None = None) -> str:
        """Its episodes as `RUN:INDEX` ranges: `1:0-1:532`, or the first `limit` ranges."""
        if not self.ranges:
            return "-"
        shown = self.ranges if limit is None else self.ranges[:limit]
        text = ", ".join(
            f"{self.ordinal}:{lo}" if lo == hi else f"{self.ordinal}:{lo}-{self.ordinal}:{hi}"
            for lo, hi in shown
        )
        more = len(self.ranges) - len(shown)
        return text + (f" and {more} more ranges" if more else "")

    def span(self) -> str:
        """Its first and last episode, `1:0-1:532`, and `(gaps)` if some between are missing."""
        if len(self.ranges) < 2:
            return self.ids()
        lo, hi = self.ranges[0][0], self.ranges[-1][1]
        return f"{self.ordinal}:{lo}-{self.ordinal}:{hi} (gaps)"


def list_runs(store: EpisodeStore) -> list[RunSummary]:
    """Every run, in collection order, with its episode counts and id ranges."""
    rows = store.query(
        """
        SELECT r.ordinal, r.run_id, r.mode, r.source, count(e.episode_id),
               count(*) FILTER (WHERE e.status = 'succeeded'),
               count(*) FILTER (WHERE e.status = 'aborted'),
               count(*) FILTER (WHERE e.status = 'failed'),
               count(*) FILTER (WHERE e.informative)
        FROM runs r LEFT JOIN episodes e USING (run_id)
        GROUP BY ALL ORDER BY r.ordinal
        """
    )
    runs: dict[str, RunSummary] = {}
    for ordinal, key, mode, source, *counts in rows:
        n, succeeded, aborted, failed, informative = map(int, counts)
        runs[key] = RunSummary(
            int(ordinal), str(key), str(mode), source, n, succeeded, aborted, failed, informative
        )
    # contiguous index ranges: an index minus its rank is constant along a range
    for key, lo, hi in store.query(
        """
        SELECT run_id, min(param_index), max(param_index) FROM (
            SELECT run_id, param_index,
                   param_index - row_number() OVER (PARTITION BY run_id ORDER BY param_index) AS g
            FROM episodes)
        GROUP BY run_id, g ORDER BY run_id, 2
        """
    ):
        runs[str(key)].ranges.append((int(lo), int(hi)))
    return list(runs.values())


_COUNTS = ("episodes", "succeeded", "aborted", "failed", "informative")


def format_runs(runs: Sequence[RunSummary], db: Path) -> list[str]:
    """The runs as lines of text: one row of numbers per run, its key on the line below
    (so the table fits 80 columns whatever the length of the keys)."""
    if not runs:
        return [f"no runs in {db}"]
    ids = [r.span() for r in runs]
    id_width = max(len("ids"), *map(len, ids))
    run_width = max(len("run"), *(len(str(r.ordinal)) for r in runs))
    widths = [max(len(h), *(len(str(getattr(r, h))) for r in runs)) for h in _COUNTS]
    lines = [
        "  ".join(
            ["run".rjust(run_width), "ids".ljust(id_width)]
            + [h.rjust(w) for h, w in zip(_COUNTS, widths, strict=True)]
        ).rstrip()
    ]
    for r, text in zip(runs, ids, strict=True):
        cells = [str(r.ordinal).rjust(run_width), text.ljust(id_width)]
        cells += [str(getattr(r, h)).rjust(w) for h, w in zip(_COUNTS, widths, strict=True)]
        lines.append("  ".join(cells))
        source = f" (from {r.source})" if r.source else ""
        lines.append(" " * (run_width + 2) + r.key + source)
    return lines


# --- show -------------------------------------------------------------------------------


def resolve_run(store: EpisodeStore, run: str) -> str:
    """The key of a run given by its key or by its number (as `experiences list` shows)."""
    if run.isdigit():
        rows = store.query("SELECT run_id FROM runs WHERE ordinal = ?", [min(int(run), 2**63 - 1)])
        if rows:
            return str(rows[0][0])
    elif store.query("SELECT 1 FROM runs WHERE run_id = ?", [run]):
        return run
    runs = store.query("SELECT ordinal, run_id FROM runs ORDER BY ordinal")
    if not runs:
        raise StorageError(f"no run '{run}' in {store.path}: it holds no runs")
    held = ", ".join(f"{n} ({key})" for n, key in runs[:5])
    more = f" and {len(runs) - 5} more" if len(runs) > 5 else ""
    listing = command(store.ir, store.path, ["experiences", "list"])
    raise StorageError(f"no run '{run}' in {store.path}: it holds runs {held}{more} ({listing})")


def _holds(store: EpisodeStore) -> str:
    runs = list_runs(store)
    if not any(r.episodes for r in runs):
        return f"{store.path} holds no episodes"
    held = "; ".join(f"{r.ids(limit=5)} (run {r.key})" for r in runs if r.episodes)
    return f"{store.path} holds {held}"


def resolve_episode(
    store: EpisodeStore,
    episode: str | None = None,
    *,
    run: str | None = None,
    index: int | None = None,
) -> int:
    """The stored id of an episode given as `RUN:INDEX`, as its stored id, or as a run
    (key or number) and an index."""
    if episode is not None and (run is not None or index is not None):
        raise StorageError("give the episode as --episode, or as --run and --index, not both")
    if episode is None:
        if run is None or index is None:
            raise StorageError("give the episode as --episode RUN:INDEX, or --run and --index")
        key = resolve_run(store, run)
        ordinal = store.query("SELECT ordinal FROM runs WHERE run_id = ?", [key])[0][0]
        eid, label = episode_id(int(ordinal), index), f"{ordinal}:{index}"
    else:
        match = re.fullmatch(r"\s*(\d+)\s*:\s*(\d+)\s*|\s*(\d+)\s*", episode)
        if match is None:
            raise StorageError(
                f"episode '{episode}' is neither RUN:INDEX (as 1:0) nor a stored episode id"
            )
        if match[3] is not None:
            eid = int(match[3])
            label = f"with id {eid} (RUN:INDEX {episode_label(eid)})"
        else:
            eid = episode_id(int(match[1]), int(match[2]))
            label = f"{int(match[1])}:{int(match[2])}"
    if eid >= 2**63 or not store.query("SELECT 1 FROM episodes WHERE episode_id = ?", [eid]):
        first = store.query("SELECT min(episode_id) FROM episodes")[0][0]
        example = f"; e.g. --episode {episode_label(int(first))}" if first is not None else ""
        raise StorageError(f"no episode {label}: {_holds(store)}{example}")
    return eid


@dataclass
class Episode:
    """One stored episode: its row, its raw steps, and the units of both."""

    row: dict[str, Any]
    steps: dict[str, NDArray[Any]]
    units: dict[str, str | None]
    step_units: dict[str, str | None]

    @property
    def n_steps(self) -> int:
        return len(self.steps.get("step", ()))


def show_episode(store: EpisodeStore, eid: int) -> Episode:
    """One episode's row and its raw steps (declared units)."""
    rows = store.arrays("SELECT * FROM episodes WHERE episode_id = ?", [eid])
    if len(rows.get("episode_id", ())) == 0:
        raise StorageError(f"no episode {episode_label(eid)} (id {eid}): {_holds(store)}")
    steps = store.arrays("SELECT * FROM raw_steps WHERE episode_id = ? ORDER BY step", [eid])
    steps.pop("episode_id", None)
    meta = column_meta(store.ir)
    return Episode(
        {k: v[0].item() if isinstance(v[0], np.generic) else v[0] for k, v in rows.items()},
        steps,
        {k: m.unit for k, m in meta["episodes"].items()},
        {k: m.unit for k, m in meta["raw_steps"].items()},
    )


def format_episode(ep: Episode, max_steps: int, width: int = 80) -> list[str]:
    """An episode as lines of text: `name: value unit`, then a table of its first steps
    (in blocks of columns no wider than `width`, each led by the step number)."""
    eid = int(ep.row["episode_id"])
    lines = [f"episode: {episode_label(eid)} (id {eid})"]
    for name, value in ep.row.items():
        if name != "episode_id":
            lines.append(f"{name}: {_value(value, ep.units.get(name))}")
    shown = min(max_steps, ep.n_steps)
    lines.append(f"raw steps: first {shown} of {ep.n_steps}")
    if shown == 0:
        return lines
    heads = [
        f"{c} [{ep.step_units[c]}]" if ep.step_units.get(c) not in (None, "1") else c
        for c in ep.steps
    ]
    cells = [
        [f"{v:.6g}" if isinstance(v, float) else str(v) for v in ep.steps[c][:shown].tolist()]
        for c in ep.steps
    ]
    widths = [max(len(h), *map(len, col)) for h, col in zip(heads, cells, strict=True)]
    blocks: list[list[int]] = [[0]]
    for c in range(1, len(heads)):
        used = sum(widths[k] + 2 for k in blocks[-1])
        if len(blocks[-1]) > 1 and used + widths[c] > width:
            blocks.append([0])
        blocks[-1].append(c)
    for b, block in enumerate(blocks):
        if b:
            lines.append("")
        lines.append("  ".join(heads[c].rjust(widths[c]) for c in block))
        for i in range(shown):
            lines.append("  ".join(cells[c][i].rjust(widths[c]) for c in block))
    return lines


# --- delete -----------------------------------------------------------------------------


def _where(
    run: str | None, status: str | None, experience_class: str | None
) -> tuple[str, list[Any]]:
    clauses, params = [], []
    for column, value in (
        ("run_id", run),
        ("status", status),
        ("experience_class", experience_class),
    ):
        if value is not None:
            clauses.append(f"{column} = ?")
            params.append(value)
    return (" WHERE " + " AND ".join(clauses)) if clauses else "", params


def count_matching(
    store: EpisodeStore,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
) -> int:
    """How many episodes match every filter given (an unknown name is an error, as in
    `export` and `delete_episodes`)."""
    run = _check_filter(store, run, status, experience_class, "nothing matches")
    return _count(store, *_where(run, status, experience_class))


def _count(store: EpisodeStore, where: str, params: list[Any]) -> int:
    ((n,),) = store.query(f"SELECT count(*) FROM episodes{where}", params)
    return int(n)


def _filter_text(run: str | None, status: str | None, experience_class: str | None) -> str:
    given = [
        f"{flag} {value}"
        for flag, value in (
            ("--run", run),
            ("--status", status),
            ("--experience-class", experience_class),
        )
        if value is not None
    ]
    return f" {' '.join(given)}" if given else " (the database holds none)"


@dataclass
class Deleted:
    """What `delete_episodes` deleted (or, in a dry run, would delete): episodes, how many
    of each run, and the runs left without episodes."""

    episodes: int
    runs: list[str] = field(default_factory=list)
    by_run: dict[str, int] = field(default_factory=dict)
    dry_run: bool = False


def _check_filter(
    store: EpisodeStore,
    run: str | None,
    status: str | None,
    experience_class: str | None,
    nothing: str,
) -> str | None:
    """A filter naming a status, class or run that does not exist is an error (a typo);
    returns the run's key (a run may be given by its number)."""
    if status is not None and status not in STATUSES:
        raise StorageError(f"no status '{status}' (succeeded, aborted or failed); {nothing}")
    if experience_class is not None:
        known = {c.name for c in store.ir.classes}
        known |= {r[0] for r in store.query("SELECT DISTINCT experience_class FROM episodes")}
        if experience_class not in known:
            raise StorageError(
                f"no experience class '{experience_class}' (known: {', '.join(sorted(known))}); "
                f"{nothing}"
            )
    if run is None:
        return None
    try:
        return resolve_run(store, run)
    except StorageError as exc:
        raise StorageError(f"{exc}; {nothing}") from None


def _plan(store: EpisodeStore, where: str, params: list[Any], run: str | None) -> Deleted:
    by_run = {
        str(k): int(n)
        for k, n in store.query(
            f"SELECT run_id, count(*) FROM episodes{where} GROUP BY run_id", params
        )
    }
    touched = set(by_run) | ({run} if run is not None else set())
    left = {
        str(k): int(n)
        for k, n in store.query("SELECT run_id, count(*) FROM episodes GROUP BY run_id")
    }
    order = [str(r[0]) for r in store.query("SELECT run_id FROM runs ORDER BY ordinal")]
    emptied = [k for k in order if k in touched and left.get(k, 0) == by_run.get(k, 0)]
    return Deleted(sum(by_run.values()), emptied, {k: by_run[k] for k in order if k in by_run})


def delete_episodes(
    store: EpisodeStore,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
    dry_run: bool = False,
) -> Deleted:
    """Delete matching episodes with their raw and abstract rows, and the runs they leave
    without episodes (so that collecting such a run again starts it anew, with any
    options); returns what was deleted. A dry run returns what would be, and deletes
    nothing. `run` is a run's key or number.

    In the Parquet layout the files of whole shards deleted leave the manifest, files of
    shards partly deleted are rewritten without the rows (`EpisodeStore.drop_rows`), in
    the same transaction; the files no longer named are removed after it commits (a kill
    in between leaves them to the next opening for writing, which removes them).
    """
    if run is None and status is None and experience_class is None:
        raise StorageError("give --run, --status or --experience-class to choose what to delete")
    run = _check_filter(store, run, status, experience_class, "nothing deleted")
    where, params = _where(run, status, experience_class)
    if dry_run:
        plan = _plan(store, where, params, run)
        plan.dry_run = True
        return plan
    ids = f"SELECT episode_id FROM episodes{where}"
    obsolete: list[Path] = []
    with store.transaction():
        plan = _plan(store, where, params, run)
        if store.layout is StorageLayout.parquet:
            obsolete = store.drop_rows(where, params)
        else:
            # The abstract experiences are views over the raw steps: they go with them.
            store.query(f"DELETE FROM raw_steps WHERE episode_id IN ({ids})", params)
            store.query(f"DELETE FROM episodes{where}", params)
        for key in plan.runs:
            store.forget_run(key)
    for path in obsolete:
        path.unlink(missing_ok=True)
    if store.root is not None:
        _remove_empty_dirs(obsolete, store.root)
    return plan


def _remove_empty_dirs(files: list[Path], root: Path) -> None:
    """The directories of the removed files (a table's, then its run's) that are left
    empty go too; the database's own directory `root` stays."""
    dirs = {p.parent for p in files} | {p.parent.parent for p in files}
    for d in sorted(dirs, key=lambda p: len(p.parts), reverse=True):
        if root in d.parents:
            with contextlib.suppress(OSError):  # not empty: another shard's files
                d.rmdir()


def format_deleted(deleted: Deleted, db: Path) -> list[str]:
    """What was (or would be) deleted, as lines of text."""
    verb = "would delete" if deleted.dry_run else "deleted"
    runs = "; ".join(f"{n} of run {k}" for k, n in deleted.by_run.items())
    n = f"{deleted.episodes} episode{'' if deleted.episodes == 1 else 's'}"
    lines = [f"{verb} {n} from {db}" + (f": {runs}" if runs else "")]
    lines += [f"{verb} run {k} (no episodes left)" for k in deleted.runs]
    if deleted.dry_run:
        lines.append("nothing deleted (dry run)")
    return lines


# --- export -----------------------------------------------------------------------------


def export(
    compiled: Compiled,
    store: EpisodeStore,
    out: Path,
    fmt: ExportFormat | str,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
) -> list[Path]:
    """Export episodes: Parquet (one file per table), JSON Lines or the paper's log format.

    Parquet fields carry the column's `unit` and `description` as field metadata, and each
    file its table's `description`; `run` is a run's key or number.
    """
    fmt = choose(ExportFormat, fmt, "export format")
    given = _filter_text(run, status, experience_class)
    run = _check_filter(store, run, status, experience_class, "nothing exported")
    where, params = _where(run, status, experience_class)
    if _count(store, where, params) == 0:
        raise StorageError(
            f"no episode matches{given}; nothing exported (what {out} holds is left as it is)"
        )
    out.mkdir(parents=True, exist_ok=True)
    if fmt is ExportFormat.parquet:
        written = []
        for t in tables(store.ir):
            if t.name in ("schema_version", "runs"):
                sql = f'SELECT * FROM "{t.name}"'
                args: Sequence[Any] = []
            elif t.name == "episodes":
                sql, args = f"SELECT * FROM episodes{where} ORDER BY episode_id", params
            else:  # raw steps, and each abstraction as these specs compute it
                sql = (
                    f"SELECT * FROM {t.source} WHERE episode_id IN "
                    f"(SELECT episode_id FROM episodes{where}) ORDER BY episode_id, step"
                )
                args = params
            path = out / f"{t.name}.parquet"
            _write_parquet(store, t, sql, args, path)
            written.append(path)
        return written
    log = compiled.module("log")
    episodes_table = next(t for t in tables(store.ir) if t.name == "episodes")
    param_cols = [
        c for c in episodes_table.column_names if c.startswith("param_") and c != "param_index"
    ]
    episodes = store.arrays(
        f"SELECT episode_id, experience_class, status"
        f"{''.join(f', {_q(c)}' for c in param_cols)} FROM episodes{where} ORDER BY episode_id",
        params,
    )
    steps = store.arrays(
        f"SELECT * FROM raw_steps WHERE episode_id IN (SELECT episode_id FROM episodes{where}) "
        "ORDER BY episode_id, step",
        params,
    )
    percept = [n for n, _ in log.PERCEPT_KEYS]
    command = [n for n, _ in log.COMMAND_KEYS]
    bounds: NDArray[np.intp] = np.searchsorted(steps["episode_id"], episodes["episode_id"])
    jsonl = fmt is ExportFormat.jsonl
    path = out / f"experiences.{'jsonl' if jsonl else 'log'}"
    write = log.write_jsonl if jsonl else log.write_paper
    with path.open("w", encoding="utf-8") as fh:
        for k, eid in enumerate(episodes.get("episode_id", [])):
            lo = int(bounds[k])
            hi = int(bounds[k + 1]) if k + 1 < len(bounds) else len(steps["episode_id"])
            # The episode's parameters (declared units) in its start marker, so that a
            # passive collection of the export finds the detect parameters' values there.
            known = {c[len("param_") :]: float(episodes[c][k]) for c in param_cols}
            exp = log.RawExperience(
                str(episodes["experience_class"][k]),
                int(eid),
                str(episodes["status"][k]),
                params={name: v for name, v in known.items() if math.isfinite(v)},
            )
            for i in range(lo, hi):
                exp.steps.append(
                    log.RawStep(
                        float(steps["t"][i]),
                        {n: float(steps[n][i]) for n in percept},
                        {n: float(steps[n][i]) for n in command},
                    )
                )
            fh.write(write(exp))
    return [path]


def _field_metadata(meta: ColumnMeta) -> dict[bytes, bytes]:
    out = {}
    if meta.unit is not None:
        out[b"unit"] = meta.unit.encode()
    if meta.description is not None:
        out[b"description"] = meta.description.encode()
    return out


def _write_parquet(
    store: EpisodeStore, table: Table, sql: str, params: Sequence[Any], path: Path
) -> None:
    """Write a query's result to `path`, streamed, with units and descriptions."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema, batches = store.record_batches(sql, params)
    meta = _column_meta(table)
    schema = pa.schema(
        [f.with_metadata(_field_metadata(meta[f.name])) if f.name in meta else f for f in schema],
        metadata={b"description": table.comment.encode()} if table.comment else None,
    )
    with pq.ParquetWriter(path, schema) as writer:
        for batch in batches:
            writer.write_batch(pa.RecordBatch.from_arrays(batch.columns, schema=schema))
