"""The Ray executor: shards as Ray tasks, the driver as the single DuckDB writer.

The driver puts its compiled plan package (the IR and the verified generated text) into
Ray's object store once; each task runs it from memory (nothing is recompiled, no spec or
build directory is read on the worker's machine) with the vectorized simulator, monitor and
abstraction on its shard with the shard's spawned seed, so the episodes equal those of the
local executor row for row. Ray retries a task whose worker died; a shard reaches the
database whole or not at all.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from typing import Any

from rpllearn.compiler.pipeline import Compiled
from rpllearn.errors import RpllearnError
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch
from rpllearn.runtime.generator import Shard

__all__ = ["ray_batches"]


def _collect_task(
    compiled: Compiled,
    experience_class: str,
    distribution: str,
    shard: Shard,
    options: CollectOptions,
) -> EpisodeBatch:
    _chaos(shard)
    from rpllearn.runtime.collect import collect_shard

    return collect_shard(compiled, experience_class, distribution, shard, options)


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


def ray_batches(
    compiled: Compiled,
    experience_class: str,
    distribution: str,
    shards: Sequence[Shard],
    options: CollectOptions,
    address: str | None,
    *,
    num_cpus: int | None = None,
    max_retries: int = 3,
) -> Iterator[EpisodeBatch]:
    """Collect `shards` as Ray tasks; yield their batches in shard order."""
    try:
        import ray
    except ImportError:
        raise RpllearnError("the Ray executor needs Ray: pip install 'rpllearn[ray]'") from None
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is None:
            kwargs["num_cpus"] = num_cpus
        ray.init(address=address, **kwargs)
        started = True
    try:
        task = ray.remote(max_retries=max_retries)(_collect_task)
        package = ray.put(compiled)  # once, not once per task
        refs = [
            task.remote(package, experience_class, distribution, shard, options) for shard in shards
        ]
        for ref in refs:
            yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()
