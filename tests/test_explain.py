"""`rpllearn explain` and the generated reference: every diagnostic code has a failing
example from the invalid corpus (which really fails with that code) and a fix; every
document kind and key is in the reference with its type and description."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import BaseModel
from typer.testing import CliRunner, Result

from rpllearn.cli import app
from rpllearn.diagnostics import CODES
from rpllearn.docs import pages
from rpllearn.explain import CORPUS, EXPLANATIONS, explain, normalise_code
from rpllearn.spec import models as m
from rpllearn.spec.loader import MAX_FILE_BYTES

REPO = Path(__file__).resolve().parents[1]
WITH_CASE = [code for code, e in EXPLANATIONS.items() if e.case is not None]


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)


def _invoke(*args: str) -> Result:
    return CliRunner().invoke(app, list(args))


def test_every_code_is_explained_in_order() -> None:
    assert list(EXPLANATIONS) == list(CODES)
    for code, e in EXPLANATIONS.items():
        assert e.code == code
        assert e.title == CODES[code]
        assert e.fix.endswith("."), code


def test_only_codes_the_corpus_cannot_hold_lack_a_case() -> None:
    assert [c for c in CODES if EXPLANATIONS[c].case is None] == ["E001"]


@pytest.mark.parametrize("code", WITH_CASE)
def test_the_example_fails_with_its_code(code: str) -> None:
    e = EXPLANATIONS[code]
    assert e.case is not None and e.case.startswith(f"{code}_")
    case = REPO / CORPUS / e.case
    result = _invoke("validate", str(case.relative_to(REPO)))
    assert result.exit_code == 2, result.output
    assert e.error.startswith(f"error[{code}]: ")
    located = [line for line in result.output.splitlines() if f": error[{code}]: " in line]
    shown = [line.replace(f"{CORPUS}/{e.case}/", "") for line in located]
    assert any(line.endswith(e.error) for line in shown), (e.error, located)
    if e.file is not None:
        assert any(line.startswith(f"{CORPUS}/{e.case}/{e.file}:") for line in located)


@pytest.mark.parametrize("code", [c for c in WITH_CASE if EXPLANATIONS[c].example])
def test_the_example_is_the_lines_of_the_case(code: str) -> None:
    e = EXPLANATIONS[code]
    assert e.case is not None and e.file is not None
    text = (REPO / CORPUS / e.case / e.file).read_text(encoding="utf-8")
    assert e.example.endswith("\n")
    assert f"\n{e.example}" in f"\n{text}", f"{code}: the example is not in {e.case}/{e.file}"


def test_e001_example_is_what_an_oversize_file_gives(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (MAX_FILE_BYTES + 1))
    result = _invoke("validate", str(big))
    assert result.exit_code == 2
    shown = f"error[E001]: file is {MAX_FILE_BYTES + 1} bytes, more than the limit of"
    assert shown in result.output
    assert shown in explain("E001")
    missing = _invoke("validate", str(tmp_path / "nothing_here.yaml"))
    assert missing.exit_code == 2
    unreadable = (
        "error[E001]: no such file or directory: give spec project directories or YAML files"
    )
    assert unreadable in missing.output
    assert unreadable in explain("E001")
    assert f"```text\n{shown}" in pages()["diagnostics.md"]


def test_explain_prints_the_example_and_the_fix() -> None:
    result = _invoke("explain", "E108")
    assert result.exit_code == 0, result.output
    e = EXPLANATIONS["E108"]
    lines = result.output.splitlines()
    assert lines[0] == "E108: incompatible units"
    assert f"Example ({CORPUS}/E108_incompatible_units/tasks.yaml):" in lines
    assert "        when: x > 2 deg or abs(y) > 4 m" in lines
    assert f"    {e.error}" in lines
    assert "Fix: Compare and add only quantities of one dimension" in result.output
    assert result.output == explain("E108")


@pytest.mark.parametrize("spelling", ["E108", "e108", "108", " E108 "])
def test_explain_reads_the_code_however_written(spelling: str) -> None:
    assert normalise_code(spelling) == "E108"
    result = _invoke("explain", spelling)
    assert result.exit_code == 0
    assert result.output.startswith("E108: ")


def test_explain_of_an_unknown_code_is_an_error() -> None:
    result = CliRunner().invoke(app, ["explain", "E999"])
    assert result.exit_code == 2
    assert "no diagnostic code 'E999' (codes: E001, E002," in result.output
    assert normalise_code("nonsense") is None


def test_every_code_is_explained_on_the_commandline() -> None:
    for code in CODES:
        result = _invoke("explain", code)
        assert result.exit_code == 0, code
        assert result.output.startswith(f"{code}: {CODES[code]}\n"), code
        assert "Fix: " in result.output, code


def test_the_diagnostics_page_holds_every_code() -> None:
    text = pages()["diagnostics.md"]
    for code, e in EXPLANATIONS.items():
        assert f"## {code}: {e.title}\n" in text
        assert f"**Fix.** {e.fix}\n" in text
        if e.example:
            assert f"```yaml\n{e.example}```\n" in text
        if e.error:
            assert f"```text\n{e.error}\n```\n" in text


def _models() -> list[type[BaseModel]]:
    found: list[type[BaseModel]] = []
    for name in m.__all__:
        obj = getattr(m, name)
        if isinstance(obj, type) and issubclass(obj, BaseModel):
            found.append(obj)
    return found


def test_every_key_has_a_description() -> None:
    missing = [
        f"{model.__name__}.{name}"
        for model in _models()
        for name, info in model.model_fields.items()
        if not info.description
    ]
    assert missing == []


def test_the_reference_holds_every_kind_and_key() -> None:
    text = pages()["reference.md"]
    for kind in m.DOCUMENT_KINDS:
        assert f"### {kind}\n" in text
        assert f"| `kind` | `{kind}` | required |" in text
    for model in _models():
        assert f"### {model.__name__}\n" in text, model.__name__
        section = text.split(f"### {model.__name__}\n", 1)[1].split("\n### ", 1)[0]
        for name, info in model.model_fields.items():
            desc = " ".join((info.description or "").split())
            key = info.alias or name
            assert any(
                line.startswith(f"| `{key}` |") and line.endswith(f"| {desc} |")
                for line in section.splitlines()
            ), f"{model.__name__}.{key}"


def test_the_reference_gives_types_defaults_and_dimensions() -> None:
    text = pages()["reference.md"]
    assert "| `max_attempts` | integer | `3` |  |" in text
    assert "| `observable` | boolean | `false` |  |" in text
    assert "| `control_cycle` | quantity | `0.1 s` | time |" in text
    assert "| `time_limit` | quantity | required | time |" in text
    assert "| `handler` | one of `restart`, `abort` | required |" in text
    assert "| `bounds` | [number, number] |  |  |" in text
    assert "| `abstractions` | list of [Abstraction](#abstraction) | required |" in text
