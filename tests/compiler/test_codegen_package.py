"""The generated code as a whole: laid out by `ruff format`, free of suppressions, and
implementing the protocols of `rpllearn.compiler.plan_package` under `mypy --strict`."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.codegen import write_package
from rpllearn.compiler.pipeline import Compiled
from rpllearn.learn.export import Reflection, render_routine_module
from rpllearn.learn.train import TrainConfig, train
from tests.compiler.typecheck import mypy_strict

# A comment that switches a checker or the formatter off for a line or a file.
SUPPRESSION = re.compile(r"#\s*(noqa|ruff\s*:|fmt\s*:|type\s*:\s*ignore|pyright\s*:|mypy\s*:)")


def _ruff(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ruff", *args], cwd=cwd, capture_output=True, text=True
    )


def _python_files(packages: dict[str, Compiled]) -> dict[str, str]:
    return {
        f"{project}/{name}": text
        for project, compiled in packages.items()
        for name, text in compiled.files.items()
        if name.endswith(".py")
    }


@pytest.fixture(scope="module")
def written(packages: dict[str, Compiled], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every package under its project name, plus two learned routine modules."""
    root = tmp_path_factory.mktemp("generated")
    for name, compiled in packages.items():
        write_package(compiled.files, root / name)
    for name, text in _routines().items():
        (root / name).write_text(text, encoding="utf-8")
    return root


def _routines() -> dict[str, str]:
    rng = np.random.default_rng(3)
    x = rng.normal(size=(40, 3))
    net = train(x, np.tanh(x[:, :2]), TrainConfig(hidden_units=(7, 5), cycles=3))
    reflection = Reflection(
        negate_inputs=(1,),
        negate_outputs=(0,),
        condition="bearing < 0 deg",
        numpy="x_bearing < 0.0",
        reads=(("bearing", 1, 0.017453292519943295),),
    )
    args = {"input_names": ["dist", "bearing", "v"], "output_names": ["cv", "cw"]}
    return {
        "routine_plain.py": render_routine_module(net, routine_name="plain", header="# h", **args),
        "routine_reflected.py": render_routine_module(
            net, routine_name="reflected", header="# h", reflection=reflection, **args
        ),
    }


def test_generated_code_is_ruff_formatted(written: Path) -> None:
    proc = _ruff("format", "--check", "--isolated", "--no-cache", ".", cwd=written)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_generated_code_passes_the_project_rules_at_its_line_length(written: Path) -> None:
    rules = ["--select", "E,W,F,I,UP,B,SIM,RUF", "--line-length", "100"]
    proc = _ruff("check", "--isolated", "--no-cache", *rules, ".", cwd=written)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_generated_code_passes_ruff_defaults(written: Path) -> None:
    proc = _ruff("check", "--isolated", "--no-cache", ".", cwd=written)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_generated_code_has_no_suppressions(packages: dict[str, Compiled]) -> None:
    files = {**_python_files(packages), **_routines()}
    found = [
        f"{name}:{i}: {line}"
        for name, text in files.items()
        for i, line in enumerate(text.splitlines(), 1)
        if SUPPRESSION.search(line)
    ]
    assert not found


def test_only_the_digest_line_exceeds_the_formatters_line_length(
    packages: dict[str, Compiled],
) -> None:
    for name, text in _python_files(packages).items():
        lines = text.splitlines()
        long = [i for i, line in enumerate(lines, 1) if len(line) > 88]
        assert long in ([], [1]), name
        assert len(lines[0]) <= 100, name


@pytest.mark.slow
def test_generated_modules_implement_their_protocols(
    packages: dict[str, Compiled], written: Path, tmp_path: Path
) -> None:
    lines = ["from rpllearn.compiler import plan_package as pp", ""]
    for project, compiled in packages.items():
        lines.append(f"import {project}")
        lines.append(f"_{project}: pp.PackageModule = {project}")
        for module, protocol in [
            ("state", "StateModule"),
            ("features", "FeaturesModule"),
            ("distributions", "DistributionsModule"),
            ("tasks", "TasksModule"),
            ("log", "LogModule"),
        ]:
            lines.append(f"import {project}.{module}")
            lines.append(f"_{project}_{module}: pp.{protocol} = {project}.{module}")
        for cls in compiled.ir.classes:
            module = f"experience_{cls.name}"
            lines.append(f"import {project}.{module}")
            lines.append(f"_{project}_{module}: pp.ExperienceModule = {project}.{module}")
    (tmp_path / "conformance.py").write_text("\n".join(lines) + "\n", encoding="utf-8")
    mypy_strict(tmp_path, str(tmp_path / "conformance.py"), *packages, *_routines(), path=written)
