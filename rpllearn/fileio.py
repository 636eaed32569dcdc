"""Files written whole or not at all.

Every file rpllearn writes for a user (learned routines and artifacts, reports, plots,
exports, generated docs and schemas) goes through :func:`write_atomic`: the content goes to a
temporary file in the same directory, is flushed to disk, and replaces the target in one
`os.replace`, so a reader (or a crash) never sees half a file and a failed write leaves the
old file as it was. The file gets the permissions a plain `open(path, "w")` gives (0666 less
the umask; the temporary file alone would be private, 0600), or keeps the ones of the file it
replaces.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

__all__ = ["write_atomic"]


def _mode(path: Path) -> int:
    """The permissions of the file `path` (kept if it exists), else 0666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask: read where the system tells it (setting it to read it would
    change it for a moment, for every thread), else set and restored."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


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
            os.chmod(fh.fileno(), _mode(path))
        os.replace(tmp_name, path)
        tmp_name = None
    finally:
        if tmp_name is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp_name)
