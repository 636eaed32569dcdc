"""The invalid spec corpus: each case directory has the exact `rpllearn validate` text.

Set RPLLEARN_UPDATE_GOLDEN=1 to rewrite the `expected.txt` files after a deliberate change.
"""

from __future__ import annotations

import difflib
import os
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.diagnostics import CODES
from rpllearn.spec.loader import MAX_FILE_BYTES

REPO = Path(__file__).resolve().parents[2]
CORPUS = REPO / "tests" / "data" / "specs" / "invalid"
CASES = sorted(p.name for p in CORPUS.iterdir() if p.is_dir())
UPDATE = os.environ.get("RPLLEARN_UPDATE_GOLDEN") == "1"
# Produced only by files generated at test time (see test_oversize_file).
GENERATED_CODES = {"E001"}


def _validate(path: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["validate", path])
    return result.exit_code, result.output


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)


@pytest.mark.parametrize("case", CASES)
def test_case_matches_golden(case: str) -> None:
    code, out = _validate(f"tests/data/specs/invalid/{case}")
    golden = CORPUS / case / "expected.txt"
    if UPDATE:
        golden.write_text(out, encoding="utf-8")
    expected = golden.read_text(encoding="utf-8")
    if out != expected:
        diff = "".join(
            difflib.unified_diff(
                expected.splitlines(keepends=True),
                out.splitlines(keepends=True),
                f"{case}/expected.txt",
                "rpllearn validate",
            )
        )
        pytest.fail(f"output differs from the golden file (RPLLEARN_UPDATE_GOLDEN=1):\n{diff}")
    assert code == 2, out
    advertised = case.split("_", 1)[0]
    assert re.search(rf"error\[{advertised}\]", out), f"{case} does not produce {advertised}"
    assert "Traceback" not in out


def test_every_code_has_a_case() -> None:
    covered = {case.split("_", 1)[0] for case in CASES} | GENERATED_CODES
    assert set(CODES) - covered == set()
    assert covered <= set(CODES), covered - set(CODES)
    assert len(CASES) >= 40


def test_case_names_follow_the_convention() -> None:
    for case in CASES:
        assert re.fullmatch(r"E\d{3}_[a-z0-9_]+", case), case


def test_oversize_file(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_text("# padding\n" * (MAX_FILE_BYTES // 10 + 1), encoding="utf-8")
    code, out = _validate(str(big))
    assert code == 2
    size = big.stat().st_size
    assert f"big.yaml:1:1: error[E001]: file is {size} bytes, more than the limit of " in out
    assert out.endswith("0 documents, 1 error\n")


def test_unreadable_file_is_e001(tmp_path: Path) -> None:
    missing = tmp_path / "nothing_here.yaml"
    code, out = _validate(str(missing))
    assert code == 2
    assert (
        "error[E001]: no such file or directory: give spec project directories or YAML files" in out
    )
