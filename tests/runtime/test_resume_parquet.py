"""A collection into the Parquet layout killed with SIGKILL leaves whole shards; rerunning
it completes the run to the rows of an uninterrupted single-file run, with no duplicate.

As in test_resume.py, the collection runs in a real subprocess that reports the stored
count after every shard, and the test kills it once at least 100 episodes are stored.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore, default_data_dir
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect
from tests.episodes import dump_project
from tests.runtime.killing import kill_once_stored

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SHARD = 10
TOTAL = 533  # medium_curves_fast

SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path

    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.runtime.collect import CollectOptions
    from rpllearn.runtime.executor import collect

    spec, db, shard = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
    compiled = ensure_compiled([spec])

    def progress(report):
        print(f"stored {report.stored + report.skipped}", flush=True)

    report = collect(compiled, db, "nav_experience", "medium_curves_fast", shard_size=shard,
                     options=CollectOptions(lanes=shard), progress=progress, layout="parquet")
    print(f"finished {report.stored} {report.skipped}", flush=True)
    """
)


def start(work: Path, db: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(AGILO), str(db), str(SHARD)],
        cwd=work,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_killed_parquet_collection_keeps_whole_shards_and_resumes_without_duplicates(
    compiled: Compiled, work: Path
) -> None:
    killed = work / "killed.duckdb"
    kill_once_stored(start(work, killed))

    # Only whole shards are visible, each episode with all its rows.
    with EpisodeStore(killed, compiled.ir, read_only=True) as store:
        indices = sorted(r[0] for r in store.query("SELECT param_index FROM episodes"))
        n = len(indices)
        assert 100 <= n < TOTAL and n % SHARD == 0
        assert len({i // SHARD for i in indices}) * SHARD == n
        partial = store.query(
            """
            SELECT e.episode_id FROM episodes e LEFT JOIN raw_steps r USING (episode_id)
            GROUP BY e.episode_id, e.n_steps HAVING count(r.step) <> e.n_steps
            """
        )
        assert partial == []
        orphans = store.query(
            "SELECT count(*) FROM raw_steps "
            "WHERE episode_id NOT IN (SELECT episode_id FROM episodes)"
        )
        assert orphans == [(0,)]
        named = {str(r[0]) for r in store.query("SELECT path FROM shard_files")}

    # Resume: the same command stores exactly the missing shards; the files no manifest
    # row names (a shard published but not committed, a temporary file) are gone.
    proc = start(work, killed)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert out.splitlines()[-1] == f"finished {TOTAL - n} {n}"
    (root,) = default_data_dir(killed).iterdir()
    on_disk = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()}
    with EpisodeStore(killed, compiled.ir, read_only=True) as store:
        now = {str(r[0]) for r in store.query("SELECT path FROM shard_files")}
    assert named < now and on_disk == now

    whole = work / "whole.duckdb"
    collect(
        compiled,
        whole,
        "nav_experience",
        "medium_curves_fast",
        shard_size=SHARD,
        options=CollectOptions(lanes=SHARD),
    )
    resumed, reference = dump_project(compiled, killed), dump_project(compiled, whole)
    assert resumed == reference and len(resumed["episodes"]) == TOTAL
