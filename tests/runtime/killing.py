"""Killing a collection that runs in a subprocess, as the kill-and-resume tests do."""

from __future__ import annotations

import os
import signal
import subprocess

import pytest


def kill_once_stored(proc: subprocess.Popen[str], at_least: int = 100) -> int:
    """Read the "stored N" lines a collection prints after every shard and SIGKILL it once
    N >= `at_least`; returns the last N. Fails the test when the collection finished first
    (or was not killed): it ran too fast for the test."""
    assert proc.stdout is not None
    seen, finished = 0, False
    try:
        for line in proc.stdout:
            if line.startswith("finished"):
                finished = True
                break
            if not line.startswith("stored"):
                continue  # anything else the process prints
            seen = int(line.split()[1])
            if seen >= at_least:
                os.kill(proc.pid, signal.SIGKILL)
                break
    finally:
        proc.wait(timeout=60)
        err = proc.stderr.read() if proc.stderr else ""
        proc.stdout.close()
        if proc.stderr:
            proc.stderr.close()
    if finished or proc.returncode != -signal.SIGKILL:
        pytest.fail(
            f"the collection was not killed mid-run (finished={finished}, returncode="
            f"{proc.returncode}, last stored {seen}); it ran too fast for the test: {err}"
        )
    return seen
