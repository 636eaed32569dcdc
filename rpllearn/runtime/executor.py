"""Executors of a collection run: shards collected locally or on Ray, and stored.

In the single-file layout one writer thread of this process stores every shard. In the
Parquet layout the process that collected a shard writes its files (a Ray worker, or this
process's writer thread), and this process commits the shard's manifest rows.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from rpllearn.compiler.depends import Counts, collected_from
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.shards import ShardFiles
from rpllearn.db.store import EpisodeStore, command, run_key
from rpllearn.defaults import SHARD_SIZE, Executor, StorageLayout, choose
from rpllearn.errors import SimError, StorageError
from rpllearn.runtime.budget import physical_memory, shard_memory_error
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch, ShardJob
from rpllearn.runtime.generator import Shard, shards
from rpllearn.spec.check.digest import differing_documents, stored_digests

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


#: This machine's memory as a collection sees it (a shard must fit it); a name of this
#: module, so that a test can stand in another machine.
_machine_memory = physical_memory


def pending_shards(
    store: EpisodeStore, key: str, size: int, shard_size: int, seed: int
) -> tuple[list[Shard], int]:
    """Shards of the run not yet stored, and how many parameterizations are already stored.

    Counted by the database per shard (not by reading every stored index), so a resume
    costs memory by the number of shards, not by the distribution's size.
    """
    if shard_size < 1:
        raise SimError(f"shard size must be at least 1, got {shard_size}")
    stored = {
        int(shard): int(count)
        for shard, count in store.query(
            "SELECT param_index // ? AS shard, count(*) FROM episodes WHERE run_id = ? "
            "GROUP BY shard",
            [shard_size, key],
        )
    }
    todo = []
    for sh in shards(size, shard_size, seed):
        have = stored.get(sh.index, 0)
        if have == 0:
            todo.append(sh)
        elif have != sh.size:
            raise StorageError(
                f"run {key} has shard {sh.index} only partly stored ({have} of {sh.size}): "
                f"resume with the --shard-size the run started with; if episodes of the run "
                f"were deleted, delete the whole run to collect it again: "
                f"{command(store.ir, store.path, ['experiences', 'delete'], ['--run', key])}"
            )
    return todo, sum(stored.values())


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


def _same_specs(
    store: EpisodeStore, key: str, compiled: Compiled, db: Path, counts: Counts
) -> None:
    """A run is resumed only from specs its episodes, parameters and abstractions follow
    from as they were (`counts`, see `rpllearn.compiler.depends`): one run must not mix two
    projects' episodes. A run that recorded no digests must have been made from these very
    specs."""
    row = store.con.execute("SELECT spec_sha256 FROM runs WHERE run_id = ?", [key]).fetchone()
    if row is None or row[0] == compiled.ir.sha256:
        return
    old, new = stored_digests(store.run_digests(key)), compiled.spec.digests
    changes = (
        differing_documents(old, new, counts, "run")
        if old is not None and new is not None
        else None
    )
    if changes == []:
        return
    what = f"{'; '.join(changes)}; " if changes else ""
    raise StorageError(
        f"run {key} in {db} was made from other specs ({what}sha256 {str(row[0])[:12]}, "
        f"these are {compiled.ir.sha256[:12]}), so it cannot be resumed from them: collect "
        f"with another --seed or --db, or delete the run first: "
        f"{command(compiled.ir, db, ['experiences', 'delete'], ['--run', key])}"
    )


def _digests_json(compiled: Compiled) -> str | None:
    """The digests of the specs of `compiled`, as a run records them."""
    digests = compiled.spec.digests
    return json.dumps(digests.to_json(), sort_keys=True) if digests is not None else None


def _batches(
    job: ShardJob,
    todo: list[Shard],
    executor: Executor,
    ray_address: str | None,
    ray_workers: int | None,
) -> Iterable[EpisodeBatch]:
    """The batches of the shards `todo`, in shard order, collected by `executor`."""
    if executor is Executor.local:
        return (job.collect(sh) for sh in todo)
    from rpllearn.runtime.ray_executor import ray_batches

    return ray_batches(job, todo, ray_address, num_cpus=ray_workers)


@dataclass
class _Writer:
    """Stores batches in shard order on one writer thread and accounts for them.

    Shard k is stored while shard k+1 is simulated (numpy, pyarrow and DuckDB release the
    GIL for their bulk work).
    """

    store: EpisodeStore
    key: str
    ordinal: int
    report: CollectReport
    start: float
    progress: Progress | None
    pending: tuple[Future[None], Future[int], EpisodeBatch] | None = None

    def settle(self) -> None:
        """Wait for the batch being stored (raising its error, if any) and account for it."""
        if self.pending is None:
            return
        begun, committed, batch = self.pending
        self.pending = None
        begun.result()  # the first error, if storing failed
        _account(self.report, batch, committed.result())
        self._progressed()

    def commit_files(self, files: ShardFiles) -> None:
        """Parquet layout: commit the manifest rows of a shard another process wrote."""
        _account_files(self.report, files, self.store.commit_files(self.key, files))
        self._progressed()

    def _progressed(self) -> None:
        self.report.seconds = time.perf_counter() - self.start
        if self.progress is not None:
            self.progress(self.report)

    def submit(self, pool: ThreadPoolExecutor, batch: EpisodeBatch, shard: int) -> None:
        """Start storing `batch`, shard `shard`."""
        self.settle()
        store = self.store
        begun = pool.submit(store.begin_batch, self.key, self.ordinal, batch)
        committed = pool.submit(store.commit_batch, self.key, self.ordinal, batch, shard)
        self.pending = (begun, committed, batch)


def _described(shard_size: int, options: CollectOptions) -> str:
    """The options of a run as its `runs` row records them."""
    return (
        f"--shard-size {shard_size} --lanes {options.lanes} "
        f"max_episode_steps={options.max_episode_steps} "
        f"max_setup_steps={options.max_setup_steps}"
    )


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
    ray_workers: int | None = None,
    progress: Progress | None = None,
    max_shards: int | None = None,
    layout: StorageLayout | str | None = None,
    data_dir: Path | None = None,
) -> CollectReport:
    """Collect the distribution's experiences into `db`, resuming a previous run.

    With `max_shards`, at most that many of the shards not yet stored are collected (the
    first ones); running the same collection again continues with the rest. `layout` and
    `data_dir` choose the layout of a database created now (`EpisodeStore`); an existing
    database is collected into in its own layout. With the Parquet layout and the Ray
    executor, the workers write their shards' files and this process commits only their
    manifest rows. A shard that cannot fit in this machine's memory (`shard_memory_error`;
    on Ray, the driver's machine stands in for the workers') is refused before anything is
    stored, unless the collection is complete. `ray_workers` is the number of workers of
    the local Ray instance the Ray executor starts (default: one a core); a cluster at
    `ray_address` has its own.
    """
    executor = choose(Executor, executor, "executor")
    if ray_workers is not None and (executor is not Executor.ray or ray_address is not None):
        raise SimError(
            "--workers is the number of workers of the local Ray instance --executor ray "
            "starts; "
            + ("a cluster at --address has its own" if ray_address else "give --executor ray")
        )
    options = options or CollectOptions()
    size = compiled.ir.distribution(distribution).size
    compiled.ir.experience_class(experience_class)  # a clear error for an unknown class
    too_big = shard_memory_error(
        compiled.ir,
        experience_class,
        distribution,
        shard_size,
        options.max_episode_steps,
        _machine_memory(),
    )
    if too_big is not None and not db.exists():
        raise SimError(too_big)  # before a database is created
    key = run_key(experience_class, distribution, seed)
    with EpisodeStore(db, compiled.ir, layout=layout, data_dir=data_dir) as store:
        _same_specs(
            store, key, compiled, db, collected_from(compiled.ir, experience_class, distribution)
        )
        todo, done = pending_shards(store, key, size, shard_size, seed)
        complete = not todo
        if max_shards is not None:
            todo = todo[: max(0, max_shards)]
        if todo and too_big is not None:
            raise SimError(too_big)  # a complete collection has nothing left to hold
        ordinal = store.run_ordinal(
            key,
            experience_class,
            distribution,
            seed,
            options=_described(shard_size, options),
            digests=_digests_json(compiled),
            complete=complete,
        )
        report = CollectReport(key, size, skipped=done)
        start = time.perf_counter()
        if progress is not None:
            progress(report)
        job = ShardJob(compiled, experience_class, distribution, options)
        writer = _Writer(store, key, ordinal, report, start, progress)
        _store_shards(job, todo, writer, executor, ray_address, ray_workers)
    # Closing checkpoints the database: part of storing, so part of the time.
    report.seconds = time.perf_counter() - start
    return report


def _store_shards(
    job: ShardJob,
    todo: list[Shard],
    writer: _Writer,
    executor: Executor,
    ray_address: str | None,
    ray_workers: int | None,
) -> None:
    """Collect the shards `todo` with `executor` and store each one through `writer`."""
    store = writer.store
    if executor is Executor.ray and store.layout is StorageLayout.parquet:
        # The workers write their shards' files; this process commits their manifests.
        from rpllearn.runtime.ray_executor import ray_shard_files

        assert store.root is not None
        key, ordinal = writer.key, writer.ordinal
        for files in ray_shard_files(
            job, todo, ray_address, key=key, ordinal=ordinal, root=store.root, num_cpus=ray_workers
        ):
            writer.commit_files(files)
        return
    batches = _batches(job, todo, executor, ray_address, ray_workers)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rpllearn-writer") as pool:
        for sh, batch in zip(todo, batches, strict=True):
            writer.submit(pool, batch, sh.index)
        writer.settle()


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
        _same_specs(store, key, compiled, db, collected_from(compiled.ir, experience_class, "-"))
        done = store.stored_indices(key)
        if done:
            return PassiveReport(key, 0, skipped=len(done))
        found = detect_episodes(compiled, experience_class, read_log(compiled, log), overrides)
        report = PassiveReport(key, found.n_episodes, detection=found)
        if found.batch is not None and found.n_episodes:
            ordinal = store.run_ordinal(
                key, experience_class, "-", 0, "passive", str(log), digests=_digests_json(compiled)
            )
            stored = store.write_batch(key, ordinal, found.batch)
            _account(report, found.batch, stored)
    report.seconds = time.perf_counter() - start
    return report


def shard_size_for_steps(compiled: Compiled, experience_class: str, shard_steps: int) -> int:
    """Parameterizations per shard for about `shard_steps` robot-steps (Ray task overhead)."""
    compiled.ir.experience_class(experience_class)
    per_episode = 100  # a typical episode of a few seconds at 10 Hz, with its setup
    return max(1, shard_steps // per_episode)
