"""`rpllearn compile` writes only when the package on disk is stale."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RPLLEARN = Path(sys.executable).parent / "rpllearn"


def _compile(cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(RPLLEARN), "compile", str(REPO / "specs" / "agilo"), "--out", "build/agilo"],
        cwd=cwd,
        capture_output=True,
        text=True,
    )


@pytest.mark.slow
def test_an_up_to_date_package_is_left_alone(tmp_path: Path) -> None:
    first = _compile(tmp_path)
    assert first.returncode == 0 and first.stdout.startswith("wrote ")
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "build" / "agilo").iterdir()}
    again = _compile(tmp_path)
    assert again.returncode == 0, again.stderr
    assert again.stdout.strip() == "build/agilo is up to date"
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    (tmp_path / "build" / "agilo" / "state.py").write_text("# edited\n", encoding="utf-8")
    assert _compile(tmp_path).stdout.startswith("wrote ")
