"""The committed JSON Schemas are current, and every valid spec document conforms to them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

from rpllearn.schema import COMBINED, render_schemas
from rpllearn.spec.models import DOCUMENT_KINDS

REPO = Path(__file__).resolve().parents[1]
SCHEMAS = REPO / "schemas"
VALID = [REPO / "specs" / "agilo", REPO / "tests" / "data" / "spin_skill"]
SPEC_FILES = sorted(p for d in VALID for p in d.glob("*.yaml"))
HINT = "the schemas are stale: run `rpllearn schema` and commit the result"


def _documents() -> list[tuple[str, dict[str, Any]]]:
    out = []
    for path in SPEC_FILES:
        for i, doc in enumerate(yaml.safe_load_all(path.read_text(encoding="utf-8"))):
            out.append((f"{path.relative_to(REPO)}#{i}", doc))
    return out


DOCUMENTS = _documents()


@pytest.fixture(scope="module")
def combined() -> jsonschema.protocols.Validator:
    schema = json.loads((SCHEMAS / COMBINED).read_text(encoding="utf-8"))
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def test_committed_schemas_are_current() -> None:
    rendered = render_schemas()
    on_disk = {p.name: p.read_text(encoding="utf-8") for p in SCHEMAS.glob("*.json")}
    assert sorted(on_disk) == sorted(rendered), HINT
    for name, text in rendered.items():
        assert on_disk[name] == text, f"{name}: {HINT}"


def test_one_schema_per_kind() -> None:
    assert set(render_schemas()) == {f"{k}.schema.json" for k in DOCUMENT_KINDS} | {COMBINED}


def test_rendering_is_deterministic() -> None:
    assert render_schemas() == render_schemas()


@pytest.mark.parametrize(("where", "doc"), DOCUMENTS, ids=[w for w, _ in DOCUMENTS])
def test_valid_documents_conform(
    combined: jsonschema.protocols.Validator, where: str, doc: dict[str, Any]
) -> None:
    errors = [e.message for e in combined.iter_errors(doc)]
    assert errors == [], where


@pytest.mark.parametrize("kind", sorted(DOCUMENT_KINDS))
def test_each_kind_schema_checks(kind: str) -> None:
    schema = json.loads((SCHEMAS / f"{kind}.schema.json").read_text(encoding="utf-8"))
    jsonschema.validators.validator_for(schema).check_schema(schema)


def test_schema_rejects_unknown_keys(combined: jsonschema.protocols.Validator) -> None:
    _, doc = next(d for d in DOCUMENTS if d[1]["kind"] == "Robot")
    assert combined.is_valid(doc)
    assert not combined.is_valid({**doc, "wheelbase": "0.3 m"})


@pytest.mark.parametrize(
    "path", sorted((REPO / "specs" / "agilo").glob("*.yaml")), ids=lambda p: p.name
)
def test_agilo_files_name_the_schema(path: Path) -> None:
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert first == "# yaml-language-server: $schema=../../schemas/rpllearn.schema.json"
    assert (path.parent / "../../schemas/rpllearn.schema.json").resolve().is_file()
