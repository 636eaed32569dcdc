"""The episode database: raw and abstract experiences in a DuckDB file.

One writer. Episodes of a shard are inserted in one explicit transaction with Arrow bulk
inserts, so a collection killed at any moment leaves whole shards or nothing; rerunning
the same command skips the parameterizations already stored.
"""

from __future__ import annotations

import contextlib
import os
import re
import shlex
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn import __version__
from rpllearn.compiler.ddl import SCHEMA_VERSION, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import EpisodeBatch
from rpllearn.defaults import DEFAULT_DB
from rpllearn.errors import StorageError
from rpllearn.logio import log_number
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
    "episode_id",
    "episode_label",
    "run_key",
    "spec_args",
]

_EPISODE_BITS = 32  # episode_id = run ordinal << 32 | parameterization index


def episode_id(ordinal: int, index: int) -> int:
    """The stored id of episode `index` (its parameterization index) of run `ordinal`."""
    return (ordinal << _EPISODE_BITS) | index


def episode_label(eid: int) -> str:
    """The readable form `RUN:INDEX` of a stored episode id (run ordinal, index)."""
    return f"{eid >> _EPISODE_BITS}:{eid & ((1 << _EPISODE_BITS) - 1)}"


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
    """

    def __init__(self, path: Path, ir: ProjectIR, *, read_only: bool = False) -> None:
        self.path = path
        self.ir = ir
        self._open = False  # a batch transaction is open (begin_batch .. commit_batch)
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
                if present != {t.name for t in tables(self.ir)}:
                    self._ensure_schema()
            self._check_version(self.con)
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
        extra = [o for o in objects if not (o[0] == "table" and o[1] == "main" and o[2] in present)]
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
        for table in sorted(present):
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

    def _ensure_schema(self) -> None:
        from rpllearn.compiler.ddl import render_ddl

        try:
            with self.transaction():
                self.con.execute(render_ddl(self.ir, "-- rpllearn episode database"))
                n = self.con.execute("SELECT count(*) FROM schema_version").fetchone()
                if n is not None and n[0] == 0:
                    self.con.execute(
                        "INSERT INTO schema_version VALUES (?, ?)", [SCHEMA_VERSION, self.ir.sha256]
                    )
        except duckdb.Error as exc:
            raise self._error(exc, "cannot create the schema in") from None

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
        expected = {t.name: t.column_names for t in tables(self.ir)}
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

    def write_batch(self, key: str, ordinal: int, batch: EpisodeBatch) -> int:
        """Store a batch in one transaction; returns the number of episodes stored."""
        self.begin_batch(key, ordinal, batch)
        return self.commit_batch(key, ordinal, batch)

    def begin_batch(self, key: str, ordinal: int, batch: EpisodeBatch) -> None:
        """Open the batch's transaction and insert its episodes and raw steps.

        The abstract experiences may still be computed meanwhile: `commit_batch` inserts
        them and commits, `rollback` drops everything since `begin_batch`.
        """
        if self._open:
            raise StorageError("a batch is already being stored on this connection")
        self._guard(key, lambda: self._begin(key, ordinal, batch))

    def commit_batch(self, key: str, ordinal: int, batch: EpisodeBatch) -> int:
        """Insert the batch's abstract experiences and commit; returns the episodes stored."""
        if not self._open:
            raise StorageError("commit_batch without begin_batch")
        self._guard(key, lambda: self._commit(ordinal, batch))
        return batch.n_episodes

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

    def _ids(self, ordinal: int, batch: EpisodeBatch) -> NDArray[np.int64]:
        ids: NDArray[np.int64] = (np.int64(ordinal) << _EPISODE_BITS) | batch.episodes[
            "param_index"
        ]
        return ids

    def _begin(self, key: str, ordinal: int, batch: EpisodeBatch) -> None:
        self.con.execute("BEGIN TRANSACTION")
        self._open = True
        if batch.n_episodes == 0:
            return
        ids = self._ids(ordinal, batch)
        episodes_table = next(t for t in tables(self.ir) if t.name == "episodes")
        params = [c for c in episodes_table.column_names if c.startswith("param_")]
        n = batch.n_episodes
        episode_cols: dict[str, Any] = {
            "episode_id": ids,
            "run_id": [key] * n,
            "experience_class": [batch.experience_class] * n,
            "param_index": batch.episodes["param_index"],
        }
        for p in params:
            # A parameter the run does not know (passive mode, another class) is NULL. The
            # values are stored as the spec declares them: rounded as a log writes numbers,
            # which drops the round-off of enumeration and unit conversion (0.30000000000000004).
            values = np.asarray(batch.episodes.get(p, np.full(n, np.nan)), np.float64)
            values = np.array([log_number(v) for v in values.tolist()], np.float64)
            episode_cols[p] = pa.array(values, from_pandas=True)
        for c in ("status", "failure", "attempts", "informative", "n_steps", "duration"):
            episode_cols[c] = batch.episodes[c]
        self._insert("episodes", episode_cols)
        self._insert(
            "raw_steps",
            {
                "episode_id": ids[batch.raw["episode"]],
                "step": batch.raw["step"],
                "t": batch.raw["t"],
                **{c: batch.raw[c] for c in self.ir.raw_columns},
            },
        )

    def _commit(self, ordinal: int, batch: EpisodeBatch) -> None:
        if batch.n_episodes:
            ids = self._ids(ordinal, batch)
            cls = self.ir.experience_class(batch.experience_class)
            for ab in cls.abstractions:
                cols = batch.abstract.get(ab.name)
                if cols is None or len(cols["episode"]) == 0:
                    continue
                data = {
                    "episode_id": ids[cols["episode"]],
                    "step": cols["step"],
                    **{e.name: cols[e.name] for e in ab.elements},
                }
                self._insert(cls.abstract_table(ab.name), data)
        self.con.execute("COMMIT")
        self._open = False

    def _insert(self, table: str, columns: dict[str, Any]) -> None:
        arrow = pa.table(
            {k: v if isinstance(v, pa.Array) else pa.array(v) for k, v in columns.items()}
        )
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
