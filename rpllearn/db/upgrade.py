"""Upgrading an episode database of schema version 1 in place.

Version 1 stored the abstract experiences as rows (tables in the single-file layout,
Parquet files named by the manifest in the Parquet layout); version 2 computes them by
views over the raw steps (`rpllearn.compiler.views`). Upgrading drops the stored abstract
rows, creates the views and records version 2 in one transaction; the Parquet files of
the abstract rows are removed once it has committed (a kill in between leaves them to the
next opening for writing, which removes files no manifest row names). Episodes, raw steps
and runs stay as they are, and the views compute the abstract rows again from them.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path

from rpllearn.compiler.ddl import SCHEMA_VERSION, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.connection import duckdb, run_sql, storage_error
from rpllearn.db.layout import create_views, has_table, read_layout, refresh_views
from rpllearn.db.opening import check_tables, file_state, open_connection
from rpllearn.errors import StorageError

__all__ = ["UPGRADABLE", "Upgraded", "upgrade"]

#: The schema versions `upgrade` takes to `SCHEMA_VERSION`.
UPGRADABLE = (1,)


@dataclass
class Upgraded:
    """What an upgrade did: the version it found, the abstract tables whose stored rows it
    dropped (now views) and how many rows and files those were."""

    path: Path
    version: int
    tables: list[str] = field(default_factory=list)
    rows: int = 0
    files: int = 0


def _version(con: duckdb.DuckDBPyConnection, path: Path) -> int:
    try:
        row = con.execute("SELECT version FROM schema_version LIMIT 1").fetchone()
    except duckdb.CatalogException:
        raise StorageError(f"{path} is not an rpllearn episode database") from None
    if row is None:
        raise StorageError(f"{path} has no schema version: it is not an rpllearn episode database")
    return int(row[0])


def upgrade(path: Path, ir: ProjectIR) -> Upgraded:
    """Upgrade the episode database `path` of these specs to this schema version."""
    if file_state(path) != "duckdb":
        raise StorageError(f"no episode database at {path}")
    con = open_connection(path, read_only=False)
    try:
        version = _version(con, path)
        done = Upgraded(path, version)
        if version == SCHEMA_VERSION:
            return done
        if version not in UPGRADABLE:
            raise StorageError(
                f"{path} has schema version {version}; this rpllearn reads version "
                f"{SCHEMA_VERSION} and upgrades version {', '.join(map(str, UPGRADABLE))}"
            )
        check_tables(con, path, ir)  # abstract tables of other specs are refused
        root = read_layout(con, path, None, None)
        obsolete: list[Path] = []
        computed = [t.name for t in tables(ir) if not t.stored]
        con.execute("BEGIN TRANSACTION")
        for name in computed:
            if root is not None:  # the Parquet layout: a view over files of the manifest
                listed = run_sql(
                    con, path, "SELECT path, rows FROM shard_files WHERE table_name = ?", [name]
                )
                obsolete += [root / str(rel) for rel, _ in listed]
                done.rows += sum(int(n) for _, n in listed)
                con.execute("DELETE FROM shard_files WHERE table_name = ?", [name])
                con.execute(f'DROP VIEW IF EXISTS "{name}"')
            elif has_table(con, name):
                (count,) = con.execute(f'SELECT count(*) FROM "{name}"').fetchone() or (0,)
                done.rows += int(count)
                con.execute(f'DROP TABLE "{name}"')
            else:
                continue
            done.tables.append(name)
        if root is not None:  # the views of the stored tables, over the files named now
            refresh_views(con, path, ir, root)
        create_views(con, ir)
        con.execute("UPDATE schema_version SET version = ?", [SCHEMA_VERSION])
        con.execute("COMMIT")
        for file in obsolete:
            with contextlib.suppress(FileNotFoundError):
                file.unlink()
                done.files += 1
        con.execute("CHECKPOINT")  # the dropped rows' space is given back to the file
    except duckdb.Error as exc:
        with contextlib.suppress(duckdb.Error):
            con.execute("ROLLBACK")
        raise storage_error(path, exc, "cannot upgrade the episode database") from None
    finally:
        con.close()
    return done
