"""The episode database: raw and abstract experiences in a DuckDB file.

Two layouts. In the single-file layout (the default) the episode rows live in the DuckDB
file: one writer inserts the episodes of a shard in one explicit transaction with Arrow
bulk inserts. In the Parquet layout every shard is a set of Parquet files (one a table)
in a data directory, written by whichever process collected it; the database holds the
runs, a manifest of the published files, and views of the episode tables over them, so
that every query reads the same tables in both layouts. A file becomes visible only with
its manifest row, committed in one small transaction. Either way a collection killed at
any moment leaves whole shards or nothing; rerunning the same command skips the
parameterizations already stored.
"""

from __future__ import annotations

import contextlib
import os
import re
import shlex
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from rpllearn import __version__
from rpllearn.compiler.ddl import SCHEMA_VERSION, Column, Table, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import EpisodeBatch
from rpllearn.db.shards import (
    EPISODE_BITS,
    TMP_MARK,
    ShardFiles,
    abstract_columns,
    arrow_table,
    episode_columns,
    publish,
    raw_columns,
    write_shard,
)
from rpllearn.defaults import DEFAULT_DB, StorageLayout
from rpllearn.errors import StorageError
from rpllearn.spec.loader import discover


class _NoDatabase:
    """Stands for duckdb and pyarrow in the core install, which lacks them: the commands
    import this module before they run, so the import succeeds and the first use raises
    an error that names the extra to install."""

    def __getattr__(self, name: str) -> Any:
        raise StorageError(
            "the episode database needs duckdb and pyarrow: pip install 'rpllearn[db]'"
        )


try:
    import duckdb
    import pyarrow as pa
except ImportError:
    duckdb = pa = _NoDatabase()  # type: ignore[assignment]

__all__ = [
    "DEFAULT_DB",
    "EpisodeStore",
    "command",
    "default_data_dir",
    "episode_id",
    "episode_label",
    "run_key",
    "spec_args",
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
_LAYOUT_TABLES = (_STORAGE, _MANIFEST)
_FILE_COLUMN = "_rpllearn_file"  # the path of the file a row was read from


def default_data_dir(db: Path) -> Path:
    """The data directory of the Parquet layout unless one is named: next to the database."""
    return db.with_name(db.name + ".data")


def _episode_tables(ir: ProjectIR) -> list[Table]:
    """The tables that hold episode rows (views over files in the Parquet layout)."""
    return [t for t in tables(ir) if t.name not in ("schema_version", "runs")]


def episode_id(ordinal: int, index: int) -> int:
    """The stored id of episode `index` (its parameterization index) of run `ordinal`."""
    return (ordinal << EPISODE_BITS) | index


def episode_label(eid: int) -> str:
    """The readable form `RUN:INDEX` of a stored episode id (run ordinal, index)."""
    return f"{eid >> EPISODE_BITS}:{eid & ((1 << EPISODE_BITS) - 1)}"


def run_key(experience_class: str, distribution: str, seed: int, mode: str = "active") -> str:
    """The identity of a collection run; the same command resumes the same run."""
    return f"{mode}:{experience_class}/{distribution}/seed={seed}"


def spec_args(ir: ProjectIR) -> list[str]:
    """Spec paths that load the project `ir` was compiled from again (from the working
    directory it was loaded in): its directory when that holds exactly its files, else the
    files."""
    files = list(ir.files)
    if not files:
        return []
    try:
        directory = os.path.commonpath(files) or "."  # a single file: that file
    except ValueError:  # absolute and relative paths, or paths on two drives
        return files
    if directory not in files and all((os.path.dirname(f) or ".") != directory for f in files):
        return files  # no project directory (and no walk through a large tree to find out)
    found = sorted(os.path.normpath(str(f)) for f in discover([Path(directory)]))
    if found == sorted(os.path.normpath(f) for f in files):
        return [directory]
    return files


def command(ir: ProjectIR, db: Path, words: Sequence[str], options: Sequence[str] = ()) -> str:
    """The command line `rpllearn WORDS SPECS [--db DB] OPTIONS` for the project of `ir`, as
    a message suggests it: quoted for a POSIX shell, it runs as printed."""
    parts = ["rpllearn", *words, *spec_args(ir)]
    if Path(db) != DEFAULT_DB:
        parts += ["--db", str(db)]
    return shlex.join([*parts, *options])


# Extensions are never installed or loaded behind the user's back: a file of another format
# (SQLite, ...) would otherwise make DuckDB download a scanner over the network.
_CONFIG = {"autoinstall_known_extensions": False, "autoload_known_extensions": False}
_MAGIC = b"DUCK"  # bytes 8..12 of a DuckDB file (its main header)
_BLOCKS_START = 3 * 4096  # its blocks follow the main header and two database headers
_DAMAGE = ("Could not read enough bytes", "Corrupt database file", "does not match stored checksum")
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


def _lock_holder(message: str) -> str:
    match = re.search(r"\(PID (\d+)\)", message)
    return f"process {match.group(1)}" if match else "another process"


def _connect(path: Path, read_only: bool) -> duckdb.DuckDBPyConnection:
    return duckdb.connect(str(path), read_only=read_only, config=dict(_CONFIG))


def _damaged(path: Path, detail: str) -> StorageError:
    return StorageError(
        f"the episode database {path} is damaged ({detail}); rpllearn leaves it as it is: "
        "restore it from a backup, or move it away and collect again into a new database"
    )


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


def _file_state(path: Path) -> str:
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


class EpisodeStore:
    """A connection to the episode database of one project.

    Every opening checks the file before anything is written to it: a file that is not a
    DuckDB database, a damaged one, one of other contents than rpllearn's tables or with
    tables of other specs is refused and left as it is. A missing or 0-byte file (left by
    a failed first creation) is no database yet; opening it for writing creates one.

    `layout` chooses the layout of a database this opening creates (the single-file one
    unless told; `data_dir` implies the Parquet layout, in that directory rather than
    `<db>.data`); a database keeps the layout it was created with, and asking an existing
    one for the other layout (or another data directory) is refused. Opening a database of
    the Parquet layout for writing removes the files of its directory that no manifest row
    names: temporary files, and files of a process killed before its commit.
    """

    def __init__(
        self,
        path: Path,
        ir: ProjectIR,
        *,
        read_only: bool = False,
        layout: StorageLayout | str | None = None,
        data_dir: Path | None = None,
    ) -> None:
        self.path = path
        self.ir = ir
        self._open = False  # a batch transaction is open (begin_batch .. commit_batch)
        self.layout = StorageLayout.single
        self.root: Path | None = None  # Parquet layout: the directory of this database's files
        wanted = _layout(layout, data_dir)
        state = _file_state(path)
        if read_only and state != "duckdb":
            empty = " (an empty file left by a failed first creation)" if state == "empty" else ""
            raise StorageError(f"no episode database at {path}{empty}; {self._collect_first()}")
        if state == "empty":
            self._remove_empty()
        elif state == "duckdb" and not read_only:
            self._inspect()  # by a read-only connection: a refused file stays byte-identical
        self.con = self._connection(read_only)
        try:
            present = self._check_contents(self.con, check_size=read_only)
            if not present and read_only:
                raise StorageError(
                    f"no episode database in {path} yet (an empty DuckDB database); "
                    f"{self._collect_first()}"
                )
            if not read_only:
                # Bulk inserts may then run in parallel; every read orders explicitly.
                self.con.execute("SET preserve_insertion_order = false")
                if not {t.name for t in tables(self.ir)} <= present:
                    self._ensure_schema(wanted if not present else None, data_dir)
            self._check_version(self.con)
            self._read_layout(wanted, data_dir)
            if not read_only and self.layout is StorageLayout.parquet:
                self._clean()
        except BaseException:
            self.con.close()
            raise

    def _collect_first(self) -> str:
        """Advice to collect into the database, with a command that runs as printed."""
        if not self.ir.classes:
            return "collect experiences into it first"
        cls = self.ir.classes[0]
        run = command(self.ir, self.path, ["collect"], ["-e", cls.name, "-d", cls.distribution])
        return f"collect experiences into it first, e.g.: {run}"

    def close(self) -> None:
        try:
            self.con.close()  # closing checkpoints: it may read (and find damage) too
        except duckdb.Error as exc:
            raise self._error(exc, "cannot close the episode database") from None

    def __enter__(self) -> EpisodeStore:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:
            with contextlib.suppress(duckdb.Error, StorageError):  # the first error counts
                self.close()

    # --- opening --------------------------------------------------------------------------

    def _error(self, exc: duckdb.Error, doing: str) -> StorageError:
        """A DuckDB error as a StorageError that says what the user can do about it."""
        text = str(exc)
        if re.search(r"Could not set lock|Conflicting lock", text):
            return StorageError(
                f"the episode database {self.path} is locked by {_lock_holder(text)}; "
                "wait for it to finish or use another --db"
            )
        if any(d in text for d in _DAMAGE):
            return _damaged(self.path, text.strip().splitlines()[0])
        if "different configuration" in text:
            return StorageError(
                f"the episode database {self.path} is already open in this process with other "
                "settings; close that connection first"
            )
        return StorageError(f"{doing} {self.path}: {text}")

    def _connection(self, read_only: bool) -> duckdb.DuckDBPyConnection:
        try:
            return _connect(self.path, read_only)
        except duckdb.Error as exc:
            raise self._error(exc, "cannot open the episode database") from None

    def _remove_empty(self) -> None:
        """Remove a 0-byte file, so that DuckDB creates the database in its place."""
        wal = self.path.with_name(self.path.name + ".wal")
        if wal.exists() and wal.stat().st_size > 0:
            raise _damaged(self.path, f"an empty file, but a write-ahead log {wal.name}")
        try:
            # DuckDB locks the file before it reads it: a creation under way elsewhere (which
            # would leave the file empty for a moment) is reported as a lock, not removed.
            _connect(self.path, False).close()
        except duckdb.Error as exc:
            if "not a valid DuckDB database" not in str(exc):
                raise self._error(exc, "cannot open the episode database") from None
        else:
            return  # this DuckDB makes a database of an empty file itself
        with contextlib.suppress(FileNotFoundError):
            if self.path.stat().st_size == 0:
                self.path.unlink()

    def _inspect(self) -> None:
        """Check an existing database through a read-only connection, before writing."""
        try:
            con = _connect(self.path, True)
        except duckdb.ConnectionException as exc:
            if "different configuration" in str(exc):
                return  # open for writing in this process: the writing connection checks it
            raise self._error(exc, "cannot open the episode database") from None
        except duckdb.Error as exc:
            raise self._error(exc, "cannot open the episode database") from None
        try:
            self._check_contents(con, check_size=True)
        finally:
            con.close()

    def _check_contents(self, con: duckdb.DuckDBPyConnection, *, check_size: bool) -> set[str]:
        """The database holds this project's tables and nothing else; returns those present.

        An empty database (no tables, views, ... at all) returns the empty set. With
        `check_size` (a connection that sees the file as it is on disk, not the writes of
        another connection of this process), a truncated file is reported as damaged.
        """
        try:
            objects = [(str(k), str(s), str(n)) for k, s, n in con.execute(_CATALOG).fetchall()]
            present = self._check_tables(con)
            if "schema_version" not in present:
                if objects:
                    raise StorageError(
                        f"{self.path} is not an rpllearn episode database: it holds "
                        f"{_describe(objects)}; rpllearn leaves it untouched: give another --db"
                    )
                return set()
            self._check_version(con)  # an old schema is reported, not migrated by DDL
            if check_size:
                self._check_size(con, present)
        except duckdb.Error as exc:
            raise self._error(exc, "cannot read the episode database") from None
        views = {t.name for t in _episode_tables(self.ir)} if "storage" in present else set()
        extra = [
            o
            for o in objects
            if not (
                o[1] == "main"
                and ((o[0] == "table" and o[2] in present) or (o[0] == "view" and o[2] in views))
            )
        ]
        theirs = [
            o for o in extra if o[0] == "table" and o[1] == "main" and o[2].startswith("abstract_")
        ]
        if extra and extra == theirs:
            raise StorageError(
                f"{_describe(theirs)} in {self.path} {'was' if len(theirs) == 1 else 'were'} "
                "made by other specs (no experience class of this project stores it); use "
                "another --db for this project"
            )
        if extra:
            raise StorageError(
                f"{self.path} is not an rpllearn episode database: beside rpllearn's tables it "
                f"holds {_describe(extra)}; rpllearn leaves it untouched: give another --db"
            )
        return present

    def _check_size(self, con: duckdb.DuckDBPyConnection, present: set[str]) -> None:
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
        size = self.path.stat().st_size
        if last >= 0 and size < need:
            raise _damaged(self.path, f"truncated: {size} bytes, its tables need {need}")

    # --- schema ---------------------------------------------------------------------------

    def _ensure_schema(self, layout: StorageLayout | None, data_dir: Path | None) -> None:
        """Create the missing tables; `layout` is the layout of a database created now."""
        from rpllearn.compiler.ddl import render_ddl

        try:
            with self.transaction():
                parquet = self._has_table("storage")
                if parquet:  # the episode tables are views (refreshed below), not tables
                    for t in tables(self.ir):
                        if t not in _episode_tables(self.ir):
                            self.con.execute(_create_table(t))
                else:
                    self.con.execute(render_ddl(self.ir, "-- rpllearn episode database"))
                n = self.con.execute("SELECT count(*) FROM schema_version").fetchone()
                if n is not None and n[0] == 0:
                    self.con.execute(
                        "INSERT INTO schema_version VALUES (?, ?)", [SCHEMA_VERSION, self.ir.sha256]
                    )
                if layout is StorageLayout.parquet and not parquet:
                    for t in _episode_tables(self.ir):
                        self.con.execute(f'DROP TABLE "{t.name}"')
                    for t in _LAYOUT_TABLES:
                        self.con.execute(_create_table(t))
                    where = (data_dir or default_data_dir(self.path)).resolve()
                    self.con.execute(
                        "INSERT INTO storage VALUES (?, ?, ?)",
                        [str(StorageLayout.parquet), str(where), uuid.uuid4().hex[:16]],
                    )
                    parquet = True
                if parquet:
                    self._read_layout(StorageLayout.parquet, None)
                    self._refresh_views()
        except duckdb.Error as exc:
            raise self._error(exc, "cannot create the schema in") from None

    def _has_table(self, name: str) -> bool:
        row = self.con.execute(
            "SELECT count(*) FROM duckdb_tables() WHERE database_name = current_database() "
            "AND schema_name = 'main' AND table_name = ?",
            [name],
        ).fetchone()
        return row is not None and row[0] > 0

    def _read_layout(self, wanted: StorageLayout | None, data_dir: Path | None) -> None:
        """This database's layout (and data directory), checked against what was asked."""
        try:
            rows = (
                self.con.execute("SELECT data_dir, store_id FROM storage").fetchall()
                if self._has_table("storage")
                else []
            )
        except duckdb.Error as exc:
            raise self._error(exc, "cannot read the episode database") from None
        if not rows:
            if wanted is StorageLayout.parquet:
                raise StorageError(
                    f"the episode database {self.path} keeps its episodes in the database "
                    "file (the single-file layout); collect into a new --db for the Parquet "
                    "layout"
                )
            return
        recorded = Path(str(rows[0][0]))
        if wanted is StorageLayout.single:
            raise StorageError(
                f"the episode database {self.path} keeps its episodes in Parquet files under "
                f"{recorded} (the Parquet layout); collect into a new --db for the single-file "
                "layout"
            )
        if data_dir is not None and data_dir.resolve() != recorded:
            raise StorageError(
                f"the episode database {self.path} keeps its Parquet files under {recorded}, "
                f"not {data_dir}: give --data-dir {recorded} or none"
            )
        self.layout = StorageLayout.parquet
        self.root = recorded / str(rows[0][1])
        self._check_files()

    def _check_files(self) -> None:
        """Every file the manifest names is there: a view would skip a missing one."""
        assert self.root is not None
        missing = [
            (str(run), str(rel))
            for run, rel in self._sql("SELECT run_id, path FROM shard_files ORDER BY path")
            if not (self.root / str(rel)).is_file()
        ]
        if missing:
            raise _damaged(
                self.path,
                f"{len(missing)} of its Parquet files under {self.root} are missing, "
                f"{missing[0][1]} of run {missing[0][0]} first",
            )

    def _refresh_views(self) -> None:
        """(Re)create the views of the episode tables over the published files.

        A table's view reads the Parquet files of its directories that a manifest row
        names (a file without one, left by a process killed before its commit, is never
        read), so committing a shard changes no view; only a table that gains its first
        file or loses its last one needs a new view (DuckDB refuses a glob that matches
        nothing: a table without files is an empty view).
        """
        assert self.root is not None
        root = str(self.root)
        have = {str(r[0]) for r in self._sql("SELECT DISTINCT table_name FROM shard_files")}
        for t in _episode_tables(self.ir):
            if t.name in have:
                cols = ", ".join(f'CAST("{c.name}" AS {c.type}) AS "{c.name}"' for c in t.columns)
                pattern = _lit(f"{root}/*/{t.name}/*.parquet")
                source = (
                    f" FROM read_parquet({pattern}, filename = '{_FILE_COLUMN}') "
                    f"WHERE {_FILE_COLUMN} IN (SELECT {_lit(root + '/')} || path "
                    f"FROM shard_files WHERE table_name = {_lit(t.name)})"
                )
            else:
                cols = ", ".join(f'CAST(NULL AS {c.type}) AS "{c.name}"' for c in t.columns)
                source = " WHERE false"
            self.con.execute(f'CREATE OR REPLACE VIEW "{t.name}" AS SELECT {cols}{source}')

    def _clean(self) -> None:
        """Remove the files of this database's directory that no manifest row names."""
        assert self.root is not None
        if not self.root.is_dir():
            return
        known = {str(r[0]) for r in self._sql("SELECT path FROM shard_files")}
        for f in self.root.rglob("*"):
            if not f.is_file():
                continue
            rel = f.relative_to(self.root).as_posix()
            if TMP_MARK in f.name or (f.suffix == ".parquet" and rel not in known):
                with contextlib.suppress(FileNotFoundError):
                    f.unlink()

    def _check_version(self, con: duckdb.DuckDBPyConnection) -> None:
        try:
            row = con.execute("SELECT version FROM schema_version LIMIT 1").fetchone()
        except duckdb.CatalogException:
            raise StorageError(f"{self.path} is not an rpllearn episode database") from None
        except duckdb.Error as exc:
            raise self._error(exc, "cannot read the episode database") from None
        if row is None or row[0] != SCHEMA_VERSION:
            raise StorageError(
                f"{self.path} has schema version {row[0] if row else 'none'}, this rpllearn "
                f"expects {SCHEMA_VERSION}"
            )

    def _check_tables(self, con: duckdb.DuckDBPyConnection) -> set[str]:
        """Every table of this project's schema that exists has this project's columns.

        Returns the names of the schema's tables that exist. A `schema_version` of other
        columns is not rpllearn's: it is left out, so the database counts as foreign.
        """
        expected = {t.name: t.column_names for t in (*tables(self.ir), *_LAYOUT_TABLES)}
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
                    f"table {name} in {self.path} was made by other specs (columns "
                    f"{', '.join(cols)}); use another --db for this project"
                )
        return set(have)

    @contextmanager
    def transaction(self) -> Iterator[None]:
        self._sql("BEGIN TRANSACTION")
        try:
            yield
        except BaseException:
            with contextlib.suppress(duckdb.Error):  # DuckDB may have ended it already
                self.con.execute("ROLLBACK")
            raise
        self._sql("COMMIT")

    def _sql(self, sql: str, params: Sequence[Any] = ()) -> list[tuple[Any, ...]]:
        """Run a statement of rpllearn's own; DuckDB errors as StorageErrors."""
        try:
            return self.con.execute(sql, list(params)).fetchall()
        except duckdb.Error as exc:
            raise self._error(exc, "cannot use the episode database") from None

    # --- runs -----------------------------------------------------------------------------

    def run_ordinal(
        self,
        key: str,
        experience_class: str,
        distribution: str,
        seed: int,
        mode: str = "active",
        source: str | None = None,
        options: str | None = None,
    ) -> int:
        """The ordinal of run `key`, creating the run (with its provenance) if new.

        A run's episodes depend on its collection options (shard size, lanes); resuming
        with other options would mix episodes of two different runs, so it is refused.
        """
        rows = self._sql("SELECT run_id, options, ordinal FROM runs")
        keys = [r[0] for r in rows]
        if key in keys:
            before = rows[keys.index(key)][1]
            if before != options:
                raise StorageError(
                    f"run {key} was collected with {before}; resume it with the same options "
                    f"(not {options}), or delete it: "
                    + command(self.ir, self.path, ["experiences", "delete"], ["--run", key])
                )
            return int(rows[keys.index(key)][2])
        ordinal = max((int(r[2]) for r in rows), default=0) + 1
        self._sql(
            "INSERT INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            [
                key,
                ordinal,
                self.ir.sha256,
                __version__,
                experience_class,
                distribution,
                seed,
                mode,
                source,
                options,
            ],
        )
        return ordinal

    def stored_indices(self, key: str) -> set[int]:
        """Parameterization indices of run `key` already in the database."""
        rows = self._sql("SELECT param_index FROM episodes WHERE run_id = ?", [key])
        return {int(r[0]) for r in rows}

    # --- writing --------------------------------------------------------------------------

    def write_batch(self, key: str, ordinal: int, batch: EpisodeBatch, shard: int = 0) -> int:
        """Store a batch in one transaction; returns the number of episodes stored."""
        self.begin_batch(key, ordinal, batch)
        return self.commit_batch(key, ordinal, batch, shard)

    def begin_batch(self, key: str, ordinal: int, batch: EpisodeBatch) -> None:
        """Open the batch's transaction and insert its episodes and raw steps.

        The abstract experiences may still be computed meanwhile: `commit_batch` inserts
        them and commits, `rollback` drops everything since `begin_batch`. (In the Parquet
        layout `commit_batch` writes all of the batch's files, then commits their manifest.)
        """
        if self._open:
            raise StorageError("a batch is already being stored on this connection")
        if self.layout is StorageLayout.parquet:
            self._open = True
            return
        self._guard(key, lambda: self._begin(key, ordinal, batch))

    def commit_batch(self, key: str, ordinal: int, batch: EpisodeBatch, shard: int = 0) -> int:
        """Insert the batch's abstract experiences and commit; returns the episodes stored.

        `shard` is the batch's shard index: it names the batch's files in the Parquet layout.
        """
        if not self._open:
            raise StorageError("commit_batch without begin_batch")
        if self.layout is StorageLayout.parquet:
            assert self.root is not None
            self._open = False
            files = write_shard(self.ir, self.root, key, ordinal, shard, batch)
            return self.commit_files(key, files)
        self._guard(key, lambda: self._commit(ordinal, batch))
        return batch.n_episodes

    def commit_files(self, key: str, files: ShardFiles) -> int:
        """Parquet layout: publish a shard's written files by their manifest rows, in one
        transaction with the views that read them; returns the episodes stored."""
        if self.layout is not StorageLayout.parquet:
            raise StorageError(f"{self.path} keeps its episodes in the database file")

        def step() -> None:
            self.con.execute("BEGIN TRANSACTION")
            self._open = True
            first = False  # a table's first file: its view reads files from now on
            for table, rel, rows in files.files:
                first = (
                    first
                    or not self.con.execute(
                        "SELECT 1 FROM shard_files WHERE table_name = ? LIMIT 1", [table]
                    ).fetchall()
                )
                self.con.execute(
                    "INSERT INTO shard_files VALUES (?, ?, ?, ?, ?)",
                    [key, files.shard, table, rel, rows],
                )
            if first:
                self._refresh_views()
            self.con.execute("COMMIT")
            self._open = False

        self._guard(key, step)
        return files.episodes

    def drop_rows(self, where: str, params: Sequence[Any]) -> list[Path]:
        """Parquet layout, within a transaction: leave out the episodes matching `where`
        (a WHERE clause over episodes' columns) with all their rows; returns the files the
        manifest no longer names, to be removed once the transaction is committed.

        A shard all of whose episodes match loses its manifest rows; the files of a shard
        partly matched are rewritten without the matching rows, under new names.
        """
        assert self.root is not None
        root = self.root
        manifest = self._sql("SELECT run_id, shard, table_name, path, rows FROM shard_files")
        episodes = {str(m[3]): m for m in manifest if m[2] == "episodes"}
        if not episodes:
            return []
        listed = ", ".join(_lit(str(root / rel)) for rel in episodes)
        matched = self._sql(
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
                self._sql("DELETE FROM shard_files WHERE run_id = ? AND shard = ?", [run, shard])
                continue
            ids = f"SELECT episode_id FROM read_parquet({_lit(str(root / rel))}){where}"
            for _, _, table, path, _ in group:
                kept = self._arrow(
                    f"SELECT * FROM read_parquet({_lit(str(root / str(path)))}) "
                    f"WHERE episode_id NOT IN ({ids})",
                    params,
                )
                if kept.num_rows == 0:
                    self._sql(
                        "DELETE FROM shard_files WHERE run_id = ? AND shard = ? AND table_name = ?",
                        [run, shard, table],
                    )
                    continue
                new = (
                    Path(str(path))
                    .with_name(f"shard-{int(shard):08d}.{uuid.uuid4().hex[:12]}.parquet")
                    .as_posix()
                )
                publish(root, new, kept)
                self._sql(
                    "UPDATE shard_files SET path = ?, rows = ? "
                    "WHERE run_id = ? AND shard = ? AND table_name = ?",
                    [new, kept.num_rows, run, shard, table],
                )
        self._refresh_views()
        return obsolete

    def _arrow(self, sql: str, params: Sequence[Any]) -> Any:
        try:
            return self.con.sql(sql, params=list(params)).to_arrow_table()
        except duckdb.Error as exc:
            raise self._error(exc, "cannot use the episode database") from None

    def rollback(self) -> None:
        """Drop an open batch transaction, if there is one."""
        if self._open:
            self._open = False
            with contextlib.suppress(duckdb.Error):  # DuckDB may have ended it already
                self.con.execute("ROLLBACK")

    def _guard(self, key: str, step: Callable[[], None]) -> None:
        try:
            step()
        except BaseException as exc:
            self.rollback()
            if isinstance(exc, duckdb.ConstraintException):
                raise StorageError(f"episodes of run {key} are already stored: {exc}") from None
            if isinstance(exc, duckdb.Error):
                raise self._error(exc, "cannot store episodes in") from None
            raise

    def _begin(self, key: str, ordinal: int, batch: EpisodeBatch) -> None:
        self.con.execute("BEGIN TRANSACTION")
        self._open = True
        if batch.n_episodes == 0:
            return
        self._insert("episodes", episode_columns(self.ir, key, ordinal, batch))
        self._insert("raw_steps", raw_columns(self.ir, ordinal, batch))

    def _commit(self, ordinal: int, batch: EpisodeBatch) -> None:
        if batch.n_episodes:
            for table, data in abstract_columns(self.ir, ordinal, batch).items():
                self._insert(table, data)
        self.con.execute("COMMIT")
        self._open = False

    def _insert(self, table: str, columns: dict[str, Any]) -> None:
        arrow = arrow_table(columns)
        # Row-group sized record batches let DuckDB scan (and insert) them in parallel.
        arrow = pa.Table.from_batches(arrow.to_batches(max_chunksize=122_880), arrow.schema)
        self.con.register("_rpllearn_batch", arrow)
        cols = ", ".join(f'"{c}"' for c in columns)
        try:
            self.con.execute(f'INSERT INTO "{table}" ({cols}) SELECT {cols} FROM _rpllearn_batch')
        except BaseException:
            # In an aborted transaction unregistering fails too; the insert's error counts.
            with contextlib.suppress(duckdb.Error):
                self.con.unregister("_rpllearn_batch")
            raise
        self.con.unregister("_rpllearn_batch")

    # --- reading --------------------------------------------------------------------------

    def query(self, sql: str, params: Sequence[Any] = ()) -> list[tuple[Any, ...]]:
        try:
            return self.con.execute(sql, list(params)).fetchall()
        except duckdb.Error as exc:
            raise self._error(exc, "query failed on") from None

    def arrays(self, sql: str, params: Sequence[Any] = ()) -> dict[str, np.ndarray[Any, Any]]:
        """The result of a query as numpy arrays by column."""
        try:
            # A cursor of its own: no pending result of this connection can block the query.
            table: pa.Table = self.con.cursor().sql(sql, params=list(params)).to_arrow_table()
        except duckdb.Error as exc:
            raise self._error(exc, "query failed on") from None
        return {name: table.column(name).to_numpy() for name in table.column_names}

    def record_batches(
        self, sql: str, params: Sequence[Any] = (), rows: int = 122_880
    ) -> tuple[pa.Schema, Iterator[pa.RecordBatch]]:
        """The result of a query as an Arrow schema and its record batches, streamed."""
        try:
            reader: pa.RecordBatchReader = (
                self.con.cursor().sql(sql, params=list(params)).to_arrow_reader(rows)
            )
        except duckdb.Error as exc:
            raise self._error(exc, "query failed on") from None

        def batches() -> Iterator[pa.RecordBatch]:
            try:
                yield from reader
            except duckdb.Error as exc:
                raise self._error(exc, "query failed on") from None

        return reader.schema, batches()


def _layout(layout: StorageLayout | str | None, data_dir: Path | None) -> StorageLayout | None:
    """The layout asked for: None when neither a layout nor a data directory is named."""
    if layout is None:
        return StorageLayout.parquet if data_dir is not None else None
    try:
        chosen = StorageLayout(layout)
    except ValueError:
        from rpllearn.defaults import one_of

        raise StorageError(f"unknown layout '{layout}' ({one_of(StorageLayout)})") from None
    if data_dir is not None and chosen is not StorageLayout.parquet:
        raise StorageError("a data directory is for the Parquet layout (--layout parquet)")
    return chosen


def _lit(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


def _create_table(table: Table) -> str:
    cols = [f'"{c.name}" {c.type}{"" if c.nullable else " NOT NULL"}' for c in table.columns]
    if table.primary_key:
        cols.append(f"PRIMARY KEY ({', '.join(table.primary_key)})")
    return f'CREATE TABLE IF NOT EXISTS "{table.name}" ({", ".join(cols)})'
