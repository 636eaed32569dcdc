"""Storing one shard: DuckDB insert against Parquet files: ``python bench/bench_ingest.py``.

Options: ``--quick`` (a coarser grid, a smaller shard).

Collects one shard of the dense AGILO distribution of ``bench_collect.py`` (16 441
parameterizations, 795 356 recorded robot-steps) once, then stores that same batch
REPEAT times in each way and reports the median time, robot-steps per second and bytes per
recorded robot-step on disk:

* ``DuckDB``: ``EpisodeStore.write_batch`` into a fresh file (open, insert the episodes
  and raw steps, commit, close: what a collection does; the abstract experiences are
  views over them),
* ``Parquet (<codec>)``: the same two tables as Arrow tables built from the batch, each
  written by pyarrow into a fresh directory that is then renamed into place (how a shard
  would be published atomically), for the codecs none, snappy and zstd,
* ``Parquet (snappy), float32 raw``: the raw steps' measured columns stored as float32
  (fewer bytes a step; their precision is far beyond the simulated noise),
* ``Parquet (snappy), 2 shards in 2 threads``: two shards written at once (pyarrow releases
  the GIL), the aggregate rate: what writers in parallel give on this machine,
* ``write_shard``: the collection's own writer (the Parquet layout's files of a shard,
  its tables written side by side, parameter values rounded once per distinct value),
  and ``write_shard, serial``: the same with the tables written one after another and
  every value rounded on its own (the writer before, for the ratio),
* ``read back``: a DuckDB ``count(*), sum(x)`` over the raw steps, from the DuckDB table
  and through ``read_parquet`` over the shard's file (what a view would cost a query).

A report, never a test; the storage layout is not changed by it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import duckdb
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench_collect import _project  # noqa: E402

from rpllearn.compiler.pipeline import Compiled  # noqa: E402
from rpllearn.db import shards as shards_module  # noqa: E402
from rpllearn.db.shards import write_shard  # noqa: E402
from rpllearn.db.store import EpisodeStore, run_key  # noqa: E402
from rpllearn.logio import log_number  # noqa: E402
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch, collect_shard  # noqa: E402
from rpllearn.runtime.generator import shards  # noqa: E402

REPEAT = 5


def _tables(compiled: Compiled, batch: EpisodeBatch, raw_f32: bool) -> dict[str, pa.Table]:
    """The stored tables of a shard as Arrow tables (the columns the DuckDB store writes:
    episodes and raw steps; the abstract experiences are views)."""
    ids = np.asarray(batch.episodes["param_index"], np.int64)  # the shard's own episode ids
    n = batch.n_episodes
    episodes: dict[str, Any] = {
        "episode_id": ids,
        "run_id": pa.array(["bench"] * n),
        "experience_class": pa.array([batch.experience_class] * n),
    }
    for name, values in batch.episodes.items():
        episodes[name] = values if not isinstance(values, list) else pa.array(values)
    raw_type = np.float32 if raw_f32 else np.float64
    raw = {
        "episode_id": ids[batch.raw["episode"]],
        "step": batch.raw["step"],
        "t": batch.raw["t"],
        **{c: np.asarray(batch.raw[c], raw_type) for c in compiled.ir.raw_columns},
    }
    return {"episodes": pa.table(episodes), "raw_steps": pa.table(raw)}


def _write_parquet(tables: dict[str, pa.Table], into: Path, codec: str) -> int:
    """Write a shard's tables into a fresh directory, publish it by a rename; its bytes."""
    tmp = into.with_name(into.name + ".tmp")
    tmp.mkdir(parents=True)
    for name, table in tables.items():
        pq.write_table(table, tmp / f"{name}.parquet", compression=codec)
    os.replace(tmp, into)
    return sum(f.stat().st_size for f in into.iterdir())


class _OneAfterAnother:
    """A stand-in for a thread pool that runs every task when it is submitted."""

    def __init__(self, max_workers: int = 1) -> None:
        pass

    def __enter__(self) -> _OneAfterAnother:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        done: Future[Any] = Future()
        done.set_result(fn(*args))
        return done


@contextlib.contextmanager
def _serial_writer() -> Iterator[None]:
    """`write_shard` as it was: tables one after another, each value rounded on its own."""
    pool, rounding = shards_module.ThreadPoolExecutor, shards_module.log_numbers

    def one_by_one(values: Any) -> Any:
        return np.array([log_number(v) for v in values.tolist()], np.float64)

    shards_module.ThreadPoolExecutor = _OneAfterAnother  # type: ignore[assignment,misc]
    shards_module.log_numbers = one_by_one
    try:
        yield
    finally:
        shards_module.ThreadPoolExecutor, shards_module.log_numbers = pool, rounding  # type: ignore[misc]


def _median(measure: Callable[[], float]) -> float:
    return statistics.median(measure() for _ in range(REPEAT))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a coarser grid (fewer episodes)")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rpllearn-bench-ingest-"))
    try:
        compiled = _project(work, "0.05" if args.quick else "0.02")
        size = compiled.ir.distribution("dense_curves").size
        sh = shards(size, size, 0)[0]
        batch = collect_shard(
            compiled, "nav_experience", "dense_curves", sh, CollectOptions(lanes=min(size, 16384))
        )
        steps = batch.robot_steps
        key = run_key("nav_experience", "dense_curves", 0)
        rows: list[tuple[str, float, float]] = []  # (case, seconds, bytes)

        sizes: list[int] = []

        def duckdb_store() -> float:
            db = work / "shard.duckdb"
            db.unlink(missing_ok=True)
            t0 = time.perf_counter()
            with EpisodeStore(db, compiled.ir) as store:
                store.write_batch(key, store.run_ordinal(key, "-", "-", 0), batch)
            seconds = time.perf_counter() - t0
            sizes.append(db.stat().st_size)
            return seconds

        secs = _median(duckdb_store)
        rows.append(("DuckDB (insert, commit, close)", secs, float(sizes[-1])))

        def parquet(codec: str, raw_f32: bool = False) -> tuple[float, float]:
            written: list[int] = []

            def once() -> float:
                into = work / "shard-0"
                shutil.rmtree(into, ignore_errors=True)
                t0 = time.perf_counter()
                written.append(_write_parquet(_tables(compiled, batch, raw_f32), into, codec))
                return time.perf_counter() - t0

            return _median(once), float(written[-1])

        for codec in ("none", "snappy", "zstd"):
            rows.append((f"Parquet ({codec})", *parquet(codec)))
        rows.append(("Parquet (snappy), float32 raw", *parquet("snappy", raw_f32=True)))

        def two_threads() -> float:
            for k in range(2):
                shutil.rmtree(work / f"par-{k}", ignore_errors=True)
            t0 = time.perf_counter()
            with ThreadPoolExecutor(2) as pool:
                list(
                    pool.map(
                        lambda k: _write_parquet(
                            _tables(compiled, batch, False), work / f"par-{k}", "snappy"
                        ),
                        range(2),
                    )
                )
            return (time.perf_counter() - t0) / 2  # per shard

        rows.append(("Parquet (snappy), 2 shards in 2 threads", _median(two_threads), rows[2][2]))

        def own_writer() -> float:
            root = work / "layout"
            shutil.rmtree(root, ignore_errors=True)
            t0 = time.perf_counter()
            written = write_shard(compiled.ir, root, key, 1, 0, batch)
            seconds = time.perf_counter() - t0
            sizes.append(sum((root / rel).stat().st_size for _, rel, _ in written.files))
            return seconds

        seconds = _median(own_writer)
        rows.append(("write_shard (tables side by side)", seconds, float(sizes[-1])))
        with _serial_writer():
            rows.append(("write_shard, serial (before)", _median(own_writer), float(sizes[-1])))

        print(f"one shard: {batch.n_episodes} episodes, {steps:,} recorded robot-steps")
        print(f"{'case':<42} {'seconds':>8} {'robot-steps/s':>14} {'bytes/step':>11}")
        for name, seconds, nbytes in rows:
            print(f"{name:<42} {seconds:>8.3f} {steps / seconds:>14,.0f} {nbytes / steps:>11.1f}")

        with contextlib.closing(duckdb.connect(str(work / "shard.duckdb"), read_only=True)) as con:
            _write_parquet(_tables(compiled, batch, False), work / "read-0", "snappy")
            shard_read = str(work / "read-0" / "raw_steps.parquet")
            for name, sql, params in (
                ("read back from the DuckDB table", "SELECT count(*), sum(x) FROM raw_steps", []),
                ("read back through read_parquet", "SELECT count(*), sum(x) FROM read_parquet(?)",
                 [shard_read]),
            ):  # fmt: skip
                t0 = time.perf_counter()
                for _ in range(REPEAT):
                    con.execute(sql, params).fetchall()
                print(f"{name:<42} {(time.perf_counter() - t0) / REPEAT:>8.4f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
