"""Ray workers that write their own shards (Parquet layout), on a real local Ray instance.

The driver only schedules the shards and commits their manifest rows; the files are
written by the workers, and hold the rows of the local executor, row for row.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.shards import WRITER_KEY
from rpllearn.db.store import EpisodeStore, default_data_dir
from rpllearn.runtime.executor import collect
from tests.episodes import dump_project
from tests.runtime.killing import kill_once_stored, start_ray_driver

ray = pytest.importorskip("ray")
pq = pytest.importorskip("pyarrow.parquet")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

SHARD = 128
AGILO = Path(__file__).resolve().parents[2] / "specs" / "agilo"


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
    assert dump_project(compiled, remote) == dump_project(compiled, local)
    # Seven shards, a file each of episodes and raw steps (the abstract experiences are
    # views over them), every one written by a worker process, not the driver.
    written = sorted(p for p in default_data_dir(remote).rglob("*") if p.is_file())
    assert len(written) == 14
    writers = {pq.read_schema(p).metadata[WRITER_KEY].decode() for p in written}
    assert writers and all(not w.endswith(f":{os.getpid()}") for w in writers)
    # A resumed run commits nothing more.
    again = collect(
        compiled, remote, "nav_experience", "medium_curves", shard_size=SHARD, executor="ray"
    )
    assert again.stored == 0 and again.skipped == 861
    assert dump_project(compiled, remote) == dump_project(compiled, local)


def test_killed_ray_driver_resumes_to_the_local_result_without_duplicates(
    local_ray: Path, compiled: Compiled, work: Path
) -> None:
    killed = work / "killed.duckdb"
    proc = start_ray_driver(AGILO, killed, work, 2, "parquet")
    kill_once_stored(proc, 50)
    with EpisodeStore(killed, compiled.ir, read_only=True) as store:
        ((n,),) = store.query("SELECT count(*) FROM episodes")
    assert 50 <= n < 533 and n % 10 == 0
    resumed = collect(
        compiled,
        killed,
        "nav_experience",
        "medium_curves_fast",
        shard_size=10,
        executor="ray",
    )
    assert resumed.skipped == n and resumed.stored == 533 - n
    whole = work / "whole.duckdb"
    collect(compiled, whole, "nav_experience", "medium_curves_fast", shard_size=10)
    assert dump_project(compiled, killed) == dump_project(compiled, whole)
    (root,) = default_data_dir(killed).iterdir()
    with EpisodeStore(killed, compiled.ir, read_only=True) as store:
        named = {root / str(r[0]) for r in store.query("SELECT path FROM shard_files")}
    assert {p for p in root.rglob("*") if p.is_file()} == named
