"""Fixtures of the runtime tests: a real local Ray instance."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from rpllearn.runtime.ray_executor import CHAOS_ENV


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A local Ray instance with 2 CPUs; the worker of shard 1 dies once (chaos marker).
    One per test module, so that each module's chaos marker is its own."""
    ray = pytest.importorskip("ray")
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
