"""`collect --workers N`: the size of the local Ray instance the Ray executor starts."""

from __future__ import annotations

from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import SimError
from rpllearn.runtime.executor import collect
from rpllearn.runtime.ray_executor import _ray
from tests.commandline import cli
from tests.episodes import dump

ray = pytest.importorskip("ray")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SPIN = REPO / "tests" / "data" / "spin_skill"


@pytest.mark.parametrize(
    ("executor", "address", "says"),
    [("local", None, "give --executor ray"), ("ray", "10.0.0.1:6379", "has its own")],
)
def test_workers_go_with_a_local_ray_instance_only(
    work: Path, executor: str, address: str | None, says: str
) -> None:
    compiled = ensure_compiled([SPIN])
    db = work / "none.duckdb"
    with pytest.raises(SimError, match=says):
        collect(
            compiled, db, "spin_experience", "spins",
            executor=executor, ray_address=address, ray_workers=2,
        )  # fmt: skip
    assert not db.exists()  # refused before anything was made


def test_the_local_instance_has_as_many_cpus_as_workers() -> None:
    assert not ray.is_initialized()
    module, started = _ray(None, 1)
    try:
        assert started and module.cluster_resources()["CPU"] == 1.0
    finally:
        ray.shutdown()


def test_collect_with_one_ray_worker_stores_what_the_local_executor_does(work: Path) -> None:
    for name, extra in (("local", []), ("ray", ["--executor", "ray", "--workers", "1"])):
        proc = cli(work, "collect", str(SPIN), "-e", "spin_experience", "-d", "spins",
                   "--shard-size", "16", "--db", f"{name}.duckdb", *extra)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
    assert dump(work / "local.duckdb") == dump(work / "ray.duckdb")
