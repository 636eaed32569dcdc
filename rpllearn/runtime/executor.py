"""Executors of a collection run: shards collected locally or on Ray, and stored.

In the single-file layout one writer thread of this process stores every shard. In the
Parquet layout the process that collected a shard writes its files (a Ray worker, or this
process's writer thread), and this process commits the shard's manifest rows.
"""

from __future__ import annotations

import contextlib
import time
from collections import Counter
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.shards import ShardFiles
from rpllearn.db.store import EpisodeStore, run_key
from rpllearn.defaults import SHARD_SIZE, Executor, StorageLayout, one_of
from rpllearn.errors import StorageError
from rpllearn.runtime.collect import (
    CollectOptions,
    EpisodeBatch,
    abstract_episodes,
    collect_shard,
)
from rpllearn.runtime.generator import Shard, shards

if TYPE_CHECKING:
    from rpllearn.runtime.passive import Detection

__all__ = ["CollectReport", "Progress", "collect", "pending_shards"]


@dataclass
class CollectReport:
    """What a collection run did."""

    run_key: str
    total: int
    stored: int = 0
    skipped: int = 0
    status: Counter[str] = field(default_factory=Counter)
    restarted: int = 0
    robot_steps: int = 0
    seconds: float = 0.0

    @property
    def steps_per_second(self) -> float:
        return self.robot_steps / self.seconds if self.seconds > 0 else 0.0


Progress = Callable[[CollectReport], None]


def pending_shards(
    store: EpisodeStore, key: str, size: int, shard_size: int, seed: int
) -> tuple[list[Shard], int]:
    """Shards of the run not yet stored, and how many parameterizations are already stored."""
    done = store.stored_indices(key)
    todo = []
    for sh in shards(size, shard_size, seed):
        have = sum(1 for i in range(sh.start, sh.stop) if i in done)
        if have == 0:
            todo.append(sh)
        elif have != sh.size:
            raise StorageError(
                f"run {key} has shard {sh.index} only partly stored ({have} of {sh.size}): "
                f"resume with the --shard-size the run started with; if episodes of the run "
                f"were deleted, delete the whole run (--run '{key}') to collect it again"
            )
    return todo, len(done)


def _account(report: CollectReport, batch: EpisodeBatch, stored: int) -> None:
    report.stored += stored
    report.status.update(batch.episodes["status"])
    report.restarted += int((batch.episodes["attempts"] > 1).sum()) if batch.n_episodes else 0
    report.robot_steps += batch.robot_steps


def _account_files(report: CollectReport, files: ShardFiles, stored: int) -> None:
    report.stored += stored
    report.status.update(files.status)
    report.restarted += files.restarted
    report.robot_steps += files.robot_steps


def _same_specs(store: EpisodeStore, key: str, compiled: Compiled, db: Path) -> None:
    """A run is resumed only from the specs it was made from: its episodes, parameters and
    abstractions follow from them, and one run must not mix two projects' episodes."""
    row = store.con.execute("SELECT spec_sha256 FROM runs WHERE run_id = ?", [key]).fetchone()
    if row is not None and row[0] != compiled.ir.sha256:
        raise StorageError(
            f"run {key} in {db} was made from other specs (sha256 {str(row[0])[:12]}, these "
            f"are {compiled.ir.sha256[:12]}), so it cannot be resumed from them: collect "
            f"with another --seed or --db, or delete the run first: rpllearn experiences "
            f"delete --run '{key}'"
        )


def _executor(name: Executor | str) -> Executor:
    """The executor of a name, as callers outside the command line give it."""
    try:
        return Executor(name)
    except ValueError:
        raise StorageError(f"unknown executor '{name}' ({one_of(Executor)})") from None


def collect(
    compiled: Compiled,
    db: Path,
    experience_class: str,
    distribution: str,
    *,
    seed: int = 0,
    shard_size: int = SHARD_SIZE,
    options: CollectOptions | None = None,
    executor: Executor | str = Executor.local,
    ray_address: str | None = None,
    progress: Progress | None = None,
    layout: StorageLayout | str | None = None,
    data_dir: Path | None = None,
) -> CollectReport:
    """Collect the distribution's experiences into `db`, resuming a previous run.

    `layout` and `data_dir` choose the layout of a database created now (`EpisodeStore`);
    an existing database is collected into in its own layout. With the Parquet layout and
    the Ray executor, the workers write their shards' files and this process commits only
    their manifest rows.
    """
    executor = _executor(executor)
    options = options or CollectOptions()
    size = compiled.ir.distribution(distribution).size
    compiled.ir.experience_class(experience_class)  # a clear error for an unknown class
    key = run_key(experience_class, distribution, seed)
    with EpisodeStore(db, compiled.ir, layout=layout, data_dir=data_dir) as store:
        described = (
            f"--shard-size {shard_size} --lanes {options.lanes} "
            f"max_episode_steps={options.max_episode_steps} "
            f"max_setup_steps={options.max_setup_steps}"
        )
        _same_specs(store, key, compiled, db)
        ordinal = store.run_ordinal(key, experience_class, distribution, seed, options=described)
        todo, done = pending_shards(store, key, size, shard_size, seed)
        report = CollectReport(key, size, skipped=done)
        start = time.perf_counter()
        if executor is Executor.ray and store.layout is StorageLayout.parquet:
            from rpllearn.runtime.ray_executor import ray_shard_files

            assert store.root is not None
            if progress is not None:
                progress(report)
            for files in ray_shard_files(
                compiled,
                experience_class,
                distribution,
                todo,
                options,
                ray_address,
                key=key,
                ordinal=ordinal,
                root=store.root,
            ):
                _account_files(report, files, store.commit_files(key, files))
                report.seconds = time.perf_counter() - start
                if progress is not None:
                    progress(report)
            report.seconds = time.perf_counter() - start
            return report
        batches: Iterable[EpisodeBatch]
        if executor is Executor.local:
            batches = (
                collect_shard(compiled, experience_class, distribution, sh, options, abstract=False)
                for sh in todo
            )
        else:
            from rpllearn.runtime.ray_executor import ray_batches

            batches = ray_batches(
                compiled,
                experience_class,
                distribution,
                todo,
                options,
                ray_address,
            )
        if progress is not None:
            progress(report)
        # One writer thread: shard k is stored while shard k+1 is simulated, and a local
        # shard's raw experiences are inserted while its abstract ones are computed (numpy
        # and DuckDB release the GIL for their bulk work). Writes stay in shard order.
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rpllearn-writer") as writer:
            pending: tuple[Future[None], Future[int], EpisodeBatch] | None = None

            def settle() -> None:
                nonlocal pending
                if pending is None:
                    return
                begun, committed, done = pending
                pending = None
                begun.result()  # the first error, if storing failed
                _account(report, done, committed.result())
                report.seconds = time.perf_counter() - start
                if progress is not None:
                    progress(report)

            for sh, batch in zip(todo, batches, strict=True):
                settle()
                begun = writer.submit(store.begin_batch, key, ordinal, batch)
                if executor is Executor.local:
                    try:
                        abstract_episodes(compiled, batch)
                    except BaseException:
                        with contextlib.suppress(Exception):
                            begun.result()
                        writer.submit(store.rollback).result()
                        raise
                committed = writer.submit(store.commit_batch, key, ordinal, batch, sh.index)
                pending = (begun, committed, batch)
            settle()
    # Closing checkpoints the database: part of storing, so part of the time.
    report.seconds = time.perf_counter() - start
    return report


@dataclass
class PassiveReport(CollectReport):
    """What a passive run did, with what the critic found in the log and the parameter
    values it used (`detection`; None when the log was stored before)."""

    detection: Detection | None = None


def collect_passive(
    compiled: Compiled,
    db: Path,
    experience_class: str,
    log: Path,
    overrides: dict[str, float] | None = None,
    *,
    layout: StorageLayout | str | None = None,
    data_dir: Path | None = None,
) -> PassiveReport:
    """Run the critic over a recorded log and store the recognised episodes (once per log).

    A log in which the critic recognises no episode leaves the database as it was (no
    empty run): the report's `detection` says why.
    """
    import hashlib

    from rpllearn.runtime.passive import detect_episodes, read_log

    try:
        digest = hashlib.sha256(log.read_bytes()).hexdigest()[:16]
    except OSError as exc:
        raise StorageError(f"cannot read log {log}: {exc.strerror}") from None
    key = f"passive:{experience_class}/{log.name}/sha256={digest}"
    start = time.perf_counter()
    with EpisodeStore(db, compiled.ir, layout=layout, data_dir=data_dir) as store:
        _same_specs(store, key, compiled, db)
        done = store.stored_indices(key)
        if done:
            return PassiveReport(key, 0, skipped=len(done))
        found = detect_episodes(compiled, experience_class, read_log(compiled, log), overrides)
        report = PassiveReport(key, found.n_episodes, detection=found)
        if found.batch is not None and found.n_episodes:
            ordinal = store.run_ordinal(key, experience_class, "-", 0, "passive", str(log))
            stored = store.write_batch(key, ordinal, found.batch)
            _account(report, found.batch, stored)
    report.seconds = time.perf_counter() - start
    return report


def shard_size_for_steps(compiled: Compiled, experience_class: str, shard_steps: int) -> int:
    """Parameterizations per shard for about `shard_steps` robot-steps (Ray task overhead)."""
    compiled.ir.experience_class(experience_class)
    per_episode = 100  # a typical episode of a few seconds at 10 Hz, with its setup
    return max(1, shard_steps // per_episode)
