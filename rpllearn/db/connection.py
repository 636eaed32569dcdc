"""Connections to a DuckDB file, and DuckDB's errors as errors that say what to do.

A lock held by another process, a damaged file and a connection of other settings in this
process are each reported as such; every other DuckDB error names what was being done.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rpllearn.errors import StorageError


class _NoDatabase:
    """Stands for duckdb and pyarrow in the core install, which lacks them: the commands
    import this module before they run, so the import succeeds and the first use raises
    an error that names the extra to install."""

    def __getattr__(self, name: str) -> Any:
        raise StorageError(
            "the episode database needs duckdb and pyarrow: pip install 'rpllearn[db]'"
        )


try:
    import duckdb
    import pyarrow as pa
except ImportError:
    duckdb = pa = _NoDatabase()  # type: ignore[assignment]

__all__ = ["connect", "damaged", "duckdb", "pa", "run_sql", "storage_error"]


# Extensions are never installed or loaded behind the user's back: a file of another format
# (SQLite, ...) would otherwise make DuckDB download a scanner over the network.
_CONFIG = {"autoinstall_known_extensions": False, "autoload_known_extensions": False}
_DAMAGE = ("Could not read enough bytes", "Corrupt database file", "does not match stored checksum")


def _lock_holder(message: str) -> str:
    match = re.search(r"\(PID (\d+)\)", message)
    return f"process {match.group(1)}" if match else "another process"


def connect(path: Path, read_only: bool) -> duckdb.DuckDBPyConnection:
    """A connection to the DuckDB file `path` that loads no extension by itself."""
    return duckdb.connect(str(path), read_only=read_only, config=dict(_CONFIG))


def damaged(path: Path, detail: str) -> StorageError:
    """The error for a damaged database, which rpllearn leaves as it is."""
    return StorageError(
        f"the episode database {path} is damaged ({detail}); rpllearn leaves it as it is: "
        "restore it from a backup, or move it away and collect again into a new database"
    )


def storage_error(path: Path, exc: duckdb.Error, doing: str) -> StorageError:
    """A DuckDB error as a StorageError that says what the user can do about it."""
    text = str(exc)
    if re.search(r"Could not set lock|Conflicting lock", text):
        return StorageError(
            f"the episode database {path} is locked by {_lock_holder(text)}; "
            "wait for it to finish or use another --db"
        )
    if any(d in text for d in _DAMAGE):
        return damaged(path, text.strip().splitlines()[0])
    if "different configuration" in text:
        return StorageError(
            f"the episode database {path} is already open in this process with other "
            "settings; close that connection first"
        )
    return StorageError(f"{doing} {path}: {text}")


def run_sql(
    con: duckdb.DuckDBPyConnection, path: Path, sql: str, params: Sequence[Any] = ()
) -> list[tuple[Any, ...]]:
    """Run a statement of rpllearn's own; DuckDB errors as StorageErrors."""
    try:
        return con.execute(sql, list(params)).fetchall()
    except duckdb.Error as exc:
        raise storage_error(path, exc, "cannot use the episode database") from None
