"""Running the command line as a user does, in a subprocess, and what its errors must be."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def cli(work: Path, *args: str, columns: int = 300) -> subprocess.CompletedProcess[str]:
    """`rpllearn ARGS...` run in `work`, without a terminal, `columns` wide."""
    return subprocess.run(
        [sys.executable, "-m", "rpllearn.cli", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
        env={**os.environ, "COLUMNS": str(columns)},
    )


def clear_error(proc: subprocess.CompletedProcess[str], *fragments: str) -> str:
    """Assert that a command failed as a user's mistake should (exit 2, a located `error:`
    line and no traceback) and said each of `fragments`; returns what it said."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert "internal error" not in proc.stderr
    assert "error: " in proc.stderr
    for fragment in fragments:
        assert fragment in proc.stderr, proc.stderr
    return proc.stderr
