"""The combined JSON Schema, as `check-jsonschema` reads it: the document's `kind` picks its
schema, so an error names the real problem; and the models are as strict as the schema."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from rpllearn.cli import app

REPO = Path(__file__).resolve().parents[2]
COMBINED = REPO / "schemas" / "rpllearn.schema.json"
PROJECTS = [REPO / "specs" / "agilo", REPO / "tests" / "data" / "spin_skill"]
CHECK = shutil.which("check-jsonschema", path=str(Path(sys.executable).parent))

needs_check_jsonschema = pytest.mark.skipif(
    CHECK is None, reason="check-jsonschema is in the dev extra"
)

STATE = """\
kind: StateVariables
name: state
variables:
  - name: x
    meaning: position(robot)
    dim: x
    unit: m
    observable: true
{extra}percept_vector: [x]
control_vector: [x]
"""


def _check(*files: Path) -> tuple[int, str]:
    assert CHECK is not None
    proc = subprocess.run(
        [CHECK, "--schemafile", str(COMBINED), *map(str, files)],
        capture_output=True,
        text=True,
        check=False,
    )
    return proc.returncode, proc.stdout + proc.stderr


def _split(project: Path, out: Path) -> list[Path]:
    """Each document of a project's files in a file of its own, as check-jsonschema needs."""
    files = []
    for path in sorted(project.glob("*.yaml")):
        for i, doc in enumerate(yaml.safe_load_all(path.read_text(encoding="utf-8"))):
            one = out / f"{project.name}_{path.stem}_{i}.yaml"
            one.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
            files.append(one)
    return files


@needs_check_jsonschema
@pytest.mark.parametrize("project", PROJECTS, ids=lambda p: p.name)
def test_valid_documents_pass_check_jsonschema(project: Path, tmp_path: Path) -> None:
    files = _split(project, tmp_path)
    assert len(files) > 5
    code, out = _check(*files)
    assert code == 0, out


@needs_check_jsonschema
def test_unknown_key_is_named_not_another_kind(tmp_path: Path) -> None:
    doc = tmp_path / "state.yaml"
    doc.write_text(STATE.format(extra="    colour: red\n"), encoding="utf-8")
    code, out = _check(doc)
    assert code == 1
    assert "$.variables[0]: Additional properties are not allowed ('colour' was unexpected)" in out
    assert "was expected" not in out
    assert "ControlTask" not in out


@needs_check_jsonschema
def test_unknown_kind_lists_the_kinds(tmp_path: Path) -> None:
    doc = tmp_path / "doc.yaml"
    doc.write_text("kind: StateVariable\nname: s\n", encoding="utf-8")
    code, out = _check(doc)
    assert code == 1
    assert "$.kind: 'StateVariable' is not one of ['StateVariables', " in out


@needs_check_jsonschema
def test_missing_keys_of_the_kind_are_named(tmp_path: Path) -> None:
    doc = tmp_path / "doc.yaml"
    doc.write_text("kind: LearningProblem\nname: p\n", encoding="utf-8")
    code, out = _check(doc)
    assert code == 1
    assert "'control_task' is a required property" in out
    assert "'variables' is a required property" not in out  # a StateVariables key


@needs_check_jsonschema
def test_check_jsonschema_cannot_read_multi_document_files() -> None:
    # Why the README says to split such files or use `rpllearn validate`.
    code, out = _check(REPO / "specs" / "agilo" / "tasks.yaml")
    assert code == 1
    assert "expected a single document in the stream" in out


# --- the models are as strict as the schema --------------------------------------------


@pytest.mark.parametrize(
    ("extra", "where", "message"),
    [
        ('    controllable: "true"\n', "variables.0.controllable", "a valid boolean"),
        ("    controllable: 1\n", "variables.0.controllable", "a valid boolean"),
        ('    bounds: [0, "5"]\n', "variables.0.bounds.1", "a valid number"),
        ("    bounds: [true, 5]\n", "variables.0.bounds.0", "a valid number"),
    ],
)
def test_strings_and_booleans_are_not_numbers(
    tmp_path: Path, extra: str, where: str, message: str
) -> None:
    doc = tmp_path / "state.yaml"
    doc.write_text(STATE.format(extra=extra), encoding="utf-8")
    result = CliRunner().invoke(app, ["validate", str(doc)])
    assert result.exit_code == 2, result.output
    assert "state.yaml:9:" in result.output  # the line of `extra`
    assert f"error[E012]: {where}: Input should be {message}" in result.output


def test_quoted_integer_is_refused_at_its_line(tmp_path: Path) -> None:
    agilo = REPO / "specs" / "agilo"
    for path in agilo.glob("*.yaml"):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    experience = tmp_path / "experience.yaml"
    text = experience.read_text(encoding="utf-8")
    assert "max_attempts: 3" in text
    experience.write_text(text.replace("max_attempts: 3", 'max_attempts: "3"'), encoding="utf-8")
    line = next(
        i for i, s in enumerate(experience.read_text().splitlines(), 1) if "max_attempts" in s
    )
    col = experience.read_text().splitlines()[line - 1].index('"3"') + 2  # at the 3
    result = CliRunner().invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 2
    assert (
        f"experience.yaml:{line}:{col}: error[E012]: detect.restart.max_attempts: "
        "Input should be a valid integer" in result.output
    )
    assert result.output.endswith("14 documents, 1 error\n")


@needs_check_jsonschema
def test_the_schema_refuses_the_quoted_integer_too(tmp_path: Path) -> None:
    files = _split(REPO / "specs" / "agilo", tmp_path)
    experience = next(f for f in files if "max_attempts: 3" in f.read_text())
    experience.write_text(
        experience.read_text().replace("max_attempts: 3", "max_attempts: '3'"), encoding="utf-8"
    )
    code, out = _check(experience)
    assert code == 1
    assert "$.detect.restart.max_attempts: '3' is not of type 'integer'" in out
