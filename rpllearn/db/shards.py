"""Episode rows of a batch as Arrow tables, and shards published as Parquet files.

Both layouts of the episode database take their rows from here, so a shard stored in the
database file and one published as Parquet files hold the same rows. A shard's files are
written by the process that collected it (a Ray worker, or the collecting process): each
to a temporary name in its final directory, synced, then renamed; the database makes
them visible by a manifest row (`EpisodeStore.commit_files`). A file without a manifest
row (a process killed between the rename and the commit) is never read, and the next
opening for writing removes it, as it removes every temporary file.
"""

from __future__ import annotations

import os
import socket
import uuid
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ddl import Table, tables
from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import EpisodeBatch
from rpllearn.errors import StorageError
from rpllearn.logio import log_numbers

__all__ = [
    "TMP_MARK",
    "WRITER_KEY",
    "ShardFiles",
    "arrow_table",
    "episode_columns",
    "raw_columns",
    "shard_path",
    "write_shard",
]

EPISODE_BITS = 32  # episode_id = run ordinal << 32 | parameterization index
#: Part of the name of every file being written; such a file is never published.
TMP_MARK = ".tmp-"
#: Key of a file's metadata naming the process that wrote it (host:pid).
WRITER_KEY = b"rpllearn.writer"


def episode_ids(ordinal: int, batch: EpisodeBatch) -> NDArray[np.int64]:
    ids: NDArray[np.int64] = (np.int64(ordinal) << EPISODE_BITS) | np.asarray(
        batch.episodes["param_index"], np.int64
    )
    return ids


def episode_columns(ir: ProjectIR, key: str, ordinal: int, batch: EpisodeBatch) -> dict[str, Any]:
    """The `episodes` rows of a batch, by column."""
    import pyarrow as pa

    ids = episode_ids(ordinal, batch)
    table = next(t for t in tables(ir) if t.name == "episodes")
    n = batch.n_episodes
    cols: dict[str, Any] = {
        "episode_id": ids,
        "run_id": [key] * n,
        "experience_class": [batch.experience_class] * n,
        "param_index": batch.episodes["param_index"],
    }
    for p in (c for c in table.column_names if c.startswith("param_") and c != "param_index"):
        # A parameter the run does not know (passive mode, another class) is NULL. The
        # values are stored as the spec declares them: rounded as a log writes numbers,
        # which drops the round-off of enumeration and unit conversion (0.30000000000000004).
        values = np.asarray(batch.episodes.get(p, np.full(n, np.nan)), np.float64)
        cols[p] = pa.array(log_numbers(values), from_pandas=True)
    for c in ("status", "failure", "attempts", "informative", "n_steps", "duration"):
        cols[c] = batch.episodes[c]
    return cols


def raw_columns(ir: ProjectIR, ordinal: int, batch: EpisodeBatch) -> dict[str, Any]:
    """The `raw_steps` rows of a batch, by column."""
    ids = episode_ids(ordinal, batch)
    return {
        "episode_id": ids[batch.raw["episode"]],
        "step": batch.raw["step"],
        "t": batch.raw["t"],
        **{c: batch.raw[c] for c in ir.raw_columns},
    }


_ARROW_TYPES = {
    "BIGINT": "int64",
    "INTEGER": "int32",
    "DOUBLE": "float64",
    "VARCHAR": "string",
    "BOOLEAN": "bool_",
}


def arrow_table(columns: dict[str, Any], table: Table | None = None) -> Any:
    """Columns as an Arrow table; with `table`, of exactly the table's column types."""
    import pyarrow as pa

    if table is None:
        return pa.table(
            {k: v if isinstance(v, pa.Array) else pa.array(v) for k, v in columns.items()}
        )
    fields = [pa.field(c.name, getattr(pa, _ARROW_TYPES[c.type])()) for c in table.columns]
    arrays = []
    for f in fields:
        v = columns[f.name]
        arrays.append(v.cast(f.type) if isinstance(v, pa.Array) else pa.array(v, type=f.type))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


@dataclass
class ShardFiles:
    """A shard published as Parquet files, and what the collection report needs of it.

    `files` are (table, path relative to the store's directory, rows); small enough to
    cross from a worker to the driver whatever the shard's size.
    """

    shard: int
    files: list[tuple[str, str, int]] = field(default_factory=list)
    episodes: int = 0
    robot_steps: int = 0
    status: Counter[str] = field(default_factory=Counter)
    restarted: int = 0


def shard_path(ordinal: int, shard: int, table: str) -> str:
    """A file's path relative to the store's directory (POSIX separators)."""
    return f"run-{ordinal:06d}/{table}/shard-{shard:08d}.parquet"


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def publish(root: Path, rel: str, table: Any) -> None:
    """Write an Arrow table to `root/rel` atomically: temporary name, fsync, rename."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    final = root / rel
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f"{final.name}{TMP_MARK}{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        with tmp.open("wb") as fh:
            # Dictionaries for the text columns only: on floats they cost more than half of
            # the writing time and save nothing (bench/README.md).
            strings = [f.name for f in table.schema if pa.types.is_string(f.type)]
            pq.write_table(
                table, fh, compression="snappy", row_group_size=122_880, use_dictionary=strings
            )
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise StorageError(f"cannot write {final}: {exc.strerror or exc}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(final.parent)


def write_shard(
    ir: ProjectIR, root: Path, key: str, ordinal: int, shard: int, batch: EpisodeBatch
) -> ShardFiles:
    """Publish a batch as one Parquet file per stored table (its episodes and raw steps;
    the abstract experiences are views over them)."""
    by_name = {t.name: t for t in tables(ir)}
    parts: dict[str, dict[str, Any]] = {}
    if batch.n_episodes:
        parts["episodes"] = episode_columns(ir, key, ordinal, batch)
        parts["raw_steps"] = raw_columns(ir, ordinal, batch)
    out = ShardFiles(shard, episodes=batch.n_episodes, robot_steps=batch.robot_steps)
    writer = f"{socket.gethostname()}:{os.getpid()}".encode()
    published: list[tuple[str, str, Any]] = []
    for name, cols in parts.items():
        table = arrow_table(cols, by_name[name]).replace_schema_metadata({WRITER_KEY: writer})
        if table.num_rows:
            published.append((name, shard_path(ordinal, shard, name), table))
    # The tables are encoded, written and synced side by side: pyarrow and the file system
    # release the GIL, so a shard's files take about the time of its largest.
    with ThreadPoolExecutor(max_workers=max(1, len(published))) as pool:
        for done in [pool.submit(publish, root, rel, table) for _, rel, table in published]:
            done.result()
    out.files = [(name, rel, int(table.num_rows)) for name, rel, table in published]
    if batch.n_episodes:
        out.status.update(batch.episodes["status"])
        out.restarted = int((np.asarray(batch.episodes["attempts"]) > 1).sum())
    return out
