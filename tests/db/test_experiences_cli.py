"""`rpllearn experiences list|show|delete|export` on a real episode database."""

from __future__ import annotations

import contextlib
import shlex
import subprocess
from collections.abc import Callable
from decimal import Decimal
from pathlib import Path

import duckdb
import pyarrow.parquet as pq
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import StorageError
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect
from tests.commandline import cli

Typed = Callable[[Path, str, str], subprocess.CompletedProcess[str]]  # see conftest.py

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


def suggested(message: str, after: str) -> str:
    """The command a message suggests after `after` (to the end of its line)."""
    assert after in message, message
    return message.split(after, 1)[1].splitlines()[0].strip()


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


def test_list_shows_each_run_with_its_episode_ids_and_counts_in_80_columns(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    out = ok(cli(work, "experiences", "list", str(spec), "--db", str(db), columns=80))
    aborted = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")
    succeeded = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'succeeded'")
    failed = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'failed'")
    lines = out.splitlines()
    assert lines[0].split() == [
        "run", "ids", "episodes", "succeeded", "aborted", "failed", "informative"
    ]  # fmt: skip
    numbers = (533, succeeded, aborted, failed, succeeded)
    assert lines[1].split() == ["1", "1:0-1:532", *map(str, numbers)]
    assert lines[2].strip() == RUN
    assert all(len(line) <= 80 for line in lines)

    # the ids listed are those `show` takes
    first = ok(cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", "1:0"))
    assert first.splitlines()[0] == f"episode: 1:0 (id {2**32})"
    last = ok(cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", "1:532"))
    assert last.splitlines()[0] == f"episode: 1:532 (id {2**32 + 532})"


def test_list_shows_the_gaps_deleting_leaves(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    experiences(work, "delete", spec, db, "--status", "aborted", "--yes")
    lo = scalar(db, "SELECT min(param_index) FROM episodes")
    hi = scalar(db, "SELECT max(param_index) FROM episodes")
    n = scalar(db, "SELECT count(*) FROM episodes")
    assert isinstance(lo, int) and isinstance(hi, int) and isinstance(n, int) and n < hi - lo + 1
    line = experiences(work, "list", spec, db).splitlines()[1]
    assert line.split()[1:4] == [f"1:{lo}-1:{hi}", "(gaps)", str(n)]
    # show's error names the ranges themselves
    proc = cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", "1:999")
    assert proc.returncode == 2
    assert f"{db} holds 1:{lo}-1:" in proc.stderr and ", 1:" in proc.stderr
    assert f"-1:{hi} (run {RUN})" in proc.stderr


def test_show_prints_an_episode_with_units_and_its_first_steps(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    eid = scalar(db, "SELECT min(episode_id) FROM episodes WHERE status = 'succeeded'")
    assert isinstance(eid, int)
    index = eid - 2**32
    out = experiences(work, "show", spec, db, "--episode", f"1:{index}", "--steps", "3")
    lines = out.splitlines()
    assert lines[0] == f"episode: 1:{index} (id {eid})"
    assert f"run_id: {RUN}" in lines
    assert "status: succeeded" in lines
    assert "param_x_s: -5 m" in lines
    assert "param_theta_end: 170 deg" in lines
    assert "param_translation: 0.6 m/s" in lines  # as the spec declares it, not 0.6000000000000001
    rotation = next(line for line in lines if line.startswith("param_rotation: "))
    assert rotation.endswith(" deg/s")
    duration = next(line for line in lines if line.startswith("duration: "))
    value, unit = duration.removeprefix("duration: ").split()
    assert unit == "s" and len(value) <= 14
    header = next(line for line in lines if line.lstrip().startswith("step"))
    assert header.split() == [
        "step", "t", "[s]", "x", "[m]", "y", "[m]", "theta", "[deg]", "v_trans", "[m/s]",
        "v_rot", "[deg/s]", "c_trans", "[m/s]", "c_rot", "[deg/s]",
    ]  # fmt: skip
    steps = lines[lines.index(header) + 1 :]
    assert [s.split()[0] for s in steps] == ["0", "1", "2"]

    # the same episode by its run (number or key) and index, and by its stored id
    for how in (
        ["--run", "1", "--index", str(index)],
        ["--run", RUN, "--index", str(index)],
        ["--episode", str(eid)],
    ):
        assert experiences(work, "show", spec, db, *how, "--steps", "3") == out


def test_show_wraps_the_steps_to_the_terminal_width(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    args = ("experiences", "show", str(spec), "--db", str(db), "--episode", "1:0")
    out = ok(cli(work, *args, columns=80))
    assert all(len(line) <= 80 for line in out.splitlines())
    heads = [line.split()[0:3] for line in out.splitlines() if line.startswith("step")]
    assert heads == [["step", "t", "[s]"], ["step", "c_trans", "[m/s]"]]


def test_show_of_a_missing_episode_says_which_exist(
    work: Path, mixed: tuple[Path, Path], typed: Typed
) -> None:
    spec, db = mixed
    for given, named in (("1", "with id 1 (RUN:INDEX 0:1)"), ("1:533", "1:533")):
        proc = cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", given)
        assert proc.returncode == 2
        assert proc.stderr.strip() == (
            f"error: no episode {named}: {db} holds 1:0-1:532 (run {RUN}); e.g. --episode 1:0"
        )
    proc = cli(work, "experiences", "show", str(spec), "--db", str(db), "--episode", "one")
    assert proc.returncode == 2
    assert "neither RUN:INDEX (as 1:0) nor a stored episode id" in proc.stderr
    proc = cli(
        work, "experiences", "show", str(spec), "--db", str(db), "--run", "2", "--index", "0"
    )
    assert proc.returncode == 2
    assert f"no run '2' in {db}: it holds runs 1 ({RUN})" in proc.stderr
    assert "Traceback" not in proc.stderr
    # the command it names runs as printed
    listing = suggested(proc.stderr, f"1 ({RUN}) (").removesuffix(")")
    assert listing == f"rpllearn experiences list {spec.name} --db {db}"
    assert RUN in ok(typed(work, listing, ""))


def test_stored_parameters_are_the_declared_values(agilo_db: Path) -> None:
    """No round-off of the enumeration or of unit conversion: 0.3, not 0.30000000000000004."""
    rows = scalar(
        agilo_db,
        "SELECT list(DISTINCT param_translation ORDER BY param_translation) FROM episodes "
        "WHERE run_id = 'active:nav_experience/medium_curves/seed=0'",
    )
    assert rows == [float(Decimal("0.2") + k * Decimal("0.05")) for k in range(21)]
    rotations = scalar(
        agilo_db, "SELECT list(DISTINCT param_rotation ORDER BY param_rotation) FROM episodes"
    )
    assert rotations == [float(20 + 4 * k) for k in range(41)]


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
    out = experiences(work, "delete", spec, db, "--status", "aborted", "--yes")
    assert out.splitlines() == [f"deleted {aborted} episodes from {db}: {aborted} of run {RUN}"]
    after = counts(db)
    assert after["episodes"] == before["episodes"] - aborted
    assert after["raw_steps"] == before["raw_steps"] - aborted_steps
    assert scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'") == 0
    for t in ("abstract_nav_experience__plain", "abstract_nav_experience__reflected"):
        assert after[t] == before[t] > 0  # aborted episodes have no abstract rows

    # deleting the run removes the abstract rows too, and nothing is left behind
    out = experiences(work, "delete", spec, db, "--run", RUN, "--yes")
    assert f"deleted {before['episodes'] - aborted} episodes" in out
    assert f"deleted run {RUN} (no episodes left)" in out.splitlines()
    after = counts(db)
    assert {t: after[t] for t in TABLES[1:]} == dict.fromkeys(TABLES[1:], 0)


def test_delete_dry_run_says_what_would_go_and_deletes_nothing(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    before = counts(db)
    n = before["episodes"]
    out = experiences(work, "delete", spec, db, "--run", "1", "--dry-run")
    assert out.splitlines() == [
        f"would delete {n} episodes from {db}: {n} of run {RUN}",
        f"would delete run {RUN} (no episodes left)",
        "nothing deleted (dry run)",
    ]
    assert counts(db) == before


def test_delete_asks_first_and_refuses_without_a_terminal(
    work: Path, mixed: tuple[Path, Path], typed: Typed
) -> None:
    spec, db = mixed
    before = counts(db)
    aborted = scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")
    proc = cli(work, "experiences", "delete", str(spec), "--db", str(db), "--status", "aborted")
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        f"error: would delete {aborted} episodes from {db}: {aborted} of run {RUN}, but stdin "
        "is not a terminal to confirm it: add --yes to delete, or --dry-run to only see what "
        "would be deleted"
    )
    assert counts(db) == before

    line = f"rpllearn experiences delete {spec.name} --db {db} --status aborted"
    declined = typed(work, line, "n\n")
    assert declined.returncode == 0, declined.stderr
    assert declined.stdout.splitlines()[0] == f"would delete {aborted} episodes from {db}: " + (
        f"{aborted} of run {RUN}"
    )
    assert "delete them? [y/N]" in declined.stdout
    assert declined.stdout.splitlines()[-1].endswith("nothing deleted")
    assert counts(db) == before

    confirmed = typed(work, line, "y\n")
    assert confirmed.returncode == 0, confirmed.stderr
    assert confirmed.stdout.splitlines()[-1] == (  # after the prompt, on its line
        f"delete them? [y/N]: deleted {aborted} episodes from {db}: {aborted} of run {RUN}"
    )
    assert counts(db)["episodes"] == before["episodes"] - aborted


def test_delete_removes_the_runs_it_empties(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    out = experiences(work, "delete", spec, db, "-e", "nav_experience", "--yes")
    assert f"deleted run {RUN} (no episodes left)" in out.splitlines()
    assert counts(db)["runs"] == 0
    assert experiences(work, "list", spec, db).strip() == f"no runs in {db}"


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        (
            "--status",
            "abortd",
            "no status 'abortd' (succeeded, aborted or failed); nothing deleted",
        ),
        ("-e", "nav", "no experience class 'nav' (known: nav_experience); nothing deleted"),
        ("--run", "active:nav", "no run 'active:nav' in"),
        ("--run", "3", "no run '3' in"),
    ],
)
def test_delete_of_an_unknown_filter_value_is_an_error(
    work: Path, mixed: tuple[Path, Path], option: str, value: str, message: str
) -> None:
    spec, db = mixed
    before = counts(db)
    proc = cli(work, "experiences", "delete", str(spec), "--db", str(db), option, value, "--yes")
    assert proc.returncode == 2
    assert message in proc.stderr
    assert proc.stderr.rstrip().endswith("nothing deleted")
    assert "Traceback" not in proc.stderr
    assert counts(db) == before


def test_the_delete_a_refused_resume_suggests_runs_as_printed(
    work: Path, mixed: tuple[Path, Path], typed: Typed
) -> None:
    spec, db = mixed
    compiled = ensure_compiled([spec])
    with pytest.raises(StorageError) as refused:
        collect(compiled, db, "nav_experience", "medium_curves_fast", options=CollectOptions(7))
    line = suggested(str(refused.value), "delete it first: ")
    assert line == f"rpllearn experiences delete {spec.name} --db {db} --run {RUN}"
    done = typed(work, line, "y\n")
    assert done.returncode == 0, done.stderr
    assert f"deleted run {RUN} (no episodes left)" in done.stdout
    report = collect(
        compiled, db, "nav_experience", "medium_curves_fast", options=CollectOptions(7)
    )
    assert report.stored == 533


def test_the_collect_a_missing_database_suggests_runs_as_printed(
    work: Path, mixed: tuple[Path, Path], typed: Typed
) -> None:
    spec, _ = mixed
    proc = cli(work, "experiences", "list", str(spec), "--db", "none.duckdb")
    assert proc.returncode == 2
    line = suggested(proc.stderr, "collect experiences into it first, e.g.: ")
    assert (
        line == f"rpllearn collect {spec.name} --db none.duckdb -e nav_experience -d medium_curves"
    )
    assert "stored 861 episodes" in ok(typed(work, line, ""))
    assert "2:0-2:860" not in experiences(work, "list", spec, work / "none.duckdb")
    assert "1:0-1:860" in experiences(work, "list", spec, work / "none.duckdb")


def test_delete_without_a_filter_is_refused(work: Path, mixed: tuple[Path, Path]) -> None:
    spec, db = mixed
    before = counts(db)
    proc = cli(work, "experiences", "delete", str(spec), "--db", str(db))
    assert proc.returncode == 2
    assert "--run, --status or --experience-class" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert counts(db) == before


def test_export_says_how_many_episodes_and_refuses_a_filter_matching_none(
    work: Path, mixed: tuple[Path, Path]
) -> None:
    spec, db = mixed
    aborted = int(str(scalar(db, "SELECT count(*) FROM episodes WHERE status = 'aborted'")))
    args = ("--out", "logs", "--format", "jsonl")
    out = experiences(work, "export", spec, db, *args, "--status", "aborted")
    assert out.splitlines()[0] == f"exported {aborted} episodes (jsonl):"
    log = work / "logs" / "experiences.jsonl"
    before = log.read_bytes()
    assert before.count(b'"record": "start"') == aborted
    experiences(work, "delete", spec, db, "--status", "aborted", "--yes")
    proc = cli(
        work, "experiences", "export", str(spec), "--db", str(db), *args, "--status", "aborted"
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "no episode matches --status aborted; nothing exported" in proc.stderr
    assert log.read_bytes() == before  # the earlier export is left as it was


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

    # every field carries its unit and description, every file its table's description
    steps = pq.read_schema(work / "pq" / "raw_steps.parquet")
    assert steps.metadata[b"description"] == (
        b"the percept and control signal vectors of each recorded cycle"
    )
    x, t, step = steps.field("x"), steps.field("t"), steps.field("step")
    assert x.metadata == {b"unit": b"m", b"description": b"x"}
    assert t.metadata == {b"unit": b"s", b"description": b"time since the episode started"}
    assert step.metadata is None  # a count: no unit, no comment
    assert steps.field("v_rot").metadata[b"unit"] == b"deg/s"
    episodes = pq.read_schema(work / "pq" / "episodes.parquet")
    assert episodes.field("param_translation").metadata == {
        b"unit": b"m/s",
        b"description": b"parameter translation",
    }
    assert episodes.field("duration").metadata[b"unit"] == b"s"
    assert episodes.field("status").metadata == {b"description": b"succeeded, aborted or failed"}
    plain = pq.read_schema(work / "pq" / "abstract_nav_experience__plain.parquet")
    assert all(
        f.metadata and b"unit" in f.metadata for f in plain if f.name not in ("episode_id", "step")
    )
    assert pq.read_table(work / "pq" / "raw_steps.parquet").num_rows == expected["raw_steps"]

    # a filter of an unknown value is an error, not an empty export
    typo = cli(work, "experiences", "export", str(spec), "--db", str(db), "-o", "x", "-e", "nav")
    assert typo.returncode == 2
    assert "no experience class 'nav' (known: nav_experience); nothing exported" in typo.stderr
    assert not (work / "x").exists()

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
    experiences(work, "delete", spec, db, "--status", "aborted", "--yes")
    again_cmd = ("collect", str(spec), "-e", "nav_experience", "-d", "medium_curves_fast")
    proc = cli(work, *again_cmd, "--db", str(db))
    assert proc.returncode == 2
    assert "only partly stored" in proc.stderr
    advice = suggested(proc.stderr, "delete the whole run to collect it again: ")
    assert advice.endswith(f"--run {RUN}")
    assert "Traceback" not in proc.stderr
    # deleting the whole run, as the message says, lets the same command collect it again,
    # identically
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        kept = con.execute("SELECT * FROM raw_steps ORDER BY ALL").fetchall()
    words = shlex.split(advice)
    assert words[0] == "rpllearn"
    ok(cli(work, *words[1:], "--yes"))
    ok(cli(work, *again_cmd, "--db", str(db)))
    assert counts(db)["episodes"] == 533
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        again = con.execute(
            "SELECT r.* FROM raw_steps r JOIN episodes e USING (episode_id) "
            "WHERE e.status <> 'aborted' ORDER BY ALL"
        ).fetchall()
    assert again == kept


@pytest.mark.parametrize(
    ("fmt", "name"), [("jsonl", "experiences.jsonl"), ("paper", "experiences.log")]
)
def test_an_export_collects_again_passively_with_its_recorded_parameters(
    work: Path, mixed: tuple[Path, Path], fmt: str, name: str
) -> None:
    """Each episode's start marker holds its parameters (declared units), so that a passive
    collection of the export reads the detect parameters agilo varies from it."""
    spec, db = mixed
    experiences(work, "export", spec, db, "--out", "logs", "--format", fmt)
    log = work / "logs" / name
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        stored = con.execute(
            "SELECT param_x_s, param_theta_end, param_rotation FROM episodes ORDER BY episode_id"
        ).fetchall()
    if fmt == "jsonl":
        import json

        starts = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
        params = [r["params"] for r in starts if r["record"] == "start"]
        assert [(p["x_s"], p["theta_end"], p["rotation"]) for p in params] == stored
    again = work / "again.duckdb"
    out = ok(cli(work, "collect", str(spec), "-e", "nav_experience", "--passive", str(log),
                 "--db", str(again)))  # fmt: skip
    assert "x_s = " in out and "(recorded in the log" in out, out
    with contextlib.closing(duckdb.connect(str(again), read_only=True)) as con:
        (n,) = con.execute("SELECT count(*) FROM episodes").fetchone() or (0,)
        back = con.execute(
            "SELECT param_x_s, param_theta_end, param_rotation FROM episodes ORDER BY episode_id"
        ).fetchall()
    assert n == len(stored) and back == stored
