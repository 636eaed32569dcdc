"""Fixtures of the database tests: a command line run as a user types it in a terminal."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

RPLLEARN = Path(sys.executable).with_name("rpllearn")  # the installed command

Typed = Callable[[Path, str, str], subprocess.CompletedProcess[str]]


def _typed(cwd: Path, line: str, answer: str = "") -> subprocess.CompletedProcess[str]:
    argv = shlex.split(line)
    assert argv[0] == "rpllearn", line
    master, slave = os.openpty()
    try:
        proc = subprocess.Popen(
            [str(RPLLEARN), *argv[1:]],
            cwd=cwd,
            stdin=slave,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "COLUMNS": "300"},
        )
        os.close(slave)
        os.write(master, answer.encode())  # the terminal holds it until the prompt reads it
        out, err = proc.communicate(timeout=120)
    finally:
        os.close(master)
    return subprocess.CompletedProcess(argv, proc.returncode, out, err)


@pytest.fixture
def typed() -> Typed:
    """Run a command line (`rpllearn ...`, shell-quoted) in directory `cwd` with stdin a
    terminal that answers `answer` to a prompt; its exit code, stdout and stderr."""
    return _typed
