"""Ray workers that write their own shards (Parquet layout), on a real local Ray instance.

The driver only schedules the shards and commits their manifest rows; the files are
written by the workers, and hold the rows of the local executor, row for row.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.shards import WRITER_KEY
from rpllearn.db.store import EpisodeStore, default_data_dir
from rpllearn.runtime.executor import collect
from rpllearn.runtime.ray_executor import CHAOS_ENV

ray = pytest.importorskip("ray")
pq = pytest.importorskip("pyarrow.parquet")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

SHARD = 128


def dump(compiled: Compiled, db: Path) -> dict[str, list[tuple[object, ...]]]:
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        return {
            t.name: store.query(f'SELECT * FROM "{t.name}" ORDER BY ALL')
            for t in tables(compiled.ir)
        }


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A local Ray instance with 2 CPUs; the worker of shard 1 dies once (chaos marker)."""
    marker = tmp_path_factory.mktemp("chaos") / "killed"
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {CHAOS_ENV: str(marker)}},
    )
    try:
        yield marker
    finally:
        ray.shutdown()


def test_ray_workers_write_their_shards_with_the_rows_of_the_local_executor(
    local_ray: Path, compiled: Compiled, work: Path
) -> None:
    local, remote = work / "local.duckdb", work / "ray.duckdb"
    a = collect(compiled, local, "nav_experience", "medium_curves", shard_size=SHARD)
    b = collect(
        compiled,
        remote,
        "nav_experience",
        "medium_curves",
        shard_size=SHARD,
        executor="ray",
        layout="parquet",
    )
    assert a.stored == b.stored == 861 and a.status == b.status
    assert a.robot_steps == b.robot_steps and a.restarted == b.restarted
    assert local_ray.exists()  # the worker of shard 1 died once, and Ray ran it again
    assert dump(compiled, remote) == dump(compiled, local)
    # Seven shards, four files each, every one written by a worker process, not the driver.
    written = sorted(p for p in default_data_dir(remote).rglob("*") if p.is_file())
    assert len(written) == 28
    writers = {pq.read_schema(p).metadata[WRITER_KEY].decode() for p in written}
    assert writers and all(not w.endswith(f":{os.getpid()}") for w in writers)
    # A resumed run commits nothing more.
    again = collect(
        compiled, remote, "nav_experience", "medium_curves", shard_size=SHARD, executor="ray"
    )
    assert again.stored == 0 and again.skipped == 861
    assert dump(compiled, remote) == dump(compiled, local)
