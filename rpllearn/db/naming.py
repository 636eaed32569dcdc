"""Names in the episode database, and the commands that messages suggest.

A run is named by its collection (`run_key`), an episode by its run's ordinal and its
parameterization index (`episode_id`, shown as `RUN:INDEX` by `episode_label`).
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Sequence
from pathlib import Path

from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.shards import EPISODE_BITS
from rpllearn.defaults import DEFAULT_DB
from rpllearn.spec.loader import discover

__all__ = ["command", "episode_id", "episode_label", "run_key", "spec_args"]


def episode_id(ordinal: int, index: int) -> int:
    """The stored id of episode `index` (its parameterization index) of run `ordinal`."""
    return (ordinal << EPISODE_BITS) | index


def episode_label(eid: int) -> str:
    """The readable form `RUN:INDEX` of a stored episode id (run ordinal, index)."""
    return f"{eid >> EPISODE_BITS}:{eid & ((1 << EPISODE_BITS) - 1)}"


def run_key(experience_class: str, distribution: str, seed: int, mode: str = "active") -> str:
    """The identity of a collection run; the same command resumes the same run."""
    return f"{mode}:{experience_class}/{distribution}/seed={seed}"


def spec_args(ir: ProjectIR) -> list[str]:
    """Spec paths that load the project `ir` was compiled from again (from the working
    directory it was loaded in): its directory when that holds exactly its files, else the
    files."""
    files = list(ir.files)
    if not files:
        return []
    try:
        directory = os.path.commonpath(files) or "."  # a single file: that file
    except ValueError:  # absolute and relative paths, or paths on two drives
        return files
    if directory not in files and all((os.path.dirname(f) or ".") != directory for f in files):
        return files  # no project directory (and no walk through a large tree to find out)
    found = sorted(os.path.normpath(str(f)) for f in discover([Path(directory)]))
    if found == sorted(os.path.normpath(f) for f in files):
        return [directory]
    return files


def command(ir: ProjectIR, db: Path, words: Sequence[str], options: Sequence[str] = ()) -> str:
    """The command line `rpllearn WORDS SPECS [--db DB] OPTIONS` for the project of `ir`, as
    a message suggests it: quoted for a POSIX shell, it runs as printed."""
    parts = ["rpllearn", *words, *spec_args(ir)]
    if Path(db) != DEFAULT_DB:
        parts += ["--db", str(db)]
    return shlex.join([*parts, *options])
