"""Killing a collection that runs in a subprocess, as the kill-and-resume tests do."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rpllearn.runtime.ray_executor import CHAOS_ENV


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


RAY_DRIVER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import ray
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.runtime.executor import collect

    spec, db, cpus, layout = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    compiled = ensure_compiled([spec])

    def progress(report):
        print(f"stored {report.stored + report.skipped}", flush=True)

    collect(compiled, db, "nav_experience", "medium_curves_fast", shard_size=10,
            executor="ray", progress=progress, layout=layout or None)
    print("finished", flush=True)
    """
)


def start_ray_driver(
    spec: Path, db: Path, work: Path, cpus: int, layout: str = ""
) -> subprocess.Popen[str]:
    """A driver process that collects the spec's medium_curves_fast with Ray in shards of 10
    (on its own local cluster of `cpus`, without the test's worker-killing chaos), printing
    "stored N" after every shard."""
    env = {k: v for k, v in os.environ.items() if k != CHAOS_ENV}
    return subprocess.Popen(
        [sys.executable, "-c", RAY_DRIVER, str(spec), str(db), str(cpus), layout],
        cwd=work,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
