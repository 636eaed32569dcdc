"""What a database file is, found out before anything is written to it.

A file of another format, a damaged or truncated one, one of other contents than
rpllearn's tables, with tables of other specs or of another schema version is refused and
left as it is; a missing or 0-byte file (left by a failed first creation) is no database
yet.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from pathlib import Path

from rpllearn.compiler.ddl import SCHEMA_VERSION, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.connection import connect, damaged, duckdb, storage_error
from rpllearn.db.layout import (
    ABSTRACT_VIEW_PREFIX,
    LAYOUT_TABLES,
    MACRO_PREFIX,
    RUN_SPECS,
    episode_tables,
)
from rpllearn.db.naming import command
from rpllearn.errors import StorageError

__all__ = [
    "check_contents",
    "check_tables",
    "check_version",
    "file_state",
    "inspect",
    "open_connection",
    "remove_empty",
]


_MAGIC = b"DUCK"  # bytes 8..12 of a DuckDB file (its main header)
_BLOCKS_START = 3 * 4096  # its blocks follow the main header and two database headers
_CATALOG = """
SELECT 'table', schema_name, table_name FROM duckdb_tables()
    WHERE database_name = current_database() AND NOT internal AND NOT temporary
UNION ALL SELECT 'view', schema_name, view_name FROM duckdb_views()
    WHERE database_name = current_database() AND NOT internal AND NOT temporary
UNION ALL SELECT 'sequence', schema_name, sequence_name FROM duckdb_sequences()
    WHERE database_name = current_database() AND NOT temporary
UNION ALL SELECT 'macro', schema_name, function_name FROM duckdb_functions()
    WHERE database_name = current_database() AND NOT internal
    AND function_type IN ('macro', 'table_macro')
UNION ALL SELECT 'type', schema_name, type_name FROM duckdb_types()
    WHERE database_name = current_database() AND NOT internal
UNION ALL SELECT 'schema', schema_name, schema_name FROM duckdb_schemas()
    WHERE database_name = current_database() AND NOT internal
"""


def _not_duckdb(path: Path, head: bytes, size: int) -> StorageError:
    kind = (
        "a SQLite database"
        if head.startswith(b"SQLite format 3\x00")
        else f"a file of {size} bytes in another format"
    )
    return StorageError(
        f"{path} is not a DuckDB database ({kind}, not a valid DuckDB database file); "
        "rpllearn leaves it untouched: give another --db"
    )


def file_state(path: Path) -> str:
    """'missing', 'empty' (0 bytes) or 'duckdb'; a file of another format is reported
    without DuckDB opening it."""
    try:
        size = path.stat().st_size
        if size == 0 or path.is_dir():
            return "empty" if size == 0 else "duckdb"  # DuckDB names a directory itself
        with path.open("rb") as fh:
            head = fh.read(16)
    except FileNotFoundError:
        return "missing"
    except OSError as exc:
        raise StorageError(f"cannot open the episode database {path}: {exc.strerror}") from None
    if head[8:12] != _MAGIC:
        raise _not_duckdb(path, head, size)
    return "duckdb"  # damage further in is found (and reported) as DuckDB reads it


def _describe(objects: Sequence[tuple[str, str, str]]) -> str:
    names = [f"{k} {n if s == 'main' or k == 'schema' else f'{s}.{n}'}" for k, s, n in objects]
    more = f" and {len(names) - 5} more" if len(names) > 5 else ""
    return ", ".join(names[:5]) + more


def open_connection(path: Path, read_only: bool) -> duckdb.DuckDBPyConnection:
    """A connection to the database `path`; DuckDB's errors as StorageErrors."""
    try:
        return connect(path, read_only)
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot open the episode database") from None


def remove_empty(path: Path) -> None:
    """Remove a 0-byte file, so that DuckDB creates the database in its place."""
    wal = path.with_name(path.name + ".wal")
    if wal.exists() and wal.stat().st_size > 0:
        raise damaged(path, f"an empty file, but a write-ahead log {wal.name}")
    try:
        # DuckDB locks the file before it reads it: a creation under way elsewhere (which
        # would leave the file empty for a moment) is reported as a lock, not removed.
        connect(path, False).close()
    except duckdb.Error as exc:
        if "not a valid DuckDB database" not in str(exc):
            raise storage_error(path, exc, "cannot open the episode database") from None
    else:
        return  # this DuckDB makes a database of an empty file itself
    with contextlib.suppress(FileNotFoundError):
        if path.stat().st_size == 0:
            path.unlink()


def inspect(path: Path, ir: ProjectIR) -> None:
    """Check an existing database through a read-only connection, before writing."""
    try:
        con = connect(path, True)
    except duckdb.ConnectionException as exc:
        if "different configuration" in str(exc):
            return  # open for writing in this process: the writing connection checks it
        raise storage_error(path, exc, "cannot open the episode database") from None
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot open the episode database") from None
    try:
        check_contents(con, path, ir, check_size=True)
    finally:
        con.close()


def check_contents(
    con: duckdb.DuckDBPyConnection, path: Path, ir: ProjectIR, *, check_size: bool
) -> set[str]:
    """The database holds this project's tables and nothing else; returns those present.

    An empty database (no tables, views, ... at all) returns the empty set. With
    `check_size` (a connection that sees the file as it is on disk, not the writes of
    another connection of this process), a truncated file is reported as damaged.
    """
    try:
        objects = [(str(k), str(s), str(n)) for k, s, n in con.execute(_CATALOG).fetchall()]
        present = check_tables(con, path, ir)
        if "schema_version" not in present:
            if objects:
                raise StorageError(
                    f"{path} is not an rpllearn episode database: it holds "
                    f"{_describe(objects)}; rpllearn leaves it untouched: give another --db"
                )
            return set()
        check_version(con, path, ir)  # an old schema is reported, not migrated by DDL
        if check_size:
            _check_not_truncated(con, path, present)
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot read the episode database") from None
    # Views: the abstract experiences in every layout (those of abstractions the specs no
    # longer have too: the next run stored drops them), every episode table in the Parquet
    # layout's; macros: those the views call.
    views = {t.name for t in episode_tables(ir)} if "storage" in present else set()
    extra = [
        o
        for o in objects
        if not (
            o[1] == "main"
            and (
                (o[0] == "table" and o[2] in present)
                or (o[0] == "view" and (o[2] in views or o[2].startswith(ABSTRACT_VIEW_PREFIX)))
                or (o[0] == "macro" and o[2].startswith(MACRO_PREFIX))
            )
        )
    ]
    theirs = [
        o for o in extra if o[0] == "table" and o[1] == "main" and o[2].startswith("abstract_")
    ]
    if extra and extra == theirs:
        raise StorageError(
            f"{_describe(theirs)} in {path} {'was' if len(theirs) == 1 else 'were'} "
            "made by other specs (no experience class of this project stores it); use "
            "another --db for this project"
        )
    if extra:
        raise StorageError(
            f"{path} is not an rpllearn episode database: beside rpllearn's tables it "
            f"holds {_describe(extra)}; rpllearn leaves it untouched: give another --db"
        )
    return present


def _check_not_truncated(con: duckdb.DuckDBPyConnection, path: Path, present: set[str]) -> None:
    """Every block the tables' data lies in is within the file: it is not truncated.

    (Without this, DuckDB finds a truncation only when a query reads a missing block,
    or never, when rpllearn writes over it.) The header's block count is no bound: a
    checkpoint may cut free blocks off the end of the file.
    """
    row = con.execute(
        "SELECT block_size FROM pragma_database_size() WHERE database_name = current_database()"
    ).fetchone()
    if row is None or row[0] is None:
        return
    last = -1
    stored = {
        str(r[0])
        for r in con.execute(
            "SELECT table_name FROM duckdb_tables() WHERE database_name = current_database()"
        ).fetchall()
    }
    for table in sorted(present & stored):  # a view's rows lie in its files
        used = con.execute(
            "SELECT max(block_id) FROM pragma_storage_info(?)", [f"main.{table}"]
        ).fetchone()
        if used is not None and used[0] is not None:
            last = max(last, int(used[0]))
    need = _BLOCKS_START + (last + 1) * int(row[0])
    size = path.stat().st_size
    if last >= 0 and size < need:
        raise damaged(path, f"truncated: {size} bytes, its tables need {need}")


def check_version(con: duckdb.DuckDBPyConnection, path: Path, ir: ProjectIR) -> None:
    """The database has this rpllearn's schema version; an earlier one is refused with the
    command that upgrades it."""
    try:
        row = con.execute("SELECT version FROM schema_version LIMIT 1").fetchone()
    except duckdb.CatalogException:
        raise StorageError(f"{path} is not an rpllearn episode database") from None
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot read the episode database") from None
    if row is not None and row[0] == 1:
        upgrade = command(ir, path, ["experiences", "upgrade"])
        raise StorageError(
            f"{path} has schema version 1, which stored the abstract experiences as rows; "
            f"this rpllearn computes them from the raw steps (schema version {SCHEMA_VERSION}). "
            f"Upgrade it in place (its episodes, raw steps and runs stay as they are): {upgrade}"
        )
    if row is None or row[0] != SCHEMA_VERSION:
        raise StorageError(
            f"{path} has schema version {row[0] if row else 'none'}, this rpllearn "
            f"expects {SCHEMA_VERSION}"
        )


def check_tables(con: duckdb.DuckDBPyConnection, path: Path, ir: ProjectIR) -> set[str]:
    """Every table of this project's schema that exists has this project's columns.

    Returns the names of the schema's tables that exist. A `schema_version` of other
    columns is not rpllearn's: it is left out, so the database counts as foreign.
    """
    # The abstract experiences' views are not checked: a run of these specs replaces them.
    stored = [t for t in tables(ir) if t.stored]
    expected = {t.name: t.column_names for t in (*stored, *LAYOUT_TABLES, RUN_SPECS)}
    have: dict[str, list[str]] = {}
    for table, column in con.execute(
        "SELECT table_name, column_name FROM duckdb_columns() "
        "WHERE database_name = current_database() AND schema_name = 'main' "
        "ORDER BY table_name, column_index"
    ).fetchall():
        if table in expected:
            have.setdefault(table, []).append(column)
    if tuple(have.get("schema_version", ())) != expected["schema_version"]:
        have.pop("schema_version", None)
        return set(have)  # no rpllearn database: reported with everything it holds
    for name, cols in have.items():
        if tuple(cols) != expected[name]:
            raise StorageError(
                f"table {name} in {path} was made by other specs (columns "
                f"{', '.join(cols)}); use another --db for this project"
            )
    return set(have)
