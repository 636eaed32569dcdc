"""`rpllearn compile`: --check both ways, atomic writes, and spec errors as exit code 2."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler import codegen
from rpllearn.compiler.codegen import write_package
from rpllearn.errors import CompileError

runner = CliRunner()


def _compile(repo_compile: Any, *args: str) -> Any:
    with repo_compile.cwd():
        return runner.invoke(app, ["compile", *args])


@pytest.mark.parametrize("project", ["agilo", "spin_skill"])
def test_check_both_ways(project: str, repo_compile: Any, tmp_path: Path) -> None:
    spec = repo_compile.projects[project]
    out = tmp_path / "plan"
    result = _compile(repo_compile, spec, "-o", str(out))
    assert result.exit_code == 0, result.output
    assert (out / "schema.sql").is_file() and (out / "state.py").is_file()
    result = _compile(repo_compile, spec, "-o", str(out), "--check")
    assert result.exit_code == 0, result.output
    assert "up to date" in result.output
    # an edited file is stale, and is named
    state = out / "state.py"
    state.write_text(state.read_text(encoding="utf-8") + "# edited\n", encoding="utf-8")
    result = _compile(repo_compile, spec, "-o", str(out), "--check")
    assert result.exit_code == 1
    assert f"stale: {out / 'state.py'}" in result.output
    assert "features.py" not in result.output
    # a deleted file, and a file that the specs do not give
    (out / "features.py").unlink()
    (out / "leftover.py").write_text("", encoding="utf-8")
    result = _compile(repo_compile, spec, "-o", str(out), "--check")
    assert result.exit_code == 1
    assert "features.py" in result.output and "leftover.py" in result.output
    # compiling again repairs it; --check writes nothing
    assert _compile(repo_compile, spec, "-o", str(out)).exit_code == 0
    assert _compile(repo_compile, spec, "-o", str(out), "--check").exit_code == 0
    assert not (out / "leftover.py").exists()


def test_check_of_a_missing_directory(repo_compile: Any, tmp_path: Path) -> None:
    out = tmp_path / "never_written"
    result = _compile(repo_compile, "specs/agilo", "-o", str(out), "--check")
    assert result.exit_code == 1
    assert "stale:" in result.output
    assert not out.exists()


def test_output_in_the_way_is_an_error_not_a_traceback(repo_compile: Any, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("", encoding="utf-8")
    result = _compile(repo_compile, "tests/data/spin_skill", "-o", str(blocker / "plan"))
    assert result.exit_code == 2
    assert "cannot write the plan package" in result.output
    result = _compile(repo_compile, "tests/data/spin_skill", "-o", str(blocker), "--check")
    assert result.exit_code == 1


def test_check_after_a_spec_change(repo_compile: Any, tmp_path: Path) -> None:
    spec = tmp_path / "spin"
    shutil.copytree(repo_compile.root / "tests/data/spin_skill", spec)
    out = tmp_path / "plan"
    assert runner.invoke(app, ["compile", str(spec), "-o", str(out)]).exit_code == 0
    model = spec / "model.yaml"
    model.write_text(model.read_text().replace("unit: ms}", "unit: s}"), encoding="utf-8")
    result = runner.invoke(app, ["compile", str(spec), "-o", str(out), "--check"])
    assert result.exit_code == 1
    assert "features.py" in result.output and "__init__.py" in result.output


def test_write_is_atomic(
    repo_compile: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "plan"
    compiled = repo_compile.run("agilo", out)
    write_package(compiled.files, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    changed = {name: text + "# changed\n" for name, text in compiled.files.items()}
    real = Path.write_text
    calls = {"n": 0}

    def failing_write(self: Path, data: str, *args: Any, **kwargs: Any) -> int:
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(28, "No space left on device")
        return real(self, data, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", failing_write)
    with pytest.raises(CompileError, match="No space left on device"):
        write_package(changed, out)
    monkeypatch.undo()
    assert calls["n"] == 3
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan"]  # no temporary dir left


def test_failed_swap_restores_the_old_package(
    repo_compile: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "plan"
    compiled = repo_compile.run("spin_skill", out)
    write_package(compiled.files, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = os.replace

    def failing_replace(src: Any, dst: Any) -> None:
        if Path(src).name.startswith(".plan.") and ".old." not in Path(src).name:
            raise OSError(18, "Invalid cross-device link")
        real(src, dst)

    monkeypatch.setattr(codegen.os, "replace", failing_replace)
    with pytest.raises(CompileError):
        write_package({n: "x" for n in compiled.files}, out)
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan"]


def test_write_replaces_stale_files(repo_compile: Any, tmp_path: Path) -> None:
    out = tmp_path / "plan"
    out.mkdir()
    (out / "old_module.py").write_text("", encoding="utf-8")
    compiled = repo_compile.run("spin_skill", out)
    write_package(compiled.files, out)
    assert sorted(p.name for p in out.iterdir()) == sorted(compiled.files)
    assert oct(out.stat().st_mode & 0o777) == oct(0o755)


@pytest.mark.slow
def test_invalid_spec_exits_2_with_a_located_error(repo_compile: Any, tmp_path: Path) -> None:
    spec = tmp_path / "bad"
    shutil.copytree(repo_compile.root / "tests/data/spin_skill", spec)
    model = spec / "model.yaml"
    text = model.read_text(encoding="utf-8")
    model.write_text(text.replace('"t - t_start", unit: ms', '"t - t_start", unit: cm'), "utf-8")
    out = tmp_path / "plan"
    proc = subprocess.run(
        [sys.executable, "-m", "rpllearn.cli", "compile", str(spec), "-o", str(out)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert "bad/model.yaml:20:" in proc.stderr
    assert "error[E044]" in proc.stderr
    assert not out.exists()
