"""Peak memory of a collection by distribution size: ``python bench/bench_memory.py [--quick]``.

For grids of 1e4, 1e5 and 1e6 parameterizations of the AGILO navigation class (translation
x rotation, the other parameters constant), each case runs in a fresh process and reports
its peak resident set size (``ru_maxrss``):

* ``import``: the process after compiling the project (the floor every case starts from),
* ``sampling, whole distribution``: the parameterizations materialised at once, as every
  shard did before issue 15 (``DISTRIBUTIONS[name](0, size)``),
* ``sampling, per shard``: every shard's parameterizations in turn (what a collection
  computes), all of the distribution's shards,
* ``collect, first 2 shards``: ``collect`` into a fresh DuckDB file with ``max_shards=2``
  (shards of 4 096, so that every size has more than two), then ``resume, 1 more shard``:
  the same command again with ``max_shards=1``, which counts the stored shards in the
  database first; the same two with the Parquet layout (`layout="parquet"`: each shard
  written as Parquet files by the collecting process).

Collecting all 1e6 parameterizations (about 8e7 robot-steps) is not run: a shard's work
and memory do not depend on how many shards follow it, which the per-shard sampling and
the first shards show. ``--quick`` stops at 1e5. A report, never a test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

GRID = """
---
kind: Distribution
name: grid_{n}
of: nav_distribution
values:
  translation: {{systematic: {{range: [0.2, {tr_hi}], step: {tr_step}}}}}
  rotation: {{systematic: {{range: [20.0, 59.6], step: 0.4}}}}
"""
# translations x 100 rotations; the rotation varies fastest, so the first shards of every
# size hold the same curves at nearly the same speeds (an episode lasts until the robot
# has turned to 170 deg: its length follows the rotation)
GRIDS = {
    10_000: ("1.19", "0.01"),
    100_000: ("1.199", "0.001"),
    1_000_000: ("1.1999", "0.0001"),
}

CHILD = r"""
import json, resource, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.defaults import SHARD_SIZE
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect
from rpllearn.runtime.generator import parameterizations, shards

mode, n = sys.argv[2], int(sys.argv[3])
compiled = ensure_compiled([Path("agilo")])
name = f"grid_{n}"
size = compiled.ir.distribution(name).size
cls = "nav_experience"
extra = {}
if mode == "whole":
    cols = compiled.distributions().DISTRIBUTIONS[name](0, size)
    extra["values"] = sum(len(v) for v in cols.values())
elif mode == "per_shard":
    total = 0
    for sh in shards(size, SHARD_SIZE, 0):
        total += len(parameterizations(compiled, cls, name, *sh.range)["rotation"])
    extra["values"] = total
elif mode.startswith(("collect", "resume")):
    layout = "parquet" if mode.endswith("_parquet") else "single"
    report = collect(compiled, Path(f"{name}_{layout}.duckdb"), cls, name, shard_size=4096,
                     max_shards=2 if mode.startswith("collect") else 1, layout=layout)
    extra.update(stored=report.stored, skipped=report.skipped, steps=report.robot_steps)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({"size": size, "peak": peak, **extra}))
"""

CASES = [
    ("import", "import (compiled project)"),
    ("whole", "sampling, whole distribution (before)"),
    ("per_shard", "sampling, per shard (all shards)"),
    ("collect", "collect, first 2 shards"),
    ("resume", "resume, 1 more shard"),
    ("collect_parquet", "collect, first 2 shards, Parquet layout"),
    ("resume_parquet", "resume, 1 more shard, Parquet layout"),
]


def _child(work: Path, mode: str, n: int) -> dict[str, int]:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(ROOT), mode, str(n)],
        cwd=work,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"{mode} {n} failed:\n{proc.stderr}")
    result: dict[str, int] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1e4 and 1e5 only")
    args = ap.parse_args()
    sizes = [n for n in GRIDS if not (args.quick and n > 100_000)]
    work = Path(tempfile.mkdtemp(prefix="rpllearn-bench-memory-"))
    try:
        specs = work / "agilo"
        shutil.copytree(ROOT / "specs" / "agilo", specs)
        with (specs / "distributions.yaml").open("a", encoding="utf-8") as fh:
            for n, (tr_hi, tr_step) in GRIDS.items():
                fh.write(GRID.format(n=n, tr_hi=tr_hi, tr_step=tr_step))
        _child(work, "import", sizes[0])  # compile once, outside the measurements
        peaks: dict[str, list[str]] = {}
        for mode, _ in CASES:
            for n in sizes:
                r = _child(work, mode, n)
                assert r["size"] == n, r
                note = f" ({r['steps'] / 1e6:.2f}e6 steps)" if "steps" in r else ""
                peaks.setdefault(mode, []).append(f"{r['peak'] / 2**20:,.0f} MiB{note}")
        own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
        print(f"peak RSS of a fresh process (this driver: {own:,.0f} MiB), {os.cpu_count()} CPUs")
        width = max(len(label) for _, label in CASES)
        print(f"{'case':<{width}}  " + "  ".join(f"{n:>22,}" for n in sizes))
        for mode, label in CASES:
            print(f"{label:<{width}}  " + "  ".join(f"{p:>22}" for p in peaks[mode]))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
