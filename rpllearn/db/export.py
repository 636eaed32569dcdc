"""Export and maintenance of the episode database: list, show, delete, export."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import STATUSES
from rpllearn.db.store import EpisodeStore
from rpllearn.defaults import ExportFormat, StorageLayout, one_of
from rpllearn.errors import StorageError

__all__ = ["Deleted", "delete_episodes", "export", "list_runs", "show_episode"]


def list_runs(store: EpisodeStore) -> list[tuple[Any, ...]]:
    """Per run: key, class, mode, episodes, succeeded, aborted, failed, informative."""
    return store.query(
        """
        SELECT r.run_id, r.experience_class, r.mode, count(e.episode_id),
               count(*) FILTER (WHERE e.status = 'succeeded'),
               count(*) FILTER (WHERE e.status = 'aborted'),
               count(*) FILTER (WHERE e.status = 'failed'),
               count(*) FILTER (WHERE e.informative)
        FROM runs r LEFT JOIN episodes e USING (run_id)
        GROUP BY r.run_id, r.experience_class, r.mode, r.ordinal ORDER BY r.ordinal
        """
    )


def show_episode(store: EpisodeStore, episode_id: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """One episode's row and its raw steps (declared units)."""
    rows = store.arrays("SELECT * FROM episodes WHERE episode_id = ?", [episode_id])
    if len(rows.get("episode_id", ())) == 0:
        raise StorageError(f"no episode {episode_id}")
    steps = store.arrays("SELECT * FROM raw_steps WHERE episode_id = ? ORDER BY step", [episode_id])
    return {k: v[0] for k, v in rows.items()}, steps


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


@dataclass
class Deleted:
    """What `delete_episodes` deleted: episodes, and the runs left without episodes."""

    episodes: int
    runs: list[str] = field(default_factory=list)


def _check_filter(
    store: EpisodeStore, run: str | None, status: str | None, experience_class: str | None
) -> None:
    """A filter naming a status, class or run that does not exist is an error (a typo)."""
    if status is not None and status not in STATUSES:
        raise StorageError(f"no status '{status}' (succeeded, aborted or failed); nothing deleted")
    if experience_class is not None:
        known = {c.name for c in store.ir.classes}
        known |= {r[0] for r in store.query("SELECT DISTINCT experience_class FROM episodes")}
        if experience_class not in known:
            raise StorageError(
                f"no experience class '{experience_class}' (known: {', '.join(sorted(known))}); "
                "nothing deleted"
            )
    if run is not None and not store.query("SELECT 1 FROM runs WHERE run_id = ?", [run]):
        raise StorageError(
            f"no run '{run}' in {store.path} ('rpllearn experiences list' shows the runs); "
            "nothing deleted"
        )


def delete_episodes(
    store: EpisodeStore,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
) -> Deleted:
    """Delete matching episodes with their raw and abstract rows, and the runs they leave
    without episodes (so that collecting such a run again starts it anew, with any
    options); returns what was deleted.

    In the Parquet layout the files of whole shards deleted leave the manifest, files of
    shards partly deleted are rewritten without the rows (`EpisodeStore.drop_rows`), in
    the same transaction; the files no longer named are removed after it commits (a kill
    in between leaves them to the next opening for writing, which removes them).
    """
    where, params = _where(run, status, experience_class)
    if not where:
        raise StorageError("give --run, --status or --experience-class to choose what to delete")
    _check_filter(store, run, status, experience_class)
    ids = f"SELECT episode_id FROM episodes{where}"
    n = store.query(f"SELECT count(*) FROM episodes{where}", params)[0][0]
    obsolete: list[Path] = []
    with store.transaction():
        touched = {
            r[0] for r in store.query(f"SELECT DISTINCT run_id FROM episodes{where}", params)
        }
        if run is not None:
            touched.add(run)  # a run without episodes (killed before its first shard) too
        if store.layout is StorageLayout.parquet:
            obsolete = store.drop_rows(where, params)
        else:
            for t in tables(store.ir):
                if t.name.startswith("abstract_") or t.name == "raw_steps":
                    store.query(f'DELETE FROM "{t.name}" WHERE episode_id IN ({ids})', params)
            store.query(f"DELETE FROM episodes{where}", params)
        emptied = [
            str(r[0])
            for r in store.query(
                "SELECT run_id FROM runs WHERE run_id NOT IN (SELECT run_id FROM episodes) "
                "ORDER BY ordinal"
            )
            if r[0] in touched
        ]
        for key in emptied:
            store.query("DELETE FROM runs WHERE run_id = ?", [key])
    for path in obsolete:
        path.unlink(missing_ok=True)
    return Deleted(int(n), emptied)


def _export_format(name: ExportFormat | str) -> ExportFormat:
    """The export format of a name, as callers outside the command line give it."""
    try:
        return ExportFormat(name)
    except ValueError:
        raise StorageError(f"unknown export format '{name}' ({one_of(ExportFormat)})") from None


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
    """Export episodes: Parquet (one file per table), JSON Lines or the paper's log format."""
    fmt = _export_format(fmt)
    where, params = _where(run, status, experience_class)
    out.mkdir(parents=True, exist_ok=True)
    if fmt is ExportFormat.parquet:
        written = []
        for t in tables(store.ir):
            if t.name in ("schema_version", "runs"):
                sql = f'SELECT * FROM "{t.name}"'
                args: Sequence[Any] = []
            elif t.name == "episodes":
                sql, args = f"SELECT * FROM episodes{where} ORDER BY episode_id", params
            else:
                sql = (
                    f'SELECT * FROM "{t.name}" WHERE episode_id IN '
                    f"(SELECT episode_id FROM episodes{where}) ORDER BY episode_id, step"
                )
                args = params
            path = out / f"{t.name}.parquet"
            store.query(f"COPY ({sql}) TO '{_sql_path(path)}' (FORMAT PARQUET)", args)
            written.append(path)
        return written
    log = compiled.module("log")
    episodes = store.arrays(
        f"SELECT episode_id, experience_class, status FROM episodes{where} ORDER BY episode_id",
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
            exp = log.RawExperience(
                str(episodes["experience_class"][k]), int(eid), str(episodes["status"][k])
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


def _sql_path(path: Path) -> str:
    return str(path).replace("'", "''")
