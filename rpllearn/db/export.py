"""Export and maintenance of the episode database: list, show, delete, export."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import StorageError

__all__ = ["delete_episodes", "export", "list_runs", "show_episode"]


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


def delete_episodes(
    store: EpisodeStore,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
) -> int:
    """Delete matching episodes with their raw and abstract rows; returns how many."""
    where, params = _where(run, status, experience_class)
    if not where:
        raise StorageError("give --run, --status or --experience-class to choose what to delete")
    ids = f"SELECT episode_id FROM episodes{where}"
    n = store.query(f"SELECT count(*) FROM episodes{where}", params)[0][0]
    with store.transaction():
        for t in tables(store.ir):
            if t.name.startswith("abstract_") or t.name == "raw_steps":
                store.query(f'DELETE FROM "{t.name}" WHERE episode_id IN ({ids})', params)
        store.query(f"DELETE FROM episodes{where}", params)
    return int(n)


def export(
    compiled: Compiled,
    store: EpisodeStore,
    out: Path,
    fmt: str,
    *,
    run: str | None = None,
    status: str | None = None,
    experience_class: str | None = None,
) -> list[Path]:
    """Export episodes: Parquet (one file per table), JSON Lines or the paper's log format."""
    if fmt not in ("parquet", "jsonl", "paper"):
        raise StorageError(f"unknown export format '{fmt}' (parquet, jsonl or paper)")
    where, params = _where(run, status, experience_class)
    out.mkdir(parents=True, exist_ok=True)
    if fmt == "parquet":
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
            store.con.execute(f"COPY ({sql}) TO '{_sql_path(path)}' (FORMAT PARQUET)", list(args))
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
    path = out / f"experiences.{'jsonl' if fmt == 'jsonl' else 'log'}"
    write = log.write_jsonl if fmt == "jsonl" else log.write_paper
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
