"""Files written whole or not at all.

Every file rpllearn writes for a user (learned routines and artifacts, reports, plots,
exports, generated docs and schemas) goes through :func:`write_atomic`: the content goes to a
temporary file in the same directory, is flushed to disk, and replaces the target in one
`os.replace`, so a reader (or a crash) never sees half a file and a failed write leaves the
old file as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

__all__ = ["write_atomic"]


def write_atomic(path: Path, content: str | bytes | Callable[[IO[bytes]], None]) -> None:
    """Write `content` to `path` atomically; text is UTF-8.

    `content` may also be a function that writes into the binary file it is given (numpy's
    `savez`, matplotlib's `savefig`, a CSV writer over a text wrapper). Raises `OSError`
    (the temporary file removed) if the directory is missing or not writable.
    """
    path = Path(path)
    tmp_name: str | None = None
    try:
        with tempfile.NamedTemporaryFile(
            dir=path.parent, prefix=f".{path.name}.", suffix=".tmp", delete=False
        ) as fh:
            tmp_name = fh.name
            if isinstance(content, str):
                fh.write(content.encode("utf-8"))
            elif isinstance(content, bytes):
                fh.write(content)
            else:
                content(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp_name, path)
        tmp_name = None
    finally:
        if tmp_name is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp_name)
