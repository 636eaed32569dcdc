"""A collection killed with SIGKILL leaves whole shards; rerunning it completes the run.

The collection runs in a real subprocess that reports the stored count after every shard;
the test kills it once at least 100 episodes are stored, then checks the database and
resumes it, and compares the result with an uninterrupted run table by table.
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import duckdb
import pytest

from tests.episodes import dump, unmatched_abstract_rows
from tests.runtime.killing import kill_once_stored

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SHARD = 10
LANES = 10  # one lane per parameterization of a shard: about 30 ms a shard
TOTAL = 533  # medium_curves_fast

SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path

    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.runtime.collect import CollectOptions
    from rpllearn.runtime.executor import collect

    spec, db = Path(sys.argv[1]), Path(sys.argv[2])
    shard, lanes = int(sys.argv[3]), int(sys.argv[4])
    compiled = ensure_compiled([spec])

    def progress(report):
        print(f"stored {report.stored + report.skipped}", flush=True)

    report = collect(compiled, db, "nav_experience", "medium_curves_fast", shard_size=shard,
                     options=CollectOptions(lanes=lanes), progress=progress)
    print(f"finished {report.stored} {report.skipped}", flush=True)
    """
)


def start(work: Path, db: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(AGILO), str(db), str(SHARD), str(LANES)],
        cwd=work,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def run_to_end(work: Path, db: Path) -> str:
    proc = start(work, db)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return out


@pytest.mark.slow
def test_killed_collection_keeps_whole_shards_and_resumes_to_the_uninterrupted_result(
    tmp_path: Path,
) -> None:
    killed, whole = tmp_path / "killed.duckdb", tmp_path / "whole.duckdb"
    seen = kill_once_stored(start(tmp_path, killed))

    # The database opens and holds whole shards only, each episode with all its rows.
    with contextlib.closing(duckdb.connect(str(killed))) as con:
        (n,) = con.execute("SELECT count(*) FROM episodes").fetchone() or (0,)
        assert 100 <= n < TOTAL, f"kill at {seen} stored left {n} episodes"
        assert n % SHARD == 0
        indices = sorted(r[0] for r in con.execute("SELECT param_index FROM episodes").fetchall())
        shards = {i // SHARD for i in indices}
        assert len(indices) == len(shards) * SHARD  # every stored shard is complete
        partial = con.execute(
            """
            SELECT e.episode_id FROM episodes e LEFT JOIN raw_steps r USING (episode_id)
            GROUP BY e.episode_id, e.n_steps HAVING count(r.step) <> e.n_steps
            """
        ).fetchall()
        assert partial == []
        orphans = con.execute(
            "SELECT count(*) FROM raw_steps "
            "WHERE episode_id NOT IN (SELECT episode_id FROM episodes)"
        ).fetchone()
        assert orphans == (0,)
        # one abstract row per raw step of an informative episode (a failed one has none;
        # whether a stored shard holds one depends on the noise and where the kill came)
        for table in ("abstract_nav_experience__plain", "abstract_nav_experience__reflected"):
            assert unmatched_abstract_rows(con, table) == 0, table

    # Resume: the same command stores exactly the missing shards (the uninterrupted
    # reference run goes alongside, into another file).
    reference_run = start(tmp_path, whole)
    out = run_to_end(tmp_path, killed)
    assert out.splitlines()[-1] == f"finished {TOTAL - n} {n}"
    _, err = reference_run.communicate(timeout=120)
    assert reference_run.returncode == 0, err
    resumed, reference = dump(killed), dump(whole)
    assert set(resumed) == set(reference)
    for table, rows in reference.items():
        assert resumed[table] == rows, f"table {table} differs from the uninterrupted run"
    assert len(resumed["episodes"]) == TOTAL
    # and a third run of the same command adds nothing
    out = run_to_end(tmp_path, killed)
    assert out.splitlines()[-1] == f"finished 0 {TOTAL}"


def _kill_after(proc: subprocess.Popen[str], delay: float) -> bool:
    """SIGKILL `proc` after `delay` seconds unless it finishes first; whether it finished."""
    try:
        proc.communicate(timeout=delay)
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=60)
        return False
    assert proc.returncode == 0, proc.stderr
    return True


@pytest.mark.slow
def test_random_kills_during_collection_and_resume_leave_the_uninterrupted_result(
    tmp_path: Path,
) -> None:
    """Stress: trials of SIGKILLs at random moments (mid-shard, mid-commit, during a resume),
    each trial resumed to the end, then compared table by table with one uninterrupted run."""
    whole = tmp_path / "whole.duckdb"
    run_to_end(tmp_path, whole)  # compiles the plan package: later runs find it cached
    began = time.monotonic()
    run_to_end(tmp_path, tmp_path / "timed.duckdb")
    took = time.monotonic() - began  # start-up and about 50 shards, as each trial's runs
    reference = dump(whole)
    rng = random.Random(14)
    kills = 0
    for trial in range(4):
        db = tmp_path / f"trial{trial}.duckdb"
        # The first kill of a trial lands in a fresh collection: a run that finished first
        # (a loaded machine runs slower or faster than the timed run) is tried again sooner.
        scale = 1.0
        while _kill_after(start(tmp_path, db), rng.uniform(0.4, 0.85) * took * scale):
            db.unlink()
            scale /= 2
            assert scale > 0.01, "no kill landed before the collection finished"
        kills += 1
        for _ in range(rng.randint(1, 3)):  # the later kills of this trial, in resumes
            if _kill_after(start(tmp_path, db), rng.uniform(0.4, 0.85) * took):
                break
            kills += 1
        run_to_end(tmp_path, db)
        resumed = dump(db)
        assert set(resumed) == set(reference)
        for table, rows in reference.items():
            assert resumed[table] == rows, f"trial {trial}: table {table} differs"
    assert kills >= 4, f"only {kills} kills landed before the runs finished"
