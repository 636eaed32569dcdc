"""The episode database: raw experiences in a DuckDB file, abstract ones computed by views.

The database stores the episodes and their raw steps; each abstraction of an experience
class is a view that computes its rows from the raw steps when read (its SQL made by
`rpllearn.compiler.views`), so that a recorded cycle is stored once.

Two layouts. In the single-file layout (the default) the episode rows live in the DuckDB
file: one writer inserts the episodes of a shard in one explicit transaction with Arrow
bulk inserts. In the Parquet layout every shard is a set of Parquet files (one a table)
in a data directory, written by whichever process collected it; the database holds the
runs, a manifest of the published files, and views of the episode tables over them, so
that every query reads the same tables in both layouts. A file becomes visible only with
its manifest row, committed in one small transaction. Either way a collection killed at
any moment leaves whole shards or nothing; rerunning the same command skips the
parameterizations already stored.

What a file is before it is opened is checked in `rpllearn.db.opening`, the Parquet
layout's manifest, views and files are kept in `rpllearn.db.layout`, and the names of runs
and episodes (and the commands messages suggest) are made in `rpllearn.db.naming`; a
database of an earlier schema version is upgraded by `rpllearn.db.upgrade`.
"""

from __future__ import annotations

import contextlib
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from rpllearn import __version__
from rpllearn.compiler.ddl import SCHEMA_VERSION, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import EpisodeBatch
from rpllearn.db.connection import duckdb, pa, run_sql, storage_error
from rpllearn.db.layout import (
    LAYOUT_TABLES,
    RUN_SPECS,
    check_files,
    clean,
    create_table,
    create_views,
    default_data_dir,
    drop_rows,
    episode_tables,
    has_table,
    read_layout,
    refresh_views,
    views_current,
    wanted_layout,
)
from rpllearn.db.naming import command, episode_id, episode_label, run_key, spec_args
from rpllearn.db.opening import (
    check_contents,
    check_version,
    file_state,
    inspect,
    open_connection,
    remove_empty,
)
from rpllearn.db.shards import (
    ShardFiles,
    arrow_table,
    episode_columns,
    raw_columns,
    write_shard,
)
from rpllearn.defaults import DEFAULT_DB, StorageLayout
from rpllearn.errors import StorageError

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
        wanted = wanted_layout(layout, data_dir)
        state = file_state(path)
        if read_only and state != "duckdb":
            empty = " (an empty file left by a failed first creation)" if state == "empty" else ""
            raise StorageError(f"no episode database at {path}{empty}; {self._collect_first()}")
        if state == "empty":
            remove_empty(path)
        elif state == "duckdb" and not read_only:
            inspect(path, ir)  # by a read-only connection: a refused file stays byte-identical
        self.con = open_connection(path, read_only)
        try:
            present = check_contents(self.con, path, ir, check_size=read_only)
            if not present and read_only:
                raise StorageError(
                    f"no episode database in {path} yet (an empty DuckDB database); "
                    f"{self._collect_first()}"
                )
            if not read_only:
                # Bulk inserts may then run in parallel; every read orders explicitly.
                self.con.execute("SET preserve_insertion_order = false")
                if not {t.name for t in tables(self.ir) if t.stored} <= present:
                    self._ensure_schema(wanted if not present else None, data_dir)
            check_version(self.con, path, ir)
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

    def _error(self, exc: duckdb.Error, doing: str) -> StorageError:
        """A DuckDB error as a StorageError that says what the user can do about it."""
        return storage_error(self.path, exc, doing)

    # --- schema ---------------------------------------------------------------------------

    def _ensure_schema(self, layout: StorageLayout | None, data_dir: Path | None) -> None:
        """Create the missing tables; `layout` is the layout of a database created now."""
        from rpllearn.compiler.ddl import render_ddl

        try:
            with self.transaction():
                parquet = has_table(self.con, "storage")
                if parquet:  # the episode tables are views (refreshed below), not tables
                    for t in tables(self.ir):
                        if t.stored and t not in episode_tables(self.ir):
                            self.con.execute(create_table(t))
                else:
                    self.con.execute(render_ddl(self.ir, "-- rpllearn episode database"))
                n = self.con.execute("SELECT count(*) FROM schema_version").fetchone()
                if n is not None and n[0] == 0:
                    self.con.execute(
                        "INSERT INTO schema_version VALUES (?, ?)", [SCHEMA_VERSION, self.ir.sha256]
                    )
                if layout is StorageLayout.parquet and not parquet:
                    for t in episode_tables(self.ir):
                        self.con.execute(f'DROP TABLE "{t.name}"')
                    for t in LAYOUT_TABLES:
                        self.con.execute(create_table(t))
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

    def _update_views(self) -> None:
        """The views of the abstract experiences as these specs compute them, written when
        a run of these specs is about to store rows (not by any other opening: a refused
        collection, a deletion or a read leaves them as they are)."""
        if views_current(self.con, self.ir):
            return
        try:
            with self.transaction():
                create_views(self.con, self.ir)
        except duckdb.Error as exc:
            raise self._error(exc, "cannot create the abstract experiences' views in") from None

    def _read_layout(self, wanted: StorageLayout | None, data_dir: Path | None) -> None:
        """This database's layout (and data directory), checked against what was asked."""
        root = read_layout(self.con, self.path, wanted, data_dir)
        if root is None:
            return
        self.layout = StorageLayout.parquet
        self.root = root
        check_files(self.con, self.path, self.root)

    def _refresh_views(self) -> None:
        """(Re)create the views of the episode tables over the published files."""
        assert self.root is not None
        refresh_views(self.con, self.path, self.ir, self.root)

    def _clean(self) -> None:
        """Remove the files of this database's directory that no manifest row names."""
        assert self.root is not None
        clean(self.con, self.path, self.root)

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
        return run_sql(self.con, self.path, sql, params)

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
        digests: str | None = None,
        complete: bool = False,
    ) -> int:
        """The ordinal of run `key`, creating the run (with its provenance and the `digests`
        of its specs, see `RUN_SPECS`) if new.

        A run's episodes depend on its collection options (shard size, lanes); resuming
        with other options would mix episodes of two different runs, so it is refused (a
        `complete` run's refusal says that it is complete). The abstract experiences' views
        become those of these specs (`rpllearn.db.layout.create_views`).
        """
        rows = self._sql("SELECT run_id, options, ordinal FROM runs")
        keys = [r[0] for r in rows]
        if key in keys:
            before = rows[keys.index(key)][1]
            if before != options:
                was, now = _shown_options(before, options)
                again = (
                    f"it is complete (the same options collect nothing more), and {now} would "
                    "collect other episodes, as another run: delete it first"
                    if complete
                    else f"resume it with the same options (not {now}), or delete it"
                )
                raise StorageError(
                    f"run {key} was collected with {was}; {again}: "
                    + command(self.ir, self.path, ["experiences", "delete"], ["--run", key])
                )
            self._update_views()
            return int(rows[keys.index(key)][2])
        ordinal = max((int(r[2]) for r in rows), default=0) + 1
        row = [key, ordinal, self.ir.sha256, __version__, experience_class, distribution]
        row += [seed, mode, source, options]
        # One transaction: a run killed in between would be resumed without its digests.
        with self.transaction():
            self._sql("INSERT INTO runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", row)
            if digests is not None:
                self._sql(create_table(RUN_SPECS))
                self._sql("INSERT INTO run_specs VALUES (?, ?)", [key, digests])
            if not views_current(self.con, self.ir):
                create_views(self.con, self.ir)
        return ordinal

    def forget_run(self, key: str) -> None:
        """Remove run `key`'s row and the digests of its specs (its episodes are gone)."""
        self._sql("DELETE FROM runs WHERE run_id = ?", [key])
        if has_table(self.con, "run_specs"):
            self._sql("DELETE FROM run_specs WHERE run_id = ?", [key])

    def run_digests(self, key: str) -> str | None:
        """The digests of the specs run `key` was made from (see `RUN_SPECS`), if recorded."""
        if not has_table(self.con, "run_specs"):
            return None
        rows = self._sql("SELECT digests FROM run_specs WHERE run_id = ?", [key])
        return str(rows[0][0]) if rows else None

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

        `commit_batch` commits them, `rollback` drops everything since `begin_batch`. (In
        the Parquet layout `commit_batch` writes the batch's files, then commits their
        manifest.) The abstract experiences are views over these rows.
        """
        if self._open:
            raise StorageError("a batch is already being stored on this connection")
        if self.layout is StorageLayout.parquet:
            self._open = True
            return
        self._guard(key, lambda: self._begin(key, ordinal, batch))

    def commit_batch(self, key: str, ordinal: int, batch: EpisodeBatch, shard: int = 0) -> int:
        """Commit the batch begun by `begin_batch`; returns the episodes stored.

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
        return drop_rows(self.con, self.path, self.ir, self.root, where, params)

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


def _shown_options(before: str | None, now: str | None) -> tuple[str | None, str | None]:
    """Two runs' recorded options as a user compares them: without the settings that are no
    command-line options (``name=value``) when those are the same in both."""
    if before is None or now is None:
        return before, now
    internal = [[t for t in text.split() if "=" in t] for text in (before, now)]
    if internal[0] != internal[1]:
        return before, now
    was, is_ = (" ".join(t for t in text.split() if "=" not in t) for text in (before, now))
    return was, is_
