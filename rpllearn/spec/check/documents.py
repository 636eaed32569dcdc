"""Each document against its pydantic model: pydantic's errors as located diagnostics.

A document's kind picks its model (:data:`rpllearn.spec.models.DOCUMENT_KINDS`); what the
model rejects is translated into a diagnostic at the offending key or value: an unknown key
with did-you-mean (E010), a missing key (E011), a value of the wrong form (E012), and a value
outside a closed set (a ``Literal`` of the models) with the choices and the closest one.

A value outside a closed set that no other check reads (the learning element's system,
activation and learning function, E061) does not stop the cross-document checks: the
document is checked with the field's default there, so the user sees every other error
with it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, get_args

from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from rpllearn.diagnostics import Diagnostic
from rpllearn.spec import models as m
from rpllearn.spec.context import did_you_mean
from rpllearn.spec.loader import RawDocument
from rpllearn.spec.project import Checked, PathT

__all__ = ["CLOSED_SETS", "ClosedSet", "Validated", "validate_document"]

_IDENT_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"


@dataclass(frozen=True)
class ClosedSet:
    """A field whose values are a closed set, with the code and noun its errors use."""

    code: str
    noun: str


#: The closed sets that no check reads: a value outside them is reported with this code and
#: noun, and the document is checked on (with the field's default).
CLOSED_SETS: Final[Mapping[tuple[type[BaseModel], PathT], ClosedSet]] = MappingProxyType(
    {
        (m.LearningElement, ("system",)): ClosedSet("E061", "learning system"),
        (m.LearningElement, ("activation",)): ClosedSet("E061", "activation"),
        (m.LearningElement, ("learning_function", "name")): ClosedSet("E061", "learning function"),
    }
)


@dataclass(frozen=True)
class Validated:
    """A document validated against its model: the model (None if it has to be fixed
    before the cross-document checks can run) and the diagnostics."""

    doc: Checked[Any] | None
    diags: list[Diagnostic]


def validate_document(raw: RawDocument) -> Validated:
    """Validate one raw document with the model of its kind."""
    kind = raw.data.get("kind")
    model = m.DOCUMENT_KINDS.get(str(kind))
    if model is None:
        hint = did_you_mean(str(kind), m.DOCUMENT_KINDS)
        kinds = ", ".join(m.DOCUMENT_KINDS)
        msg = f"unknown kind '{kind}'{hint} (kinds: {kinds})"
        return Validated(None, [raw.diag("E008", msg, ("kind",), length=len(str(kind)))])
    try:
        return Validated(Checked(raw, model.model_validate(raw.data)), [])
    except ValidationError as exc:
        errors = exc.errors()
    recovered = _recover(raw, model, errors)
    if recovered is not None:
        return recovered
    return Validated(None, _diagnostics(raw, errors))


def _recover(raw: RawDocument, model: type[BaseModel], errors: Sequence[Any]) -> Validated | None:
    """If every error is a string outside a closed set no check reads, the document with
    the defaults there and those errors; else None."""
    data: Any = raw.data
    diags: list[Diagnostic] = []
    for err in errors:
        path = tuple(err["loc"])
        info = _field_at(model, path)
        diag = _literal_diag(raw, model, path, err)
        if (model, path) not in CLOSED_SETS or diag is None or info is None:
            return None
        if info.is_required():
            return None
        diags.append(diag)
        data = _replaced(data, path, info.get_default())
    try:
        return Validated(Checked(raw, model.model_validate(data)), diags)
    except ValidationError:  # pragma: no cover - only the replaced values were wrong
        return None


def _replaced(data: Any, path: PathT, value: Any) -> Any:
    """A copy of `data` with the value at `path` replaced (the raw data stay as loaded)."""
    out = copy.copy(data)
    if len(path) == 1:
        out[path[0]] = value
    else:
        out[path[0]] = _replaced(data[path[0]], path[1:], value)
    return out


def _literal_diag(raw: RawDocument, model: Any, path: PathT, err: Any) -> Diagnostic | None:
    """A string outside a closed set, with the choices and the closest of them; None for
    any other error (or a closed set not found in the models)."""
    value = err["input"]
    info = _field_at(model, path)
    if err["type"] != "literal_error" or not isinstance(value, str) or info is None:
        return None
    choices = _choices(info)
    if not choices:
        return None
    hint = did_you_mean(value, choices)
    listed = ", ".join(choices)
    closed = CLOSED_SETS.get((model, path))
    if closed is not None:
        msg = f"unknown {closed.noun} '{value}'{hint} (one of: {listed})"
        return raw.diag(closed.code, msg, path)
    where = ".".join(str(p) for p in path)
    return raw.diag("E012", f"{where}: unknown value '{value}'{hint} (one of: {listed})", path)


def _diagnostics(raw: RawDocument, errors: Sequence[Any]) -> list[Diagnostic]:
    """Pydantic's errors of one document, as diagnostics at their keys and values.

    An error inside a union (`int | list[int]`) comes once per branch, its loc naming the
    branch. If a branch got past the value's shape (its errors lie deeper), only those are
    reported; otherwise one error naming the forms the value could take.
    """
    groups: dict[tuple[PathT, bool], list[tuple[Any, PathT, str | None]]] = {}
    for err in errors:
        path, branch, depth = _data_path(raw.data, err["loc"])
        key = (path[:depth], True) if branch is not None else (path, False)
        groups.setdefault(key, []).append((err, path, branch))
    diags: list[Diagnostic] = []
    for (where_path, in_union), items in groups.items():
        if in_union:
            deep = [it for it in items if len(it[1]) > len(where_path)]
            if deep:
                items = deep
            elif len(items) > 1:
                where = ".".join(str(p) for p in where_path)
                forms = " or ".join(dict.fromkeys(str(b) for _, _, b in items))
                msg = f"{where}: expected {forms}, got {items[0][0]['input']!r}"
                diags.append(raw.diag("E012", msg, where_path))
                continue
        diags.extend(_pydantic_diag(raw, err, path) for err, path, _ in items)
    return diags


def _data_path(data: Any, loc: Sequence[Any]) -> tuple[PathT, str | None, int]:
    """The path into the YAML data of a pydantic `loc`, the union branch it names, and
    how deep into the path the branch was taken."""
    path: list[str | int] = []
    branch: str | None = None
    depth = 0
    node: Any = data
    beyond = False  # past the data: a missing or unknown key
    for part in loc:
        if beyond:
            path.append(part)
        elif (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        ):
            node = node[part]
            path.append(part)
        elif isinstance(node, dict) and isinstance(part, str) and part.isidentifier():
            path.append(part)
            beyond = True
        elif isinstance(part, str) and branch is None:
            branch, depth = part, len(path)  # `int`, `list[int]`, `function-after[...]`
        elif isinstance(part, str):
            pass  # a nested union's branch
        else:
            path.append(part)
            beyond = True
    return tuple(path), branch, depth


def _pydantic_diag(raw: RawDocument, err: Any, loc: PathT) -> Diagnostic:
    """One pydantic error as a diagnostic: E010 unknown key, E011 missing key, else E012."""
    where = ".".join(str(p) for p in loc)
    if err["type"] == "extra_forbidden":
        key = str(loc[-1]) if loc else ""
        hint = did_you_mean(key, _allowed_keys(raw, loc[:-1]))
        return raw.diag("E010", f"unknown key '{key}'{hint}", loc, key=True, length=len(key))
    if err["type"] == "missing":
        return raw.diag("E011", f"missing required key '{loc[-1]}'", loc[:-1], key=True)
    literal = _literal_diag(raw, m.DOCUMENT_KINDS.get(raw.kind), loc, err)
    if literal is not None:
        return literal
    msg = str(err["msg"]).removeprefix("Value error, ")
    ctx = err.get("ctx") or {}
    if err["type"] == "string_pattern_mismatch" and ctx.get("pattern") == _IDENT_PATTERN:
        msg = (
            f"{err['input']!r} is not a valid name: use letters, digits and '_', "
            "starting with a letter"
        )
    value = err.get("input")
    if err["type"] == "string_type" and type(value) in (int, float):
        msg = (
            f"expected text, got the number {value!r}: a quantity is written with its unit "
            f"(e.g. '{value} s' or '{value} m'); quote it for the text '{value}'"
        )
    return raw.diag("E012", f"{where}: {msg}" if where else msg, loc, key=False)


def _allowed_keys(raw: RawDocument, parent: PathT) -> list[str]:
    """Field names of the model at `parent`, for did-you-mean on unknown keys."""
    model: Any = m.DOCUMENT_KINDS.get(raw.kind)
    for part in parent:
        if model is None or isinstance(part, int):
            continue
        info = model.model_fields.get(part)
        model = _model_of(info.annotation) if info is not None else None
    if model is None or not hasattr(model, "model_fields"):
        return []
    return [f.alias or n for n, f in model.model_fields.items()]


def _field_at(model: Any, path: PathT) -> FieldInfo | None:
    """The field of `model` at a path of field names and list indices, if there is one."""
    info: FieldInfo | None = None
    for part in path:
        if isinstance(part, int):
            continue
        if model is None or not hasattr(model, "model_fields"):
            return None
        info = model.model_fields.get(part)
        if info is None:
            return None
        model = _model_of(info.annotation)
    return info


def _choices(info: FieldInfo) -> list[str]:
    """The values of a field's `Literal` (also inside an optional one)."""
    out: list[str] = []
    for arg in get_args(info.annotation) or ():
        if isinstance(arg, str):
            out.append(arg)
        else:
            out.extend(str(a) for a in get_args(arg) if isinstance(a, str))
    return out


def _model_of(annotation: Any) -> Any:
    """The pydantic model an annotation holds (`list[Feature]` -> Feature), if any."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _model_of(arg)
        if found is not None:
            return found
    return None
