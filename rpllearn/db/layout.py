"""The Parquet layout of the episode database: its tables, manifest, views and files.

Every shard is a set of Parquet files (one a table) in a data directory; the database
holds a manifest of the published files (one row per shard and table) and views of the
episode tables over them. A file without a manifest row is never read, and an opening
for writing removes it.
"""

from __future__ import annotations

import contextlib
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rpllearn.compiler.ddl import Column, Table, create_view_sql, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.views import macro_ddl
from rpllearn.db.connection import damaged, duckdb, run_sql, storage_error
from rpllearn.db.shards import TMP_MARK, publish
from rpllearn.defaults import StorageLayout, choose
from rpllearn.errors import StorageError
from rpllearn.spec.expr.sql import sql_text as _lit

__all__ = [
    "ABSTRACT_VIEW_PREFIX",
    "LAYOUT_TABLES",
    "MACRO_PREFIX",
    "RUN_SPECS",
    "check_files",
    "clean",
    "create_table",
    "create_views",
    "default_data_dir",
    "drop_rows",
    "episode_tables",
    "has_table",
    "read_layout",
    "refresh_views",
    "views_current",
    "wanted_layout",
]


#: The tables of the Parquet layout, beside the project's: where the files are, and which
#: files are published (one row per shard and table; a file without a row is not read).
_STORAGE = Table(
    "storage",
    (
        Column("layout", "VARCHAR", False),
        Column("data_dir", "VARCHAR", False, "absolute path of the data directory"),
        Column("store_id", "VARCHAR", False, "this database's directory in it"),
    ),
)
_MANIFEST = Table(
    "shard_files",
    (
        Column("run_id", "VARCHAR", False),
        Column("shard", "BIGINT", False),
        Column("table_name", "VARCHAR", False),
        Column("path", "VARCHAR", False, "relative to the database's directory"),
        Column("rows", "BIGINT", False),
    ),
    ("table_name", "run_id", "shard"),
)
LAYOUT_TABLES = (_STORAGE, _MANIFEST)

#: Beside `runs`, in every layout: the digests of the specs a run was made from (sha256 per
#: spec file and document, as JSON), so that resuming from other specs says what changed.
#: Created with a run's first row; a database of an earlier version lacks it (and says less).
RUN_SPECS = Table(
    "run_specs",
    (
        Column("run_id", "VARCHAR", False),
        Column("digests", "VARCHAR", False, "sha256 per spec file and document, JSON"),
    ),
    ("run_id",),
)
_FILE_COLUMN = "_rpllearn_file"  # the path of the file a row was read from


def default_data_dir(db: Path) -> Path:
    """The data directory of the Parquet layout unless one is named: next to the database."""
    return db.with_name(db.name + ".data")


def episode_tables(ir: ProjectIR) -> list[Table]:
    """The tables that hold stored episode rows (views over files in the Parquet layout);
    the abstract experiences are views over these in every layout."""
    return [t for t in tables(ir) if t.stored and t.name not in ("schema_version", "runs")]


#: Prefixes of the views and macros rpllearn makes for the abstract experiences.
ABSTRACT_VIEW_PREFIX, MACRO_PREFIX = "abstract_", "rpllearn_"


def create_views(con: duckdb.DuckDBPyConnection, ir: ProjectIR) -> None:
    """(Re)create the macros and the views of the abstract experiences as these specs
    compute them, and drop views of abstractions these specs do not have."""
    computed = [t for t in tables(ir) if not t.stored]
    if computed:
        for statement in macro_ddl():
            con.execute(statement)
    for t in computed:
        con.execute(create_view_sql(t))
    names = {t.name for t in computed}
    for kind, name, _ in _definitions(con):
        if kind == "view" and name not in names:
            con.execute(f'DROP VIEW "{name}"')


_VIEWS = f"""
SELECT 'view', view_name, sql FROM duckdb_views()
    WHERE database_name = current_database() AND NOT internal AND NOT temporary
    AND starts_with(view_name, '{ABSTRACT_VIEW_PREFIX}')
UNION ALL SELECT 'macro', function_name, macro_definition FROM duckdb_functions()
    WHERE database_name = current_database() AND NOT internal AND function_type = 'macro'
    AND starts_with(function_name, '{MACRO_PREFIX}')
"""
_expected: dict[str, set[tuple[str, str, str]]] = {}


def _definitions(con: duckdb.DuckDBPyConnection) -> set[tuple[str, str, str]]:
    """The abstract views and rpllearn's macros of a database, as DuckDB renders them."""
    return {(str(k), str(n), str(d)) for k, n, d in con.execute(_VIEWS).fetchall()}


def views_current(con: duckdb.DuckDBPyConnection, ir: ProjectIR) -> bool:
    """Whether the database's abstract views (and their macros) are those these specs make,
    as DuckDB renders them (made once per specs in a scratch database to compare with)."""
    want = _expected.get(ir.sha256)
    if want is None:
        scratch = duckdb.connect()
        try:
            for t in tables(ir):
                if t.stored:
                    scratch.execute(create_table(t))
            create_views(scratch, ir)
            want = _expected[ir.sha256] = _definitions(scratch)
        finally:
            scratch.close()
    return _definitions(con) == want


def wanted_layout(
    layout: StorageLayout | str | None, data_dir: Path | None
) -> StorageLayout | None:
    """The layout asked for: None when neither a layout nor a data directory is named."""
    if layout is None:
        return StorageLayout.parquet if data_dir is not None else None
    chosen = choose(StorageLayout, layout, "layout")
    if data_dir is not None and chosen is not StorageLayout.parquet:
        raise StorageError("a data directory is for the Parquet layout (--layout parquet)")
    return chosen


def has_table(con: duckdb.DuckDBPyConnection, name: str) -> bool:
    """The database has a table `name` in its main schema."""
    row = con.execute(
        "SELECT count(*) FROM duckdb_tables() WHERE database_name = current_database() "
        "AND schema_name = 'main' AND table_name = ?",
        [name],
    ).fetchone()
    return row is not None and row[0] > 0


def read_layout(
    con: duckdb.DuckDBPyConnection, path: Path, wanted: StorageLayout | None, data_dir: Path | None
) -> Path | None:
    """The directory of the Parquet files of the database `path`, None in the single-file
    layout; checked against the layout (and data directory) asked for."""
    try:
        rows = (
            con.execute("SELECT data_dir, store_id FROM storage").fetchall()
            if has_table(con, "storage")
            else []
        )
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot read the episode database") from None
    if not rows:
        if wanted is StorageLayout.parquet:
            raise StorageError(
                f"the episode database {path} keeps its episodes in the database "
                "file (the single-file layout); collect into a new --db for the Parquet "
                "layout"
            )
        return None
    recorded = Path(str(rows[0][0]))
    if wanted is StorageLayout.single:
        raise StorageError(
            f"the episode database {path} keeps its episodes in Parquet files under "
            f"{recorded} (the Parquet layout); collect into a new --db for the single-file "
            "layout"
        )
    if data_dir is not None and data_dir.resolve() != recorded:
        raise StorageError(
            f"the episode database {path} keeps its Parquet files under {recorded}, "
            f"not {data_dir}: give --data-dir {recorded} or none"
        )
    return recorded / str(rows[0][1])


def check_files(con: duckdb.DuckDBPyConnection, path: Path, root: Path) -> None:
    """Every file the manifest names is there: a view would skip a missing one."""
    missing = [
        (str(run), str(rel))
        for run, rel in run_sql(con, path, "SELECT run_id, path FROM shard_files ORDER BY path")
        if not (root / str(rel)).is_file()
    ]
    if missing:
        raise damaged(
            path,
            f"{len(missing)} of its Parquet files under {root} are missing, "
            f"{missing[0][1]} of run {missing[0][0]} first",
        )


def refresh_views(con: duckdb.DuckDBPyConnection, path: Path, ir: ProjectIR, root: Path) -> None:
    """(Re)create the views of the episode tables over the published files.

    A table's view reads the Parquet files of its directories that a manifest row
    names (a file without one, left by a process killed before its commit, is never
    read), so committing a shard changes no view; only a table that gains its first
    file or loses its last one needs a new view (DuckDB refuses a glob that matches
    nothing: a table without files is an empty view).
    """
    top = str(root)
    have = {str(r[0]) for r in run_sql(con, path, "SELECT DISTINCT table_name FROM shard_files")}
    for t in episode_tables(ir):
        if t.name in have:
            cols = ", ".join(f'CAST("{c.name}" AS {c.type}) AS "{c.name}"' for c in t.columns)
            pattern = _lit(f"{top}/*/{t.name}/*.parquet")
            source = (
                f" FROM read_parquet({pattern}, filename = '{_FILE_COLUMN}') "
                f"WHERE {_FILE_COLUMN} IN (SELECT {_lit(top + '/')} || path "
                f"FROM shard_files WHERE table_name = {_lit(t.name)})"
            )
        else:
            cols = ", ".join(f'CAST(NULL AS {c.type}) AS "{c.name}"' for c in t.columns)
            source = " WHERE false"
        con.execute(f'CREATE OR REPLACE VIEW "{t.name}" AS SELECT {cols}{source}')


def clean(con: duckdb.DuckDBPyConnection, path: Path, root: Path) -> None:
    """Remove the files of the directory `root` that no manifest row names."""
    if not root.is_dir():
        return
    known = {str(r[0]) for r in run_sql(con, path, "SELECT path FROM shard_files")}
    for f in root.rglob("*"):
        if not f.is_file():
            continue
        rel = f.relative_to(root).as_posix()
        if TMP_MARK in f.name or (f.suffix == ".parquet" and rel not in known):
            with contextlib.suppress(FileNotFoundError):
                f.unlink()


def drop_rows(
    con: duckdb.DuckDBPyConnection,
    path: Path,
    ir: ProjectIR,
    root: Path,
    where: str,
    params: Sequence[Any],
) -> list[Path]:
    """Within a transaction: leave out the episodes matching `where` (a WHERE clause over
    episodes' columns) with all their rows; returns the files the manifest no longer
    names, to be removed once the transaction is committed.

    A shard all of whose episodes match loses its manifest rows; the files of a shard
    partly matched are rewritten without the matching rows, under new names.
    """

    def sql(text: str, args: Sequence[Any] = ()) -> list[tuple[Any, ...]]:
        return run_sql(con, path, text, args)

    manifest = sql("SELECT run_id, shard, table_name, path, rows FROM shard_files")
    episodes = {str(m[3]): m for m in manifest if m[2] == "episodes"}
    if not episodes:
        return []
    listed = ", ".join(_lit(str(root / rel)) for rel in episodes)
    matched = sql(
        f"SELECT filename, count(*) FROM read_parquet([{listed}], filename = true){where} "
        "GROUP BY filename",
        params,
    )
    obsolete: list[Path] = []
    for filename, count in matched:
        run, shard, _, rel, total = episodes[Path(str(filename)).relative_to(root).as_posix()]
        group = [m for m in manifest if m[0] == run and m[1] == shard]
        obsolete += [root / str(m[3]) for m in group]
        if count == total:
            sql("DELETE FROM shard_files WHERE run_id = ? AND shard = ?", [run, shard])
            continue
        ids = f"SELECT episode_id FROM read_parquet({_lit(str(root / rel))}){where}"
        for _, _, table, file, _ in group:
            kept = _arrow(
                con,
                path,
                f"SELECT * FROM read_parquet({_lit(str(root / str(file)))}) "
                f"WHERE episode_id NOT IN ({ids})",
                params,
            )
            if kept.num_rows == 0:
                sql(
                    "DELETE FROM shard_files WHERE run_id = ? AND shard = ? AND table_name = ?",
                    [run, shard, table],
                )
                continue
            new = (
                Path(str(file))
                .with_name(f"shard-{int(shard):08d}.{uuid.uuid4().hex[:12]}.parquet")
                .as_posix()
            )
            publish(root, new, kept)
            sql(
                "UPDATE shard_files SET path = ?, rows = ? "
                "WHERE run_id = ? AND shard = ? AND table_name = ?",
                [new, kept.num_rows, run, shard, table],
            )
    refresh_views(con, path, ir, root)
    return obsolete


def _arrow(con: duckdb.DuckDBPyConnection, path: Path, sql: str, params: Sequence[Any]) -> Any:
    try:
        return con.sql(sql, params=list(params)).to_arrow_table()
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot use the episode database") from None


def create_table(table: Table) -> str:
    """The DDL that creates `table` unless it exists."""
    cols = [f'"{c.name}" {c.type}{"" if c.nullable else " NOT NULL"}' for c in table.columns]
    if table.primary_key:
        cols.append(f"PRIMARY KEY ({', '.join(table.primary_key)})")
    return f'CREATE TABLE IF NOT EXISTS "{table.name}" ({", ".join(cols)})'
