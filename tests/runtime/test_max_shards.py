"""A collection limited to its first shards (`max_shards`) continues where it stopped."""

from __future__ import annotations

import contextlib
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.runtime.executor import collect
from tests.episodes import dump

REPO = Path(__file__).resolve().parents[2]
BRAKE = REPO / "tests" / "data" / "brake_skill"
CLASS, DIST, SIZE = "brake_experience", "brakes", 297


@pytest.fixture(scope="module")
def brake(tmp_path_factory: pytest.TempPathFactory) -> Compiled:
    return ensure_compiled([BRAKE], tmp_path_factory.mktemp("plans") / "brake_skill")


def test_first_shards_then_the_rest_store_what_one_run_stores(
    brake: Compiled, tmp_path: Path
) -> None:
    parts, whole = tmp_path / "parts.duckdb", tmp_path / "whole.duckdb"
    with contextlib.chdir(tmp_path):
        first = collect(brake, parts, CLASS, DIST, shard_size=100, max_shards=2)
        assert (first.stored, first.skipped) == (200, 0)
        rest = collect(brake, parts, CLASS, DIST, shard_size=100)
        assert (rest.stored, rest.skipped) == (SIZE - 200, 200)
        again = collect(brake, parts, CLASS, DIST, shard_size=100, max_shards=5)
        assert (again.stored, again.skipped) == (0, SIZE)
        collect(brake, whole, CLASS, DIST, shard_size=100)
    assert dump(parts, exclude={"episodes": "run_id"}) == dump(
        whole, exclude={"episodes": "run_id"}
    )
