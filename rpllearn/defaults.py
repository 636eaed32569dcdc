"""Defaults that several stages (and the command line) share, each written once."""

from __future__ import annotations

from pathlib import Path
from typing import Final

__all__ = ["DEFAULT_DB", "LANES", "MAX_EPISODE_STEPS", "MAX_SETUP_STEPS", "SHARD_SIZE"]

#: The episode database of a project, in the working directory.
DEFAULT_DB: Final = Path("experiences.duckdb")
#: Parameterizations per shard: the unit of resuming a collection, and of a Ray task.
SHARD_SIZE: Final = 16384
#: Robots simulated at once in active collection.
LANES: Final = 4096
#: Cycles an episode may record before it is aborted as too long.
MAX_EPISODE_STEPS: Final = 2000
#: Cycles a lane may wait for its start condition before it is aborted as never started.
MAX_SETUP_STEPS: Final = 2000
