"""Defaults and choices that several stages (and the command line) share, each written once."""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Final, TypeVar

from rpllearn.errors import StorageError

__all__ = [
    "DEFAULT_DB",
    "LANES",
    "MAX_EPISODE_STEPS",
    "MAX_SETUP_STEPS",
    "SHARD_SIZE",
    "Executor",
    "ExportFormat",
    "StorageLayout",
    "choose",
    "one_of",
]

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


class Executor(enum.StrEnum):
    """Where a collection's shards are simulated: in this process, or on a Ray cluster."""

    local = "local"
    ray = "ray"


class StorageLayout(enum.StrEnum):
    """Where a database's episode rows live: in the DuckDB file itself, or in Parquet files
    of a data directory that the database's views read (one file per shard and table)."""

    single = "single"
    parquet = "parquet"


class ExportFormat(enum.StrEnum):
    """What stored episodes are exported as: Parquet tables, JSON Lines or the paper's log."""

    parquet = "parquet"
    jsonl = "jsonl"
    paper = "paper"


def one_of(choices: type[enum.StrEnum]) -> str:
    """The values of a choice as a message lists them: `parquet, jsonl or paper`."""
    values = [str(c) for c in choices]
    return ", ".join(values[:-1]) + " or " + values[-1] if len(values) > 1 else "".join(values)


_Choice = TypeVar("_Choice", bound=enum.StrEnum)


def choose(choices: type[_Choice], value: _Choice | str, what: str) -> _Choice:
    """The choice of a name, as callers outside the command line give it; an unknown name
    is a `StorageError` listing the choices: `unknown layout 'x' (single or parquet)`."""
    try:
        return choices(value)
    except ValueError:
        raise StorageError(f"unknown {what} '{value}' ({one_of(choices)})") from None
