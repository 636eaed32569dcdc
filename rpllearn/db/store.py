"""The episode database: raw and abstract experiences in a DuckDB file.

One writer. Episodes of a shard are inserted in one explicit transaction with Arrow bulk
inserts, so a collection killed at any moment leaves whole shards or nothing; rerunning
the same command skips the parameterizations already stored.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import duckdb
import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from rpllearn import __version__
from rpllearn.compiler.ddl import SCHEMA_VERSION, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import EpisodeBatch
from rpllearn.errors import StorageError

__all__ = ["DEFAULT_DB", "EpisodeStore", "run_key"]

DEFAULT_DB = Path("experiences.duckdb")
_EPISODE_BITS = 32  # episode_id = run ordinal << 32 | parameterization index


def run_key(experience_class: str, distribution: str, seed: int, mode: str = "active") -> str:
    """The identity of a collection run; the same command resumes the same run."""
    return f"{mode}:{experience_class}/{distribution}/seed={seed}"


def _lock_holder(message: str) -> str:
    match = re.search(r"\(PID (\d+)\)", message)
    return f"process {match.group(1)}" if match else "another process"


class EpisodeStore:
    """A connection to the episode database of one project."""

    def __init__(self, path: Path, ir: ProjectIR, *, read_only: bool = False) -> None:
        self.path = path
        self.ir = ir
        self._open = False  # a batch transaction is open (begin_batch .. commit_batch)
        if read_only and not path.exists():
            raise StorageError(f"no episode database at {path}; run 'rpllearn collect' first")
        try:
            self.con = duckdb.connect(str(path), read_only=read_only)
        except duckdb.IOException as exc:
            text = str(exc)
            if "lock" in text.lower():
                raise StorageError(
                    f"the episode database {path} is locked by {_lock_holder(text)}; "
                    "wait for it to finish or use another --db"
                ) from None
            raise StorageError(f"cannot open the episode database {path}: {text}") from None
        except duckdb.Error as exc:
            raise StorageError(f"{path} is not a usable DuckDB database: {exc}") from None
        try:
            # Tables of other specs are reported before any DDL touches them, so opening
            # another project's database for writing fails with the same clear message.
            present = self._check_tables()
            if not read_only:
                # Bulk inserts may then run in parallel; every read orders explicitly.
                self.con.execute("SET preserve_insertion_order = false")
                if "schema_version" in present:
                    self._check_version()  # an old schema is reported, not migrated by DDL
                if present != {t.name for t in tables(self.ir)}:
                    self._ensure_schema()
            self._check_version()
        except BaseException:
            self.con.close()
            raise

    def close(self) -> None:
        self.con.close()

    def __enter__(self) -> EpisodeStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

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
            raise StorageError(f"cannot create the schema in {self.path}: {exc}") from None

    def _check_version(self) -> None:
        try:
            row = self.con.execute("SELECT version FROM schema_version LIMIT 1").fetchone()
        except duckdb.Error:
            raise StorageError(f"{self.path} is not an rpllearn episode database") from None
        if row is None or row[0] != SCHEMA_VERSION:
            raise StorageError(
                f"{self.path} has schema version {row[0] if row else 'none'}, this rpllearn "
                f"expects {SCHEMA_VERSION}"
            )

    def _check_tables(self) -> set[str]:
        """Every table of this project's schema that exists has this project's columns.

        Returns the names of the schema's tables that exist.
        """
        expected = {t.name: t.column_names for t in tables(self.ir)}
        have: dict[str, list[str]] = {}
        for table, column in self.con.execute(
            "SELECT table_name, column_name FROM duckdb_columns() "
            "WHERE schema_name = 'main' ORDER BY table_name, column_index"
        ).fetchall():
            if table in expected:
                have.setdefault(table, []).append(column)
        for name, cols in have.items():
            if tuple(cols) != expected[name]:
                raise StorageError(
                    f"table {name} in {self.path} was made by other specs (columns "
                    f"{', '.join(cols)}); use another --db for this project"
                )
        return set(have)

    @contextmanager
    def transaction(self) -> Iterator[None]:
        self.con.execute("BEGIN TRANSACTION")
        try:
            yield
        except BaseException:
            self.con.execute("ROLLBACK")
            raise
        self.con.execute("COMMIT")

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
        rows = self.con.execute("SELECT run_id, options, ordinal FROM runs").fetchall()
        keys = [r[0] for r in rows]
        if key in keys:
            before = rows[keys.index(key)][1]
            if before != options:
                raise StorageError(
                    f"run {key} was collected with {before}; resume it with the same options "
                    f"(not {options}), or delete it: rpllearn experiences delete --run '{key}'"
                )
            return int(rows[keys.index(key)][2])
        ordinal = max((int(r[2]) for r in rows), default=0) + 1
        self.con.execute(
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
        rows = self.con.execute(
            "SELECT param_index FROM episodes WHERE run_id = ?", [key]
        ).fetchall()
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
                raise StorageError(f"cannot store episodes in {self.path}: {exc}") from None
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
            # A parameter the run does not know (passive mode, another class) is NULL.
            values = np.asarray(batch.episodes.get(p, np.full(n, np.nan)), np.float64)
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
            raise StorageError(f"query failed on {self.path}: {exc}") from None

    def arrays(self, sql: str, params: Sequence[Any] = ()) -> dict[str, np.ndarray[Any, Any]]:
        """The result of a query as numpy arrays by column."""
        try:
            # A cursor of its own: no pending result of this connection can block the query.
            table: pa.Table = self.con.cursor().sql(sql, params=list(params)).to_arrow_table()
        except duckdb.Error as exc:
            raise StorageError(f"query failed on {self.path}: {exc}") from None
        return {name: table.column(name).to_numpy() for name in table.column_names}
