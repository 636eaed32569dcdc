"""`rpllearn collect` reports unknown names as errors (exit 2), never as tracebacks."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app

AGILO = Path(__file__).resolve().parent.parent / "specs" / "agilo"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-e", "nav_experience", "-d", "nope"], "no distribution named 'nope'"),
        (["-e", "nope"], "no experience class named 'nope'"),
        (["-e", "nav_experience", "--executor", "nope"], "'nope' is not one of 'local', 'ray'"),
    ],
)
def test_unknown_names_are_errors(
    args: list[str], message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(
        app, ["collect", str(AGILO), *args, "--db", "e.duckdb"], env={"COLUMNS": "300"}
    )
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    "args",
    [
        ["collect", str(AGILO), "-e", "nav_experience", "--param", "foo", "--passive", "x.log"],
        ["collect", str(AGILO), "-e", "nav_experience", "--lanes", "0"],
        ["evaluate", str(AGILO), "--problems", "variant_1", "--tasks", "0"],
    ],
)
def test_bad_options_are_usage_errors(
    args: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert "internal error" not in result.output
