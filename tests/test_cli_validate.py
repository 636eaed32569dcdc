"""`rpllearn validate`: exit codes, the three output formats, and a fast start-up."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app

REPO = Path(__file__).resolve().parents[1]
INVALID = "tests/data/specs/invalid"
TWO_ERRORS = f"{INVALID}/E005_alias"  # an anchor and an alias in one file


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)


def _run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.output


@pytest.mark.parametrize(
    ("path", "documents"), [("specs/agilo", 14), ("tests/data/spin_skill", 11)]
)
def test_valid_project_exits_0(path: str, documents: int) -> None:
    code, out = _run("validate", path)
    assert code == 0
    assert out == f"{documents} documents, 0 errors\n"


def test_invalid_project_exits_2_with_summary() -> None:
    code, out = _run("validate", TWO_ERRORS)
    assert code == 2
    assert out.splitlines()[-1] == "0 documents, 2 errors"
    assert re.search(
        r"^tests/data/specs/invalid/E005_alias/state\.yaml:12:13: error\[E005\]", out, re.M
    )


def test_single_error_summary_is_singular() -> None:
    code, out = _run("validate", f"{INVALID}/E006_duplicate_key")
    assert code == 2
    assert out.splitlines()[-1] == "0 documents, 1 error"


def test_summary_counts_the_documents_that_loaded() -> None:
    # The error is found by the checks across documents: all 12 documents loaded.
    code, out = _run("validate", f"{INVALID}/E108_incompatible_units")
    assert code == 2
    assert out.splitlines()[-1] == "12 documents, 1 error"
    code, out = _run("validate", f"{INVALID}/E108_incompatible_units", "-f", "json")
    assert json.loads(out)["documents"] == 12


def test_summary_counts_the_documents_of_the_files_that_parse(tmp_path: Path) -> None:
    for path in (REPO / "specs" / "agilo").glob("*.yaml"):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    (tmp_path / "broken.yaml").write_text("kind: [\n", encoding="utf-8")
    code, out = _run("validate", str(tmp_path))
    assert code == 2
    assert "broken.yaml:2:1: error[E004]" in out
    assert out.splitlines()[-1] == "14 documents, 1 error"


@pytest.mark.parametrize("command", [["compile"], ["learn"], ["collect", "-e", "nav_experience"]])
def test_other_commands_count_the_documents_as_validate_does(
    tmp_path: Path, command: list[str]
) -> None:
    for path in (REPO / "specs" / "agilo").glob("*.yaml"):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    (tmp_path / "broken.yaml").write_text("kind: [\n", encoding="utf-8")
    _, validated = _run("validate", str(tmp_path))
    result = CliRunner().invoke(app, [command[0], str(tmp_path), *command[1:]])
    assert result.exit_code == 2
    assert result.output.splitlines()[-1] == validated.splitlines()[-1] == "14 documents, 1 error"


def test_json_format() -> None:
    code, out = _run("validate", TWO_ERRORS, "--format", "json")
    assert code == 2
    data = json.loads(out)
    assert data["documents"] == 0
    assert [e["code"] for e in data["errors"]] == ["E005", "E005"]
    first = data["errors"][0]
    assert first == {
        "code": "E005",
        "severity": "error",
        "message": "YAML anchor 'field_x' is not allowed; write the value out",
        "file": "tests/data/specs/invalid/E005_alias/state.yaml",
        "line": 12,
        "col": 13,
    }


def test_json_format_of_a_valid_project() -> None:
    code, out = _run("validate", "specs/agilo", "-f", "json")
    assert code == 0
    assert json.loads(out) == {"documents": 14, "errors": []}


def test_github_format() -> None:
    code, out = _run("validate", TWO_ERRORS, "--format", "github")
    assert code == 2
    lines = out.splitlines()
    assert lines[0] == (
        "::error file=tests/data/specs/invalid/E005_alias/state.yaml,line=12,col=13,"
        "title=E005::YAML anchor 'field_x' is not allowed; write the value out"
    )
    assert all(line.startswith("::error file=") for line in lines[:-1])
    assert lines[-1] == "0 documents, 2 errors"


def test_github_format_escapes_newlines_and_percent() -> None:
    from rpllearn.diagnostics import Diagnostic, SourcePos

    d = Diagnostic("E012", "50% of\nthis", SourcePos("a.yaml", 1, 2))
    assert d.render_github() == "::error file=a.yaml,line=1,col=2,title=E012::50%25 of%0Athis"


def test_unknown_format_is_a_usage_error() -> None:
    code, out = _run("validate", "specs/agilo", "--format", "xml")
    assert code == 2
    assert "xml" in out


def test_missing_path_is_a_clear_error() -> None:
    code, out = _run("validate", "specs/no_such_project")
    assert code == 2
    where = "specs/no_such_project:1:1: error[E001]: "
    assert where + "no such file or directory: give spec project directories or YAML files" in out
    assert "Traceback" not in out


def test_no_traceback_without_debug(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"kind: Robot\nname: \xff\n")
    code, out = _run("validate", str(bad))
    assert code == 2
    assert "Traceback" not in out
    assert "error[E002]" in out


def test_internal_error_exits_3_and_debug_shows_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    import rpllearn.spec.check as check

    def boom(paths: object) -> None:
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(check, "load_project", boom)
    code, out = _run("validate", "specs/agilo")
    assert code == 3
    assert "internal error: RuntimeError: simulated bug (rerun with --debug)" in out
    assert "Traceback" not in out
    result = CliRunner().invoke(app, ["--debug", "validate", "specs/agilo"])
    assert result.exit_code == 3
    assert "Traceback" in result.output


def test_help_lists_the_commands() -> None:
    code, out = _run("--help")
    assert code == 0
    for command in ("validate", "schema", "compile"):
        assert re.search(rf"^\W*{command}\b", out, re.M), command


def test_validate_help_shows_the_example() -> None:
    code, out = _run("validate", "--help")
    assert code == 0
    assert "rpllearn validate specs/agilo --format github" in out


@pytest.mark.slow
def test_validate_imports_no_heavy_dependencies() -> None:
    script = (
        "import sys\n"
        "from typer.testing import CliRunner\n"
        "from rpllearn.cli import app\n"
        "r = CliRunner().invoke(app, ['validate', 'specs/agilo'])\n"
        "assert r.exit_code == 0, r.output\n"
        "heavy = sorted(m for m in ('torch', 'duckdb', 'ray', 'matplotlib', 'pyarrow')"
        " if m in sys.modules)\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "", f"imported at validate: {out.stdout.strip()}"
