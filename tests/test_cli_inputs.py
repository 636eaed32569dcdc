"""Inputs of the command line that once were internal errors or silent mix-ups.

Counts and seeds out of range are usage errors (exit 2) before anything is written; a run is
resumed only from the specs it was made from; an output directory that cannot take the
output is an error that says what to do, and a failed command leaves nothing of its output
behind.
"""

from __future__ import annotations

import errno
import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import duckdb
import pytest
from typer.testing import CliRunner, Result

from rpllearn.cli import app
from rpllearn.cli import common as cli_common
from rpllearn.spec.models import Evaluation

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
MAX_SEED = 2**63 - 1


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _text(result: Result) -> str:
    """The output on one line, without the box typer draws around a usage error."""
    return " ".join(re.sub("[\u2500-\u257f]", " ", result.output).split())


def _invoke(*args: str) -> Result:
    result = CliRunner().invoke(app, list(args))
    assert "Traceback" not in result.output
    assert "internal error" not in result.output, result.output
    return result


# --- counts and seeds ---------------------------------------------------------------------


@pytest.mark.parametrize("command", ["evaluate", "run"])
@pytest.mark.parametrize("tasks", ["1e23", str(10**23), "0", "-3", "100001"])
def test_test_task_counts_out_of_range_are_usage_errors(
    command: str, tasks: str, work: Path
) -> None:
    result = _invoke(command, str(AGILO), "--tasks", tasks)
    assert result.exit_code == 2, result.output
    assert "Invalid value for '--tasks'" in result.output
    assert list(work.iterdir()) == []


def test_the_cli_bounds_test_tasks_as_the_specs_do(work: Path) -> None:
    bounds = {type(c).__name__: c for c in Evaluation.model_fields["tasks"].metadata}
    assert (bounds["Ge"].ge, bounds["Le"].le) == (1, 100_000)  # as --tasks min and max
    result = _invoke("evaluate", str(AGILO), "--problems", "nope", "--tasks", "100000")
    assert result.exit_code == 2
    assert "no learning problem named 'nope'" in result.output  # past the options


@pytest.mark.parametrize("seed", ["-1", str(MAX_SEED + 1), str(10**30)])
@pytest.mark.parametrize("command", ["collect", "run", "evaluate"])
def test_seeds_out_of_range_are_usage_errors_and_write_nothing(
    command: str, seed: str, work: Path
) -> None:
    extra = ["-e", "nav_experience"] if command == "collect" else []
    db = work / "e.duckdb"
    result = _invoke(command, str(AGILO), *extra, "--seed", seed, "--db", str(db))
    assert result.exit_code == 2, result.output
    assert "Invalid value for '--seed'" in result.output
    assert not db.exists()  # no run row: not even the database
    assert list(work.iterdir()) == []


def test_the_largest_seed_is_accepted(work: Path) -> None:
    result = _invoke("collect", str(AGILO), "-e", "nope", "--seed", str(MAX_SEED))
    assert result.exit_code == 2
    assert "no experience class named 'nope'" in result.output  # past the options


# --- resuming a run -------------------------------------------------------------------


def _episodes(db: Path) -> list[tuple[Any, ...]]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        return con.execute("SELECT run_id, count(*) FROM episodes GROUP BY run_id").fetchall()
    finally:
        con.close()


@pytest.mark.slow
def test_a_run_is_resumed_only_from_the_specs_it_was_made_from(work: Path) -> None:
    spec = work / "agilo"
    shutil.copytree(AGILO, spec)
    args = ["-e", "nav_experience", "-d", "medium_curves_fast"]
    first = _invoke("collect", "agilo", *args, "--db", "e.duckdb")
    assert first.exit_code == 0, first.output
    stored = _episodes(work / "e.duckdb")
    # The same specs from another directory, written another way: the same run, resumed.
    (work / "elsewhere").mkdir()
    os.chdir(work / "elsewhere")
    again = _invoke("collect", "../agilo", *args, "--db", "../e.duckdb")
    assert again.exit_code == 0, again.output
    assert "already complete, 533 episodes stored before" in again.output
    # Other specs: the run is not resumed from them.
    dist = spec / "distributions.yaml"
    dist.write_text(dist.read_text().replace("step: 0.05}}", "step: 0.1}}"))
    other = _invoke("collect", "../agilo", *args, "--db", "../e.duckdb")
    assert other.exit_code == 2, other.output
    assert "was made from other specs" in other.output
    # it says what changed of what the run follows from: its distribution, not the other
    text = _text(other)
    assert "was made from other specs (Distribution 'medium_curves_fast' changed; sha256 " in text
    assert "'medium_curves' changed" not in text
    assert (
        "rpllearn experiences delete ../agilo --db ../e.duckdb "
        "--run active:nav_experience/medium_curves_fast/seed=0" in _text(other)
    )
    assert _episodes(work / "e.duckdb") == stored


def test_a_database_without_recorded_spec_digests_still_refuses_other_specs(work: Path) -> None:
    """A database whose runs recorded no digests (an earlier version's) refuses a resume
    from other specs as before, by the hash alone; deleting the run lets it start anew."""
    spec = work / "agilo"
    shutil.copytree(AGILO, spec)
    args = ["collect", "agilo", "-e", "nav_experience", "-d", "medium_curves_fast"]
    assert _invoke(*args, "--db", "e.duckdb").exit_code == 0
    con = duckdb.connect(str(work / "e.duckdb"))
    try:
        assert con.execute("SELECT count(*) FROM run_specs").fetchone() == (1,)
        con.execute("DROP TABLE run_specs")
    finally:
        con.close()
    dist = spec / "distributions.yaml"
    dist.write_text(dist.read_text().replace("step: 0.05}}", "step: 0.1}}"))
    other = _invoke(*args, "--db", "e.duckdb")
    assert other.exit_code == 2, other.output
    text = _text(other)
    assert "was made from other specs" in text and "unchanged" not in text
    run = "active:nav_experience/medium_curves_fast/seed=0"
    deleted = _invoke("experiences", "delete", "agilo", "--db", "e.duckdb", "--run", run, "-y")
    assert deleted.exit_code == 0, deleted.output
    assert _invoke(*args, "--db", "e.duckdb").exit_code == 0  # the run made anew, recorded


# --- output directories -----------------------------------------------------------------


class _Statvfs:
    def __init__(self, free: int, flag: int = 0) -> None:
        self.f_bavail, self.f_frsize, self.f_flag = free // 4096, 4096, flag


def _export(db: Path, out: Path, fmt: str = "jsonl") -> Result:
    return _invoke("experiences", "export", str(AGILO), "--db", str(db), "-o", str(out), "-f", fmt)


@pytest.mark.slow
def test_a_full_output_directory_is_refused_before_writing(
    agilo_db: Path, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(os, "statvfs", lambda path: _Statvfs(free=8192))
    result = _export(agilo_db, work / "out")
    assert result.exit_code == 2, result.output
    assert "has no space left (8192 bytes free); free some space or choose another" in _text(result)
    assert not (work / "out").exists()


@pytest.mark.slow
def test_a_read_only_output_directory_is_refused_before_writing(
    agilo_db: Path, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real_access = os.access
    monkeypatch.setattr(
        os, "statvfs", lambda path: _Statvfs(free=1 << 30, flag=getattr(os, "ST_RDONLY", 1))
    )
    monkeypatch.setattr(
        os, "access", lambda path, mode: str(work) not in str(path) and real_access(path, mode)
    )
    result = _export(agilo_db, work / "out" / "deeper")
    assert result.exit_code == 2, result.output
    assert "is on a read-only file system; choose another --out" in _text(result)
    assert not (work / "out").exists()


@pytest.mark.slow
@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_an_output_directory_without_write_permission_is_refused(
    agilo_db: Path, work: Path
) -> None:
    locked = work / "locked"
    locked.mkdir(mode=0o500)
    try:
        result = _export(agilo_db, locked / "out")
        assert result.exit_code == 2, result.output
        assert "is not writable; choose another --out" in _text(result)
    finally:
        locked.chmod(0o700)


class _FullFile:
    """A file on a disk that fills up after `room` bytes."""

    def __init__(self, fh: Any, room: int) -> None:
        self.fh, self.room = fh, room

    def write(self, text: str) -> int:
        self.room -= len(text)
        if self.room < 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return int(self.fh.write(text))

    def __enter__(self) -> _FullFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.fh.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.fh, name)


@pytest.fixture
def disk_fills_up(work: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    real_open = Path.open

    def open_(self: Path, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        fh = real_open(self, mode, *args, **kwargs)
        return _FullFile(fh, 64 * 1024) if "w" in mode and work in self.parents else fh

    monkeypatch.setattr(Path, "open", open_)
    yield


@pytest.mark.slow
def test_an_export_that_fills_the_disk_leaves_nothing_behind(
    agilo_db: Path, work: Path, disk_fills_up: None
) -> None:
    out = work / "out"
    out.mkdir()
    (out / "mine.txt").write_text("kept")
    result = _export(agilo_db, out / "export")
    assert result.exit_code == 2, result.output
    message = _text(result)
    assert "error: No space left on device: free some space or write elsewhere (--out)" in message
    assert f"(what this command wrote to {out / 'export'} was removed)" in message
    assert sorted(p.name for p in out.rglob("*")) == ["mine.txt"]


@pytest.mark.slow
def test_an_io_error_of_duckdb_is_an_error_and_removes_the_partial_export(
    agilo_db: Path, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rpllearn.db.export

    def export(compiled: Any, store: Any, out: Path, fmt: str, **kw: Any) -> list[Path]:
        out.mkdir(parents=True)
        (out / "runs.parquet").write_bytes(b"PAR1")
        raise duckdb.IOException(
            f'IO Error: Could not write file "{out}/episodes.parquet": No space left on device'
        )

    monkeypatch.setattr(rpllearn.db.export, "export", export)
    result = _export(agilo_db, work / "out", "parquet")
    assert result.exit_code == 2, result.output
    assert "No space left on device: free some space or write elsewhere" in result.output
    assert not (work / "out").exists()


@pytest.mark.slow
def test_a_report_that_fills_the_disk_leaves_nothing_behind(
    agilo_models: Path, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real_write_text = Path.write_text

    def write_text(self: Path, data: str, *args: Any, **kwargs: Any) -> int:
        if self.name == "report.json":  # after the plots, logs and report.md
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self))
        return real_write_text(self, data, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", write_text)
    out = work / "report"
    result = _invoke(
        "evaluate", str(AGILO), "-t", "navigate_with_orientation", "--problems", "variant_1",
        "--models", str(agilo_models), "--tasks", "4", "-o", str(out),
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert f"error: {out / 'report.json'}: No space left on device: free some space" in _text(
        result
    )
    assert not out.exists()


@pytest.mark.slow
def test_the_output_directory_must_be_a_directory(agilo_db: Path, work: Path) -> None:
    (work / "file").write_text("")
    result = _export(agilo_db, work / "file")
    assert result.exit_code == 2
    assert "is not a directory; choose another --out" in _text(result)


@pytest.mark.slow
def test_a_successful_export_keeps_its_files(agilo_db: Path, work: Path) -> None:
    result = _export(agilo_db, work / "out")
    assert result.exit_code == 0, result.output
    assert (work / "out" / "experiences.jsonl").stat().st_size > 0
    assert cli_common._outputs == []  # forgotten when the command ended


# --- spec paths ---------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["validate", "compile"])
def test_a_non_utf8_spec_directory_is_an_error(command: str, work: Path) -> None:
    bad = Path(os.fsdecode(bytes(work) + b"/specs\xff"))
    try:
        shutil.copytree(AGILO, bad)
    except (OSError, UnicodeError):
        pytest.skip("the file system refuses non-UTF-8 names")
    result = _invoke(command, str(bad))
    assert result.exit_code == 2, result.output
    assert "error[E001]: the path is not valid UTF-8; rename it" in result.output
