"""The Ray executor: shards as Ray tasks, the driver as the single DuckDB writer.

Each task compiles nothing new (the driver wrote the plan package), imports it, and runs
the vectorized simulator, monitor and abstraction on its shard with the shard's spawned
seed, so the episodes equal those of the local executor row for row. Ray retries a task
whose worker died; a shard reaches the database whole or not at all.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from rpllearn.compiler.pipeline import Compiled
from rpllearn.errors import RpllearnError
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch
from rpllearn.runtime.generator import Shard

__all__ = ["ray_batches"]


def _collect_task(
    sha256: str,
    cwd: str,
    spec_paths: list[str],
    out: str,
    experience_class: str,
    distribution: str,
    shard: Shard,
    options: CollectOptions,
) -> EpisodeBatch:
    _chaos(shard)
    # Spec file names are part of the spec hash; resolve them as the driver did.
    os.chdir(cwd)
    from rpllearn.compiler.pipeline import compile_project
    from rpllearn.runtime.collect import collect_shard

    key = (sha256, cwd, tuple(spec_paths), out)
    compiled = _COMPILED.get(key)
    if compiled is None:  # a worker process runs many tasks: compile once per process
        compiled = compile_project([Path(p) for p in spec_paths], Path(out))
        if compiled.ir.sha256 != sha256:
            raise RpllearnError(
                f"the Ray worker sees other specs than the driver in {cwd} "
                f"(sha256 {compiled.ir.sha256[:12]} != {sha256[:12]}); share the spec files"
            )
        _COMPILED[key] = compiled
    return collect_shard(compiled, experience_class, distribution, shard, options)


CHAOS_ENV = "RPLLEARN_CHAOS_KILL_ONCE"
_COMPILED: dict[tuple[str, str, tuple[str, ...], str], Compiled] = {}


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
    sha256: str,
    spec_paths: Sequence[Path],
    out: Path,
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
        refs = [
            task.remote(
                sha256,
                os.getcwd(),
                [str(p) for p in spec_paths],
                str(out),
                experience_class,
                distribution,
                shard,
                options,
            )
            for shard in shards
        ]
        for ref in refs:
            yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()
