"""The generated packages pass `mypy --strict` and ruff, as hand-written code must."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rpllearn.compiler.codegen import write_package
from rpllearn.compiler.pipeline import Compiled
from tests.compiler.typecheck import mypy_strict

RUFF = ["--isolated", "--select", "E,W,F,I,UP,B,SIM,RUF", "--line-length", "100"]


def _copy_all(packages: dict[str, Compiled], root: Path) -> list[str]:
    # each package under its project name, so mypy sees one top-level package per project
    for name, compiled in packages.items():
        write_package(compiled.files, root / name)
    return sorted(packages)


@pytest.mark.slow
def test_mypy_strict(packages: dict[str, Compiled], tmp_path: Path) -> None:
    names = _copy_all(packages, tmp_path)
    mypy_strict(tmp_path, *names)


def test_ruff(packages: dict[str, Compiled], tmp_path: Path) -> None:
    names = _copy_all(packages, tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "ruff", "check", *RUFF, *names],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    shutil.rmtree(tmp_path / ".ruff_cache", ignore_errors=True)
