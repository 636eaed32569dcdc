"""JSON Schema of every document kind, for editors and CI.

The combined schema (`rpllearn.schema.json`) accepts a document of any kind. It picks the
kind's schema by `kind` (an `if`/`then` per kind, not a `oneOf`), so a validator reports
the real problem of a document, such as an unknown key, and not that the document matches
none of the other kinds.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rpllearn.fileio import write_atomic
from rpllearn.spec.models import DOCUMENT_KINDS

__all__ = ["render_schemas", "write_schemas"]

COMBINED = "rpllearn.schema.json"


def render_schemas() -> dict[str, str]:
    """File name -> JSON text: one schema per kind plus one that accepts any kind."""
    out: dict[str, str] = {}
    by_kind: list[dict[str, Any]] = []
    defs: dict[str, Any] = {}
    for kind, model in DOCUMENT_KINDS.items():
        schema = model.model_json_schema(by_alias=True)
        schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        schema["$id"] = f"{kind}.schema.json"
        out[f"{kind}.schema.json"] = json.dumps(schema, indent=2, sort_keys=True) + "\n"
        sub = dict(schema)
        for name, d in sub.pop("$defs", {}).items():
            defs[name] = d
        sub.pop("$schema", None)
        sub.pop("$id", None)
        defs[kind] = sub
        by_kind.append(
            {
                "if": {"properties": {"kind": {"const": kind}}, "required": ["kind"]},
                "then": {"$ref": f"#/$defs/{kind}"},
            }
        )
    combined = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": COMBINED,
        "title": "rpllearn spec document",
        "description": "One document of a spec project; its `kind` selects its schema.",
        "type": "object",
        "required": ["kind", "name"],
        "properties": {"kind": {"enum": list(DOCUMENT_KINDS)}},
        "allOf": by_kind,
        "$defs": defs,
    }
    out[COMBINED] = json.dumps(combined, indent=2, sort_keys=True) + "\n"
    return out


def write_schemas(out_dir: Path, *, check: bool = False) -> list[str]:
    """Write the schemas (or, with `check`, list the stale ones without writing)."""
    stale: list[str] = []
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, text in render_schemas().items():
        path = out_dir / name
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current != text:
            stale.append(name)
            if not check:
                write_atomic(path, text)
    return stale
