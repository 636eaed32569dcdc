"""Collection on a real local Ray instance equals the local executor, row for row."""

from __future__ import annotations

import contextlib
import shutil
from pathlib import Path

import duckdb
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.runtime.executor import collect
from tests.episodes import dump
from tests.runtime.killing import kill_once_stored, start_ray_driver

ray = pytest.importorskip("ray")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SHARD = 128


def test_ray_equals_local_and_survives_a_dead_worker(
    local_ray: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    compiled = ensure_compiled([AGILO])
    local = collect(
        compiled, tmp_path / "local.duckdb", "nav_experience", "medium_curves", shard_size=SHARD
    )
    remote = collect(
        compiled,
        tmp_path / "ray.duckdb",
        "nav_experience",
        "medium_curves",
        shard_size=SHARD,
        executor="ray",
    )
    assert local.stored == remote.stored == 861
    # The worker of shard 1 was killed once, and Ray ran the task again.
    assert local_ray.exists()
    assert dump(tmp_path / "local.duckdb") == dump(tmp_path / "ray.duckdb")


def test_killed_ray_driver_resumes_to_the_local_result(
    local_ray: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    killed = tmp_path / "killed.duckdb"
    proc = start_ray_driver(AGILO, killed, tmp_path, 1)
    kill_once_stored(proc, 50)
    compiled = ensure_compiled([AGILO])
    with contextlib.closing(duckdb.connect(str(killed), read_only=True)) as con:
        row = con.execute("SELECT count(*) FROM episodes").fetchone()
    assert row is not None and 50 <= row[0] < 533 and row[0] % 10 == 0
    resumed = collect(
        compiled,
        killed,
        "nav_experience",
        "medium_curves_fast",
        shard_size=10,
        executor="ray",
    )
    assert resumed.skipped == row[0] and resumed.stored == 533 - row[0]
    collect(
        compiled, tmp_path / "whole.duckdb", "nav_experience", "medium_curves_fast", shard_size=10
    )
    assert dump(killed) == dump(tmp_path / "whole.duckdb")


def test_ray_workers_run_the_drivers_package_without_specs_or_build_on_disk(
    local_ray: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    specs = tmp_path / "specs"
    shutil.copytree(AGILO, specs)
    compiled = ensure_compiled([specs], tmp_path / "build")
    # The workers get the compiled package: neither the specs nor the build need exist.
    shutil.rmtree(specs)
    shutil.rmtree(tmp_path / "build")
    remote = collect(
        compiled,
        tmp_path / "ray.duckdb",
        "nav_experience",
        "medium_curves_fast",
        shard_size=SHARD,
        executor="ray",
    )
    assert remote.stored == 533
    local = collect(
        compiled,
        tmp_path / "local.duckdb",
        "nav_experience",
        "medium_curves_fast",
        shard_size=SHARD,
    )
    assert local.stored == 533
    assert dump(tmp_path / "ray.duckdb") == dump(tmp_path / "local.duckdb")
