"""The Ray executor: shards as Ray tasks; the driver stores them, or commits their files.

The driver puts its compiled plan package (the IR and the verified generated text) into
Ray's object store once; each task runs it from memory (nothing is recompiled, no spec or
build directory is read on the worker's machine) with the vectorized simulator and monitor
on its shard with the shard's spawned seed, so the episodes equal those of the local
executor row for row. Ray retries a task whose worker died; a shard reaches the
database whole or not at all.

In the single-file layout each task returns its shard's columns and the driver inserts
them. In the Parquet layout each task writes its shard's files itself (into the data
directory, which every worker must see at the same path) and returns only their names
and the shard's counts, so the driver's work per shard does not grow with the shard.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.shards import ShardFiles, write_shard
from rpllearn.errors import RpllearnError
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch, ShardJob
from rpllearn.runtime.generator import Shard

__all__ = ["ray_batches", "ray_shard_files"]


def _collect_task(
    compiled: Compiled,
    shard: Shard,
    experience_class: str,
    distribution: str,
    options: CollectOptions,
) -> EpisodeBatch:
    _chaos(shard)
    from rpllearn.runtime.collect import collect_shard

    return collect_shard(compiled, experience_class, distribution, shard, options)


def _files_task(
    compiled: Compiled,
    shard: Shard,
    experience_class: str,
    distribution: str,
    options: CollectOptions,
    key: str,
    ordinal: int,
    root: str,
) -> ShardFiles:
    batch = _collect_task(compiled, shard, experience_class, distribution, options)
    return write_shard(compiled.ir, Path(root), key, ordinal, shard.index, batch)


CHAOS_ENV = "RPLLEARN_CHAOS_KILL_ONCE"


def _chaos(shard: Shard) -> None:
    """Fault injection for tests of worker death: with RPLLEARN_CHAOS_KILL_ONCE=<path>, the
    worker running shard 1 dies abruptly once (the path marks that it happened)."""
    marker = os.environ.get(CHAOS_ENV)
    if not marker or shard.index != 1:
        return
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return
    os.close(fd)
    os._exit(1)


def _ray(address: str | None, num_cpus: int | None) -> tuple[Any, bool]:
    """The ray module, initialized (by this call when it says True)."""
    try:
        import ray
    except ImportError:
        raise RpllearnError("the Ray executor needs Ray: pip install 'rpllearn[ray]'") from None
    if ray.is_initialized():
        return ray, False
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address is None:
        kwargs["num_cpus"] = num_cpus
    ray.init(address=address, **kwargs)
    return ray, True


def _results(
    fn: Callable[..., Any],
    job: ShardJob,
    shards: Sequence[Shard],
    address: str | None,
    num_cpus: int | None,
    max_retries: int,
    *extra: object,
) -> Iterator[Any]:
    """Run `fn(package, shard, class, distribution, options, *extra)` as a Ray task for each
    shard (the package crosses to the workers through the object store once); yield the
    results in shard order."""
    ray, started = _ray(address, num_cpus)
    try:
        task = ray.remote(max_retries=max_retries)(fn)
        package = ray.put(job.compiled)
        common = (job.experience_class, job.distribution, job.options, *extra)
        refs = [task.remote(package, shard, *common) for shard in shards]
        for ref in refs:
            yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def ray_batches(
    job: ShardJob,
    shards: Sequence[Shard],
    address: str | None,
    *,
    num_cpus: int | None = None,
    max_retries: int = 3,
) -> Iterator[EpisodeBatch]:
    """Collect `shards` as Ray tasks; yield their batches in shard order."""
    yield from _results(_collect_task, job, shards, address, num_cpus, max_retries)


def ray_shard_files(
    job: ShardJob,
    shards: Sequence[Shard],
    address: str | None,
    *,
    key: str,
    ordinal: int,
    root: Path,
    num_cpus: int | None = None,
    max_retries: int = 3,
) -> Iterator[ShardFiles]:
    """Collect `shards` as Ray tasks that publish their files under `root`; yield what each
    wrote, in shard order, for the driver to commit."""
    where = str(root.resolve())
    yield from _results(
        _files_task, job, shards, address, num_cpus, max_retries, key, ordinal, where
    )
