"""The spec hash: a project's contents and its files' paths relative to the project root.

The hash identifies the specs episodes were collected with, so it must not depend on the
working directory or on how the paths were written; each file is hashed as its relative
name and bytes, length-prefixed, so that no two projects give the same sequence of bytes.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

__all__ = ["file_record", "project_root", "relative_to"]


def project_root(paths: Sequence[Path]) -> str:
    """The absolute directory the project's files are named relative to in its hash."""
    dirs = [
        os.path.abspath(p) if p.is_dir() else os.path.dirname(os.path.abspath(p)) for p in paths
    ]
    try:
        return os.path.commonpath(dirs)
    except ValueError:  # paths on different drives
        return ""


def relative_to(path: Path, root: str) -> str:
    """`path` relative to the project root, in POSIX form (absolute on another drive)."""
    absolute = os.path.abspath(path)
    try:
        return Path(os.path.relpath(absolute, root)).as_posix() if root else absolute
    except ValueError:  # another drive than the root's
        return Path(absolute).as_posix()


def file_record(name: str, data: bytes) -> bytes:
    """What the hash reads of a file: its name and bytes, each length-prefixed (so that no
    two projects give the same sequence of bytes)."""
    encoded = name.encode("utf-8", "surrogateescape")
    return b"".join(len(part).to_bytes(8, "little") + part for part in (encoded, data))
