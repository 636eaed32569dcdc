"""End-to-end collection throughput: ``python bench/bench_collect.py [options]``.

Options: ``--quick`` (a coarser grid), ``--one-core``, ``--ray``, ``--layouts``.

Collects a dense variant of the AGILO navigation distribution (``medium_curves`` at a
tenfold finer grid, 16,441 parameterizations) and reports robot-steps per second of

* the simulator alone (``step`` + ``observe``) at the same number of lanes: the baseline,
* ``collect_shard``: simulate + monitor (generated critic), the same followed by the
  generated numpy abstraction (what a collection computed before the abstract experiences
  became views), and the same with the simulator's draws as before issue 15 (numpy's
  ``standard_normal``), for the ratios,
* storing alone: one shard's episodes and raw steps written into a fresh DuckDB file
  (open, insert, commit, close), and as Parquet files, the rates storage allows however
  fast the rest is,
* ``collect`` end to end (simulate, monitor, store, close) into the single-file layout and
  into the Parquet layout, with shards of the whole distribution, 16 384 and 4 096,
* reading one abstraction's rows from its view against the same rows stored in a table,
* with ``--ray``: the Ray executor with 1 and 2 workers (one writer), against the local one,
* with ``--layouts`` (instead of the above): the storage layouts in one run, all with the
  same shards: local into the single-file layout, local into the Parquet layout, Ray with
  2 workers into the single-file layout (the driver stores every shard) and Ray with 2
  workers writing their own shards (Parquet layout; the driver commits manifests), each
  with the driver's time per shard spent storing or committing,

with ratios against the baseline measured in the same run. The local cases run after a
warm-up collection and report the median of five runs. ``--one-core`` first restricts the
process (and so DuckDB's threads) to one CPU. A report, never a test.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rpllearn.compiler.pipeline import Compiled, ensure_compiled  # noqa: E402
from rpllearn.db.shards import write_shard  # noqa: E402
from rpllearn.db.store import EpisodeStore, run_key  # noqa: E402
from rpllearn.defaults import StorageLayout  # noqa: E402
from rpllearn.runtime.abstraction import abstract_episodes  # noqa: E402
from rpllearn.runtime.binding import pioneer_params  # noqa: E402
from rpllearn.runtime.collect import CollectOptions, EpisodeBatch, collect_shard  # noqa: E402
from rpllearn.runtime.executor import collect  # noqa: E402
from rpllearn.runtime.generator import shards  # noqa: E402
from rpllearn.sim import PioneerSim  # noqa: E402
from rpllearn.sim.noise import NormalDraws  # noqa: E402

DENSE = """
---
kind: Distribution
name: dense_curves
of: nav_distribution
values:
  rotation: {systematic: {range: [20.0, 60.0], step: 0.1}}
  translation: {systematic: {range: [0.2, 1.0], step: %s}}
"""


def _project(work: Path, translation_step: str) -> Compiled:
    specs = work / "agilo"
    shutil.copytree(ROOT / "specs" / "agilo", specs)
    with (specs / "distributions.yaml").open("a", encoding="utf-8") as fh:
        fh.write(DENSE % translation_step)
    os.chdir(work)
    return ensure_compiled([Path("agilo")])


def _sim_only(compiled: Compiled, lanes: int, cycles: int) -> float:
    sim = PioneerSim(lanes, pioneer_params(compiled.ir), np.random.default_rng(0))
    v, w = np.full(lanes, 0.6), np.full(lanes, 0.5)
    sim.step(v, w)
    t0 = time.perf_counter()
    for _ in range(cycles):
        sim.step(v, w)
        sim.observe()
    return lanes * cycles / (time.perf_counter() - t0)


REPEAT = 5


@contextlib.contextmanager
def _ziggurat_draws() -> Iterator[None]:
    """The simulator's draws as before issue 15 (numpy's ``standard_normal``), for the ratio."""
    fill, values = NormalDraws.fill, NormalDraws.values

    def scale(self: NormalDraws) -> np.ndarray:
        # Its standard deviations as an array, computed once a NormalDraws.
        if "_bench_scale" not in self.__dict__:
            self.__dict__["_bench_scale"] = np.array(self._scale)
        found: np.ndarray = self.__dict__["_bench_scale"]
        return found

    def ziggurat_fill(self: NormalDraws, rng: np.random.Generator, out: np.ndarray) -> None:
        flat = out.reshape(-1)
        rng.standard_normal(out=flat)
        np.multiply(flat, scale(self), out=flat)

    def ziggurat_values(self: NormalDraws, rng: np.random.Generator) -> list[float]:
        return (rng.standard_normal(self.count) * scale(self)).tolist()  # type: ignore[no-any-return]

    NormalDraws.fill, NormalDraws.values = ziggurat_fill, ziggurat_values  # type: ignore[method-assign]
    try:
        yield
    finally:
        NormalDraws.fill, NormalDraws.values = fill, values  # type: ignore[method-assign]


def _median(measure: Callable[[], float]) -> float:
    return statistics.median(measure() for _ in range(REPEAT))


class _DriverClock:
    """Seconds the collecting process spends in the store's per-shard writing calls."""

    NAMES = ("begin_batch", "commit_batch", "commit_files")

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0
        self._saved = {n: getattr(EpisodeStore, n) for n in self.NAMES}
        for name, method in self._saved.items():
            setattr(EpisodeStore, name, self._timed(method, name != "begin_batch"))

    def _timed(self, method: Callable[..., object], counts: bool) -> Callable[..., object]:
        def timed(*args: object, **kw: object) -> object:
            t0 = time.perf_counter()
            try:
                return method(*args, **kw)
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += counts

        return timed

    def restore(self) -> None:
        for name, method in self._saved.items():
            setattr(EpisodeStore, name, method)


def _layouts(compiled: Compiled, work: Path, size: int, rows: list[tuple[str, float]]) -> None:
    """The storage layouts and executors in one run, with the same shards."""
    import ray

    shard = (size + 3) // 4  # four shards: two for each of two workers
    per_shard: list[tuple[str, float]] = []

    def rate(name: str, executor: str, layout: StorageLayout) -> None:
        n = 0

        def once() -> float:
            nonlocal n
            n += 1
            db = work / f"case{len(per_shard)}_{executor}_{layout}_{n}.duckdb"
            report = collect(
                compiled,
                db,
                "nav_experience",
                "dense_curves",
                shard_size=shard,
                options=CollectOptions(lanes=shard),
                executor=executor,
                layout=layout,
            )
            return report.steps_per_second

        once()  # warm-up: worker processes, first connection, page faults
        clock = _DriverClock()
        try:
            rows.append((f"{name}, shards of {shard}", _median(once)))
        finally:
            clock.restore()
        per_shard.append((name, clock.seconds / max(1, clock.calls)))

    rate("local, single-file layout", "local", StorageLayout.single)
    rate("local, Parquet layout", "local", StorageLayout.parquet)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        rate("Ray 2 workers, single-file layout (driver stores)", "ray", StorageLayout.single)
        rate("Ray 2 workers writing their shards (Parquet)", "ray", StorageLayout.parquet)
    finally:
        ray.shutdown()
    # More workers than the machine has cores: what a worker costs when it has to share one.
    ray.init(num_cpus=4, include_dashboard=False, log_to_driver=False)
    try:
        rate(
            "Ray 4 workers on 2 cores writing their shards (Parquet)", "ray", StorageLayout.parquet
        )
    finally:
        ray.shutdown()
    print("driver (collecting process) time per shard in the store's writing calls:")
    for name, seconds in per_shard:
        print(f"  {name}: {seconds * 1e3:.1f} ms")
    _commit_cost(compiled, work / f"case1_local_{StorageLayout.parquet}_1.duckdb")


def _commit_cost(compiled: Compiled, db: Path) -> None:
    """The driver's commit of one shard's manifest rows with many shards already published
    (its views list every published file): synthetic shards naming the files of the first."""
    from rpllearn.db.shards import ShardFiles

    key = run_key("nav_experience", "dense_curves", 0)
    with EpisodeStore(db, compiled.ir) as store:
        first = store.query("SELECT table_name, path, rows FROM shard_files WHERE shard = 0")
        files = [(str(t), str(p), int(r)) for t, p, r in first]
        print("driver commit of one shard's manifest, with N shards published:")
        done = len(store.query("SELECT DISTINCT shard FROM shard_files"))
        for target in (10, 100, 1000, 4000):
            while done < target:
                store.commit_files(key, ShardFiles(1000 + done, files))
                done += 1
            took = []
            for _ in range(REPEAT):
                t0 = time.perf_counter()
                store.commit_files(key, ShardFiles(1000 + done, files))
                took.append(time.perf_counter() - t0)
                done += 1
            print(f"  N = {target}: {statistics.median(took) * 1e3:.1f} ms (median of {REPEAT})")


def _reads(db: Path, compiled: Compiled) -> None:
    """Reading one abstraction's rows: its view (computed from the raw steps) against the
    same rows stored in a table (what a database stored before the views), same run."""
    import duckdb

    view = "abstract_nav_experience__reflected"
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute(f"CREATE TABLE stored_copy AS SELECT * FROM {view}")
        (n,) = con.execute("SELECT count(*) FROM stored_copy").fetchone() or (0,)

        def read(name: str) -> float:
            t0 = time.perf_counter()
            con.execute(f"SELECT * FROM {name} ORDER BY episode_id, step").fetchnumpy()
            return time.perf_counter() - t0

        took = {name: _median(lambda name=name: read(name)) for name in (view, "stored_copy")}
    print(f"reading one abstraction ({n:,} rows, median of {REPEAT}):")
    print(f"  view over the raw steps: {took[view]:.3f} s")
    print(f"  the same rows stored in a table: {took['stored_copy']:.3f} s")
    print(f"  view / table: {took[view] / took['stored_copy']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a coarser grid (fewer episodes)")
    ap.add_argument("--ray", action="store_true", help="also measure the Ray executor")
    ap.add_argument(
        "--layouts", action="store_true", help="the storage layouts and Ray workers writing"
    )
    ap.add_argument("--one-core", action="store_true", help="run the process on one CPU only")
    args = ap.parse_args()
    if args.one_core:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    work = Path(tempfile.mkdtemp(prefix="rpllearn-bench-"))
    try:
        compiled = _project(work, "0.05" if args.quick else "0.02")
        size = compiled.ir.distribution("dense_curves").size
        lanes = min(size, 16384)
        rows: list[tuple[str, float]] = []
        base = _sim_only(compiled, lanes, 50)
        rows.append((f"simulator step+observe, {lanes} lanes (baseline)", base))

        # A warm-up collection first: imports, page faults and DuckDB's first connection are
        # not what this measures. Then each case is run REPEAT times; the median is reported.
        collect(compiled, work / "warmup.duckdb", "nav_experience", "medium_curves")
        if args.layouts:
            _layouts(compiled, work, size, rows)
            _print(rows, base)
            return
        sh = shards(size, size, 0)[0]

        def shard_rate(abstract: bool = False) -> float:
            t0 = time.perf_counter()
            batch = collect_shard(
                compiled, "nav_experience", "dense_curves", sh, CollectOptions(lanes=lanes)
            )
            if abstract:
                abstract_episodes(compiled, batch)
            return batch.robot_steps / (time.perf_counter() - t0)

        rows.append(("simulate + monitor", _median(shard_rate)))
        rows.append(
            (
                "simulate + monitor + numpy abstraction (a collection before the views)",
                _median(lambda: shard_rate(True)),
            )
        )
        with _ziggurat_draws():
            rows.append(("simulate + monitor, ziggurat draws", _median(shard_rate)))

        prepared = collect_shard(
            compiled, "nav_experience", "dense_curves", sh, CollectOptions(lanes=lanes)
        )
        key = run_key("nav_experience", "dense_curves", 0)

        def store_rate(batch: EpisodeBatch = prepared) -> float:
            db = work / "store_only.duckdb"
            db.unlink(missing_ok=True)
            t0 = time.perf_counter()
            with EpisodeStore(db, compiled.ir) as store:
                store.write_batch(key, store.run_ordinal(key, "-", "-", 0), batch)
            return batch.robot_steps / (time.perf_counter() - t0)

        def files_rate(batch: EpisodeBatch = prepared) -> float:
            root = work / "files_only"
            shutil.rmtree(root, ignore_errors=True)
            t0 = time.perf_counter()
            write_shard(compiled.ir, root, key, 1, 0, batch)
            return batch.robot_steps / (time.perf_counter() - t0)

        rows.append(("storing alone (one shard into a fresh DuckDB file)", _median(store_rate)))
        rows.append(("storing alone (one shard as Parquet files)", _median(files_rate)))
        del prepared

        for layout in (StorageLayout.single, StorageLayout.parquet):
            for shard_size in dict.fromkeys((size, min(size, 16384), min(size, 4096))):

                def e2e_rate(shard_size: int = shard_size, layout: StorageLayout = layout) -> float:
                    db = work / f"local_{layout}_{shard_size}.duckdb"
                    db.unlink(missing_ok=True)
                    shutil.rmtree(db.with_name(db.name + ".data"), ignore_errors=True)
                    report = collect(
                        compiled,
                        db,
                        "nav_experience",
                        "dense_curves",
                        shard_size=shard_size,
                        options=CollectOptions(lanes=min(lanes, shard_size)),
                        layout=layout,
                    )
                    return report.steps_per_second

                where = "into DuckDB" if layout is StorageLayout.single else "Parquet layout"
                rows.append((f"end to end, {where}, shards of {shard_size}", _median(e2e_rate)))
        _reads(work / f"local_{StorageLayout.single}_{size}.duckdb", compiled)

        if args.ray:
            import ray

            ray_shard = (size + 1) // 2  # two shards of ~2e5 robot-steps: one per worker
            for workers in (1, 2):
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
                try:
                    db = work / f"ray_{workers}.duckdb"
                    report = collect(
                        compiled,
                        db,
                        "nav_experience",
                        "dense_curves",
                        shard_size=ray_shard,
                        options=CollectOptions(lanes=ray_shard),
                        executor="ray",
                    )
                    rows.append(
                        (
                            f"Ray executor, {workers} worker(s), shards of {ray_shard}",
                            report.steps_per_second,
                        )
                    )
                finally:
                    ray.shutdown()

        _print(rows, base)
    finally:
        os.chdir(ROOT)
        shutil.rmtree(work, ignore_errors=True)


def _print(rows: list[tuple[str, float]], base: float) -> None:
    width = max(len(name) for name, _ in rows)
    print(f"{'case':<{width}}  {'robot-steps/s':>14}  {'x baseline':>10}")
    for name, value in rows:
        print(f"{name:<{width}}  {value:>14,.0f}  {value / base:>10.3f}")


if __name__ == "__main__":
    main()
