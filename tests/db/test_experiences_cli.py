"""`rpllearn experiences list|show|delete|export` on a real episode database."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.runtime.executor import collect

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
RUN = "active:nav_experience/medium_curves_fast/seed=0"
TABLES = (
    "schema_version",
    "runs",
    "episodes",
    "raw_steps",
    "abstract_nav_experience__plain",
    "abstract_nav_experience__reflected",
)


@pytest.fixture
def mixed(work: Path) -> tuple[Path, Path]:
    """A copy of agilo whose time-out (3 s) aborts the slow curves; collected into a DB."""
    spec = work / "agilo_3s"
    spec.mkdir()
    for f in AGILO.glob("*.yaml"):
        text = f.read_text(encoding="utf-8")
        if f.name == "experience.yaml":
            assert "t - t_start > 12 s" in text
            text = text.replace("t - t_start > 12 s", "t - t_start > 3 s")
        (spec / f.name).write_text(text, encoding="utf-8")
    db = work / "mixed.duckdb"
    report = collect(ensure_compiled([spec]), db, "nav_experience", "medium_curves_fast")
    assert report.status["aborted"] > 0 and report.status["succeeded"] > 0
    return spec, db


def cli(work: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rpllearn.cli", *args],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "COLUMNS": "200"},  # rich tables do not truncate the run key
    )


def experiences(work: Path, command: str, spec: Path, db: Path, *args: str) -> str:
    """`rpllearn experiences COMMAND SPEC --db DB ARGS`, which must succeed; its stdout."""
    return ok(cli(work, "experiences", command, str(spec), "--db", str(db), *args))


def ok(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def counts(db: Path) -> dict[str, int]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        out = {}
        for t in TABLES:
            row = con.execute(f'SELECT count(*) FROM "{t}"').fetchone()
            assert row is not None
            out[t] = int(row[0])
        return out


def scalar(db: Path, sql: str) -> object:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        row = con.execute(sql).fetchone()
        assert row is not None
        return row[0]


def test_list_shows_the_run_with_its_counts(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    out = experiences(work, "list", spec, db)
    aborted = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")
    succeeded = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'succeeded'")
    failed = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'failed'")
    line = next(line for line in out.splitlines() if RUN in line)
    cells = [c.strip() for c in line.strip("│ ").split("│")]
    counted = [str(n) for n in (533, succeeded, aborted, failed, succeeded)]
    assert cells == [RUN, "nav_experience", "active", *counted]


def test_show_prints_an_episode_and_its_first_steps(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    eid = scalar(db, "SELECT min(episode_id) FROM episodes WHERE status = 'succeeded'")
    out = experiences(work, "show", spec, db, "--episode", str(eid), "--steps", "3")
    lines = out.splitlines()
    assert f"episode_id: {eid}" in lines
    assert f"run_id: {RUN}" in lines
    assert "status: succeeded" in lines
    header = lines.index("episode_id  step  t  x  y  theta  v_trans  v_rot  c_trans  c_rot")
    steps = lines[header + 1 :]
    assert len(steps) == 3
    assert [s.split()[:2] for s in steps] == [[str(eid), str(k)] for k in range(3)]

    missing = cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", "5")
    assert missing.returncode == 2
    assert "error: no episode 5" in missing.stderr
    assert "Traceback" not in missing.stderr


def test_delete_by_status_removes_the_episodes_with_all_their_rows(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    before = counts(db)
    aborted = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")
    aborted_steps = scalar(
        db,
        "SELECT count(*) FROM raw_steps WHERE episode_id IN "
        "(SELECT episode_id FROM episodes WHERE status = 'aborted')",
    )
    assert isinstance(aborted, int) and isinstance(aborted_steps, int) and aborted_steps > 0
    out = experiences(work, "delete", spec, db, "--status", "aborted")
    assert f"deleted {aborted} episodes" in out
    after = counts(db)
    assert after["episodes"] == before["episodes"] - aborted
    assert after["raw_steps"] == before["raw_steps"] - aborted_steps
    assert scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'") == 0
    for t in ("abstract_nav_experience__plain", "abstract_nav_experience__reflected"):
        assert after[t] == before[t] > 0  # aborted episodes have no abstract rows

    # deleting the run removes the abstract rows too, and nothing is left behind
    out = experiences(work, "delete", spec, db, "--run", RUN)
    assert f"deleted {before['episodes'] - aborted} episodes" in out
    after = counts(db)
    assert {t: after[t] for t in TABLES[2:]} == dict.fromkeys(TABLES[2:], 0)


def test_delete_without_a_filter_is_refused(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    before = counts(db)
    proc = cli(work, "experiences", "delete", str(spec), "--db", str(db))
    assert proc.returncode == 2
    assert "--run, --status or --experience-class" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert counts(db) == before


def test_export_parquet_writes_one_readable_file_per_table(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    out = experiences(work, "export", spec, db, "--out", "pq", "--format", "parquet")
    files = sorted((work / "pq").glob("*.parquet"))
    assert sorted(f.stem for f in files) == sorted(TABLES)
    assert all(f"wrote {Path('pq') / f.name}" in out for f in files)
    expected = counts(db)
    with contextlib.closing(duckdb.connect()) as con:
        for t in TABLES:
            path = str(work / "pq" / f"{t}.parquet")
            row = con.execute("SELECT count(*) FROM read_parquet(?)", [path]).fetchone()
            assert row == (expected[t],), t
        # same rows, not only as many
        with contextlib.closing(duckdb.connect(str(db), read_only=True)) as src:
            want = src.execute("SELECT * FROM raw_steps ORDER BY episode_id, step").fetchall()
        got = con.execute(
            "SELECT * FROM read_parquet(?) ORDER BY episode_id, step",
            [str(work / "pq" / "raw_steps.parquet")],
        ).fetchall()
        assert got == want

    # a filtered export holds only the matching episodes' rows
    experiences(work, "export", spec, db, "--out", "only_aborted", "--status", "aborted")
    aborted = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")
    with contextlib.closing(duckdb.connect()) as con:
        path = str(work / "only_aborted" / "episodes.parquet")
        assert con.execute("SELECT count(*) FROM read_parquet(?)", [path]).fetchone() == (aborted,)
        path = str(work / "only_aborted" / "abstract_nav_experience__plain.parquet")
        assert con.execute("SELECT count(*) FROM read_parquet(?)", [path]).fetchone() == (0,)


def test_collect_after_deleting_part_of_a_run_explains_what_to_do(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    experiences(work, "delete", spec, db, "--status", "aborted")
    again_cmd = ("collect", str(spec), "-e", "nav_experience", "-d", "medium_curves_fast")
    proc = cli(work, *again_cmd, "--db", str(db))
    assert proc.returncode == 2
    assert "only partly stored" in proc.stderr
    assert f"--run '{RUN}'" in proc.stderr
    assert "Traceback" not in proc.stderr
    # deleting the whole run lets the same command collect it again, identically
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        kept = con.execute("SELECT * FROM raw_steps ORDER BY ALL").fetchall()
    experiences(work, "delete", spec, db, "--run", RUN)
    ok(cli(work, *again_cmd, "--db", str(db)))
    assert counts(db)["episodes"] == 533
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        again = con.execute(
            "SELECT r.* FROM raw_steps r JOIN episodes e USING (episode_id) "
            "WHERE e.status <> 'aborted' ORDER BY ALL"
        ).fetchall()
    assert again == kept
