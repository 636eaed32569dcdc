"""Passive mode: the critic recovers the episodes of a recorded percept/command stream."""

from __future__ import annotations

import contextlib
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import duckdb
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.runtime.executor import collect, collect_passive
from tests import commandline

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
RAW_COLS = "t, x, y, theta, v_trans, v_rot, c_trans, c_rot"
TABLES = ("abstract_nav_experience__plain", "abstract_nav_experience__reflected")


def cli(work: Path, *args: str) -> subprocess.CompletedProcess[str]:
    proc = commandline.cli(work, *args)
    assert proc.returncode == 0, proc.stderr
    return proc


# An episode's rank by parameterization: the order of the log (a passive run numbers its
# episodes 0, 1, ... in the order it reads them), whatever gaps the active run has.
RANK = "dense_rank() OVER (ORDER BY e.param_index) - 1"


def raw_by_index(db: Path, where: str = "TRUE") -> list[tuple[object, ...]]:
    """Raw steps keyed by (episode rank, step): comparable across runs and databases."""
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(
            f"SELECT {RANK} AS k, r.step, {RAW_COLS} FROM raw_steps r "
            f"JOIN episodes e USING (episode_id) WHERE {where} ORDER BY k, r.step"
        ).fetchall()


def abstract_by_index(db: Path, table: str, where: str = "TRUE") -> list[tuple[object, ...]]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(
            f'SELECT {RANK} AS k, a.* EXCLUDE (episode_id) FROM "{table}" a '
            f"JOIN episodes e USING (episode_id) WHERE {where} ORDER BY k, a.step"
        ).fetchall()


# An attempt restarted after a failure starts from a perturbed start (x_s, y_s), which the
# critic, detecting with the spec's constant start, cannot recognise in a log that does not
# record it: from such a log passive mode recovers the episodes whose first attempt
# succeeded (how many restarted depends on the noise drawn).
FIRST_ATTEMPT = "e.attempts = 1"


def assert_rows_close(
    got: list[tuple[object, ...]], want: list[tuple[object, ...]], rel: float = 1e-11
) -> None:
    """Equal rows, floats up to the 12 significant digits a written log keeps."""
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g == pytest.approx(w, rel=rel, abs=rel)


def count(db: Path, sql: str) -> object:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        row = con.execute(sql).fetchone()
        assert row is not None
        return row[0]


def test_passive_mode_recovers_the_episodes_of_an_exported_log(work: Path) -> None:
    active = work / "active.duckdb"
    compiled = ensure_compiled([AGILO])
    collect(compiled, active, "nav_experience", "medium_curves_fast")
    # the curve that leaves the field failed: its course is no episode of the critic's
    cli(
        work,
        "experiences",
        "delete",
        str(AGILO),
        "--db",
        str(active),
        "--status",
        "failed",
        "--yes",
    )
    n = count(active, "SELECT count(*) FROM episodes")
    assert n == 532
    first_attempts = count(active, "SELECT count(*) FROM episodes e WHERE " + FIRST_ATTEMPT)
    assert isinstance(first_attempts, int) and 500 < first_attempts < n  # some restarted
    spec, db_opt = str(AGILO), ["--db", str(active)]
    cli(work, "experiences", "export", spec, *db_opt, "--out", "logs", "--format", "paper")
    cli(work, "experiences", "export", spec, *db_opt, "--out", "logs", "--format", "jsonl")
    paper, jsonl = work / "logs" / "experiences.log", work / "logs" / "experiences.jsonl"
    assert paper.exists() and jsonl.exists()

    # The export's start markers hold each episode's parameters, the perturbed start of an
    # attempt restarted after a failure included: the critic recovers every episode.
    passive = work / "passive.duckdb"
    args = ["collect", spec, "-e", "nav_experience", "--passive", str(paper), "--db", str(passive)]
    first = cli(work, *args)
    assert f"stored {n} episodes" in first.stdout
    assert "(recorded in the log" in first.stdout
    assert count(passive, "SELECT count(*) FROM episodes") == n
    assert count(passive, "SELECT count(*) FROM episodes WHERE status <> 'succeeded'") == 0
    assert count(passive, "SELECT count(*) FROM runs WHERE mode = 'passive'") == 1
    expected = raw_by_index(active)
    assert_rows_close(raw_by_index(passive), expected)  # every float to 12 digits
    for table in TABLES:
        rows = abstract_by_index(passive, table)
        assert len(rows) == len(expected)
        # an angle between two positions a fraction of a mm apart (the first cycles of an
        # episode) amplifies their rounding to 12 digits by 1e4 and more
        assert_rows_close(rows, abstract_by_index(active, table), rel=1e-6)
    params = f"SELECT {RANK} AS k, param_x_s, param_rotation FROM episodes e ORDER BY k"
    assert_rows_close(_rows(passive, params), _rows(active, params))

    # The same log again stores nothing new.
    second = cli(work, *args)
    assert f"already complete, {n} episodes stored before; nothing to collect" in second.stdout
    assert count(passive, "SELECT count(*) FROM episodes") == n
    assert count(passive, "SELECT count(*) FROM raw_steps") == len(expected)

    # JSON Lines gives the same episodes.
    from_jsonl = work / "jsonl.duckdb"
    report = collect_passive(compiled, from_jsonl, "nav_experience", jsonl)
    assert report.stored == n
    assert_rows_close(raw_by_index(from_jsonl), expected)

    # A log whose markers hold no parameters: the critic detects with the spec's constant
    # start, so it recovers the episodes whose first attempt succeeded, and the parameters
    # a recorded stream does not tell are unknown, not invented.
    bare = work / "logs" / "bare.jsonl"
    lines = jsonl.read_text(encoding="utf-8").splitlines()
    bare.write_text("".join(re.sub(r', "params": \{[^}]*\}', "", ln) + "\n" for ln in lines))
    from_bare = work / "bare.duckdb"
    report = collect_passive(compiled, from_bare, "nav_experience", bare)
    assert report.stored == first_attempts
    assert_rows_close(raw_by_index(from_bare), raw_by_index(active, FIRST_ATTEMPT))
    assert count(from_bare, "SELECT count(*) FROM episodes WHERE param_rotation IS NOT NULL") == 0
    assert (
        count(from_bare, "SELECT count(*) FROM episodes WHERE param_x_s = -5.0") == first_attempts
    )


def _rows(db: Path, sql: str) -> list[tuple[object, ...]]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(sql).fetchall()


def test_critic_segments_a_stream_without_markers_into_episodes(work: Path) -> None:
    active = work / "active.duckdb"
    compiled = ensure_compiled([AGILO])
    collect(compiled, active, "nav_experience", "medium_curves_fast")
    cli(work, "experiences", "export", str(AGILO), "--db", str(active), "-o", "logs", "-f", "paper")
    text = (work / "logs" / "experiences.log").read_text(encoding="utf-8")
    episodes = re.findall(r"\(start-raw-exp[^\n]*\n(.*?)\(end-raw-exp", text, re.S)
    assert len(episodes) == 533
    first, second = (e.splitlines() for e in episodes[:2])

    def t_of(line: str) -> float:
        match = re.search(r":T (\S+)", line)
        assert match is not None
        return float(match.group(1))

    def shifted(line: str, dt: float) -> str:
        return re.sub(r":T (\S+)", lambda m: f":T {float(m.group(1)) + dt!r}", line)

    # One continuous stream: episode 1, the robot idling where it ended, episode 2.
    t_end = t_of(first[-2])
    idle = [line for k in range(1, 4) for line in (shifted(first[-2], 0.1 * k), first[-1])]
    offset = t_end + 0.4
    later = [shifted(line, offset) if "Percept" in line else line for line in second]
    stream = first + idle + later
    assert not any("raw-exp" in line for line in stream)
    log = work / "stream.log"
    log.write_text("\n".join(stream) + "\n", encoding="utf-8")

    db = work / "stream.duckdb"
    report = collect_passive(compiled, db, "nav_experience", log)
    assert report.stored == 2
    got = raw_by_index(db)
    want = [r for r in raw_by_index(active) if r[0] in (0, 1)]
    assert [r[:2] for r in got] == [r[:2] for r in want]  # the same steps of each episode
    for g, w in zip(got, want, strict=True):
        assert g[2] == pytest.approx(w[2], abs=1e-9)  # t, relative to the episode's start
        assert g[3:] == pytest.approx(w[3:], rel=1e-11, abs=1e-12)
    assert count(db, "SELECT count(*) FROM episodes WHERE status = 'succeeded'") == 2
    for table in TABLES:
        assert count(db, f'SELECT count(*) FROM "{table}"') == len(want)


def test_passive_mode_finds_the_aborted_episodes_where_the_active_run_ended_them(
    work: Path,
) -> None:
    # The agilo class with a time-out of 2 s: most curves are aborted by it. Each aborted
    # episode's last recorded step is the cycle its failure held, so the critic over the
    # exported stream ends it there too, with the same status and failure.
    specs = work / "agilo"
    shutil.copytree(AGILO, specs)
    experience = specs / "experience.yaml"
    text = experience.read_text(encoding="utf-8")
    assert "when: t - t_start > 12 s" in text
    experience.write_text(text.replace("t - t_start > 12 s", "t - t_start > 2 s"), "utf-8")
    compiled = ensure_compiled([specs])
    active = work / "active.duckdb"
    collect(compiled, active, "nav_experience", "medium_curves_fast")
    by_status = (
        "SELECT status, failure, count(*) FROM episodes e WHERE "
        + FIRST_ATTEMPT
        + " GROUP BY ALL ORDER BY ALL"
    )
    statuses = dict(((s, f), c) for s, f, c in _rows(active, by_status))
    assert statuses[("aborted", "time_out")] > 100
    cli(work, "experiences", "export", str(specs), "--db", str(active), "-o", "logs", "-f", "jsonl")
    passive = work / "passive.duckdb"
    collect_passive(compiled, passive, "nav_experience", work / "logs" / "experiences.jsonl")
    assert dict(((s, f), c) for s, f, c in _rows(passive, by_status)) == statuses
    aborted = "e.status = 'aborted' AND " + FIRST_ATTEMPT
    expected = raw_by_index(active, aborted)
    assert_rows_close(raw_by_index(passive, "e.status = 'aborted'"), expected)
    # the episode's clock counts cycles as a log writes them: step k is at k / 10 s exactly,
    # and the last step of each aborted episode is the first past the 2 s
    steps = _rows(active, "SELECT step, t FROM raw_steps")
    assert all(t == k / 10 for k, t in steps)
    last = "SELECT DISTINCT max(r.t) FROM raw_steps r JOIN episodes e USING (episode_id) WHERE "
    assert _rows(active, last + aborted + " GROUP BY e.episode_id") == [(2.1,)]


def _rows(db: Path, sql: str) -> list[tuple[Any, ...]]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(sql).fetchall()
