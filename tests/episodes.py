"""Reading an episode database back in tests: every table's rows in a total order, and the
abstract rows that do not match a raw step."""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from pathlib import Path

import duckdb

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore

Rows = list[tuple[object, ...]]


def table_names(con: duckdb.DuckDBPyConnection) -> list[str]:
    """The tables and views of a DuckDB connection, sorted (the abstract experiences are
    views)."""
    rows = con.execute(
        "SELECT table_name FROM duckdb_tables() UNION ALL "
        "SELECT view_name FROM duckdb_views() WHERE NOT internal"
    ).fetchall()
    return sorted(r[0] for r in rows)


def dump(db: Path, exclude: Mapping[str, str] | None = None) -> dict[str, Rows]:
    """Every table and view of a DuckDB file, rows in a total order; `exclude` leaves a
    column out of a table (table -> column)."""
    exclude = exclude or {}
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return {
            t: con.execute(
                f"SELECT * {f'EXCLUDE ({exclude[t]}) ' if t in exclude else ''}"
                f'FROM "{t}" ORDER BY ALL'
            ).fetchall()
            for t in table_names(con)
        }


def dump_project(compiled: Compiled, db: Path) -> dict[str, Rows]:
    """Every table of the project's schema as rpllearn reads it (a Parquet layout's files
    included), rows in a total order."""
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        return {
            t.name: store.query(f'SELECT * FROM "{t.name}" ORDER BY ALL')
            for t in tables(compiled.ir)
        }


def unmatched_abstract_rows(con: duckdb.DuckDBPyConnection, table: str) -> int:
    """Rows of an abstract table without a raw step of an informative episode, and raw steps
    of informative episodes without a row: 0 when there is one row per such step."""
    row = con.execute(
        f"""
        SELECT count(*) FROM (
            SELECT r.* FROM raw_steps r JOIN episodes e USING (episode_id)
            WHERE e.informative
        ) r
        FULL JOIN "{table}" a USING (episode_id, step)
        WHERE r.episode_id IS NULL OR a.episode_id IS NULL
        """
    ).fetchone()
    assert row is not None
    return int(row[0])
