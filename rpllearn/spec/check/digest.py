"""The spec hash: a project's contents and its files' paths relative to the project root.

The hash identifies the specs episodes were collected with, so it must not depend on the
working directory or on how the paths were written; each file is hashed as its relative
name and bytes, length-prefixed, so that no two projects give the same sequence of bytes.

The hash says only whether two projects differ. `SpecDigests` says where: the sha256 of
every file by its relative name, and of every document by file and `Kind 'name'` (over its
content, so that a comment or a layout change changes the file but no document);
`describe_changes` names what was added, removed and changed between two of them. Every
document has a second digest, of its *meaning*: the document without its free-text
descriptions (its own and those of the items of its lists, a feature's or a variable's),
which no experience and no model follows from. A document of a kind in `RUN_PART_LEFT_OUT`
has a third, of its *run part*: its meaning without the fields a run's raw steps do not
follow from (an experience class's abstractions, its feature language, ...).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

__all__ = [
    "RUN_PART_LEFT_OUT",
    "SpecDigests",
    "describe_changes",
    "differing_documents",
    "document_digest",
    "document_key",
    "file_record",
    "project_root",
    "relative_to",
    "spec_digests",
    "stored_digests",
]


#: By kind, the fields a run's raw steps do not follow from: an experience class's raw steps
#: follow from its parameters, detect and collect methods, not from its abstractions (views
#: compute them when they are read), its feature language (the raw steps read no feature),
#: its default distribution (a run names its own), its learning tasks or its description.
RUN_PART_LEFT_OUT: Mapping[str, frozenset[str]] = {
    "ExperienceClass": frozenset(
        {"description", "learning_tasks", "feature_language", "distribution", "abstractions"}
    ),
}


def project_root(paths: Sequence[Path]) -> str:
    """The absolute directory the project's files are named relative to in its hash."""
    dirs = [
        os.path.abspath(p) if p.is_dir() else os.path.dirname(os.path.abspath(p)) for p in paths
    ]
    try:
        return os.path.commonpath(dirs)
    except ValueError:  # paths on different drives
        return ""


def relative_to(path: Path, root: str) -> str:
    """`path` relative to the project root, in POSIX form (absolute on another drive)."""
    absolute = os.path.abspath(path)
    try:
        return Path(os.path.relpath(absolute, root)).as_posix() if root else absolute
    except ValueError:  # another drive than the root's
        return Path(absolute).as_posix()


def file_record(name: str, data: bytes) -> bytes:
    """What the hash reads of a file: its name and bytes, each length-prefixed (so that no
    two projects give the same sequence of bytes)."""
    encoded = name.encode("utf-8", "surrogateescape")
    return b"".join(len(part).to_bytes(8, "little") + part for part in (encoded, data))


def _canonical(value: Any) -> Any:
    """`value` as JSON that is the same for the same content: a mapping's keys are written as
    JSON themselves (so `1` and `'1'` stay apart) and sorted; anything that is not JSON (it
    never is in a loaded document) by its type and text."""
    if isinstance(value, Mapping):
        return {
            json.dumps(_canonical(k), sort_keys=True, ensure_ascii=False): _canonical(v)
            for k, v in value.items()
        }
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return {"__type__": type(value).__name__, "__text__": str(value)}


def document_digest(data: Mapping[str, Any]) -> str:
    """The sha256 of a document's content: its data, not how it is written (comments,
    layout, quoting and the order of mapping keys do not count)."""
    text = json.dumps(_canonical(data), sort_keys=True, ensure_ascii=False, allow_nan=True)
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def document_key(kind: str, name: str) -> str:
    """How a document is named in `SpecDigests` and in messages: `Kind 'name'`."""
    return f"{kind} '{name}'"


@dataclass(frozen=True)
class SpecDigests:
    """The sha256 of each file of a project and of each document in it.

    `files` maps a file's name relative to the project root (POSIX) to the sha256 of its
    bytes (the logs distributions are taken from included); `documents` maps each spec
    file's name, in project order, to its documents, `Kind 'name'` to `document_digest` (a
    second document of the same kind and name in one file is `Kind 'name' #2`). `root`
    (the absolute project root) and `paths` (the paths the project was loaded from, as
    shown to the user) are where the project is now; `parts` maps the documents of the kinds
    of `RUN_PART_LEFT_OUT`, by the same keys, to the digest of their run part, and `meanings`
    every document to the digest of its meaning (both empty in digests stored before there
    were parts). Only `files`, `documents`, `parts` and `meanings` are stored with what is
    made from it.
    """

    files: Mapping[str, str]
    documents: Mapping[str, Mapping[str, str]]
    root: str = ""
    paths: tuple[str, ...] = field(default=())
    parts: Mapping[str, str] = field(default_factory=dict)
    meanings: Mapping[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, dict[str, Any]]:
        """The stored form: `{"files": {...}, "documents": {...}, "parts": {...},
        "meanings": {...}}`."""
        out: dict[str, dict[str, Any]] = {
            "files": dict(self.files),
            "documents": {f: dict(docs) for f, docs in self.documents.items()},
        }
        if self.parts:
            out["parts"] = dict(self.parts)
        if self.meanings:
            out["meanings"] = dict(self.meanings)
        return out

    @classmethod
    def from_json(cls, value: object) -> SpecDigests | None:
        """The digests stored by `to_json`; None if `value` is not of that form."""
        if not isinstance(value, dict):
            return None
        files, documents = value.get("files"), value.get("documents")
        if not isinstance(files, dict) or not _str_map(files) or not isinstance(documents, dict):
            return None
        if not all(isinstance(f, str) and _str_map(d) for f, d in documents.items()):
            return None
        parts, meanings = value.get("parts", {}), value.get("meanings", {})
        if not _str_map(parts) or not _str_map(meanings):
            return None
        return cls(
            {str(k): str(v) for k, v in files.items()},
            {str(f): {str(k): str(v) for k, v in d.items()} for f, d in documents.items()},
            parts={str(k): str(v) for k, v in parts.items()},
            meanings={str(k): str(v) for k, v in meanings.items()},
        )


def _str_map(value: object) -> bool:
    return isinstance(value, dict) and all(
        isinstance(k, str) and isinstance(v, str) for k, v in value.items()
    )


def spec_digests(
    root: str,
    paths: Sequence[str],
    files: Iterable[tuple[str, bytes]],
    logs: Iterable[tuple[str, bytes]],
    documents: Iterable[tuple[str, str, str, Mapping[str, Any]]],
) -> SpecDigests:
    """The digests of a project from its spec files' and logs' `(relative name, bytes)` and
    its documents' `(relative file name, kind, name, data)`, all in project order."""
    spec = [(name, data) for name, data in files]
    file_sha = {name: hashlib.sha256(data).hexdigest() for name, data in (*spec, *logs)}
    docs: dict[str, dict[str, str]] = {name: {} for name, _ in spec}
    parts: dict[str, str] = {}
    meanings: dict[str, str] = {}
    for file, kind, name, data in documents:
        in_file = docs.setdefault(file, {})
        key = base = document_key(kind, name)
        n = 1
        while key in in_file:
            n += 1
            key = f"{base} #{n}"
        in_file[key] = document_digest(data)
        meaning = _meaning(data)
        meanings[key] = document_digest(meaning)
        if kind in RUN_PART_LEFT_OUT:
            left_out = RUN_PART_LEFT_OUT[kind]
            parts[key] = document_digest({k: v for k, v in meaning.items() if k not in left_out})
    return SpecDigests(file_sha, docs, root, tuple(paths), parts, meanings)


def _meaning(data: Mapping[str, Any]) -> dict[str, Any]:
    """A document without its free text: its `description`, and those of the mappings in its
    lists (a model's fields; a model has no other field of that name)."""

    def bare(value: Any) -> Any:
        if isinstance(value, list):
            return [
                {k: v for k, v in item.items() if k != "description"}
                if isinstance(item, Mapping)
                else item
                for item in value
            ]
        return value

    return {k: bare(v) for k, v in data.items() if k != "description"}


def _kind_and_name(key: str) -> tuple[str, str]:
    # `Kind 'name'` or `Kind 'name' #2` (see `spec_digests`).
    kind, _, rest = key.partition(" ")
    return kind, rest[1 : rest.rindex("'")] if rest.count("'") >= 2 else rest


def differing_documents(
    old: SpecDigests,
    new: SpecDigests,
    counts: Callable[[str, str], bool],
    by: Literal["run", "meaning"] | None = None,
) -> list[str]:
    """What changed from `old` to `new` among the documents `counts(kind, name)` is true
    of (wherever they stand), as `Kind 'name' changed` (`added`, `removed`) in the new
    project's order, then `log <name> changed` for every log that changed; empty when what
    counts is the same. Comments, layout and moving a document to another file do not
    count. `by="meaning"` compares documents by their meaning (descriptions do not count),
    `by="run"` by their run part where they have one and by their meaning elsewhere; each
    document by all of it when `old` was stored before there were parts."""

    def whole(d: SpecDigests) -> dict[str, str]:
        return {key: sha for docs in d.documents.values() for key, sha in docs.items()}

    before, after = whole(old), whole(new)
    choices = [(old.parts, new.parts)] if by == "run" else []
    choices.append((old.meanings, new.meanings))
    for key in set(before) & set(after) if by is not None else ():
        for was, now in choices:
            if key in was and key in now:
                before[key], after[key] = was[key], now[key]
                break
    out = []
    for key in [*after, *(key for key in before if key not in after)]:
        if before.get(key) == after.get(key) or not counts(*_kind_and_name(key)):
            continue
        what = "added" if key not in before else "removed" if key not in after else "changed"
        out.append(f"{key} {what}")
    logs = [
        n for n in {**old.files, **new.files} if n not in old.documents and n not in new.documents
    ]
    out += [f"log {n} changed" for n in logs if old.files.get(n) != new.files.get(n)]
    return out


def stored_digests(stored: str | None) -> SpecDigests | None:
    """The digests a run recorded, as the episode database stores them (the JSON text of
    `SpecDigests.to_json`); None when it recorded none."""
    try:
        return SpecDigests.from_json(json.loads(stored)) if stored is not None else None
    except json.JSONDecodeError:
        return None


def _names(items: Sequence[str], most: int = 5) -> str:
    more = f" and {len(items) - most} more" if len(items) > most else ""
    return ", ".join(items[:most]) + more


def describe_changes(old: SpecDigests, new: SpecDigests) -> list[str]:
    """What differs from `old` in `new`, one item per file, in the new project's order, then
    the removed files and the files that are unchanged; empty if nothing differs.

    A file is shown by its path from the working directory when `new` knows its root (as
    `specs/agilo/learning.yaml`), else by its name in the project. An item is e.g.
    `specs/agilo/learning.yaml: LearningElement 'nav_net' changed`,
    `specs/agilo/extra.yaml added (Distribution 'more')`, `... removed (...)`, or
    `specs/agilo/tasks.yaml changed in comments or layout only (no document changed)`.
    """

    def shown(name: str) -> str:
        if not new.root or os.path.isabs(name):
            return name
        target = Path(new.root, name)
        try:
            return Path(os.path.relpath(target)).as_posix()
        except ValueError:  # another drive than the working directory's
            return target.as_posix()

    items: list[str] = []
    unchanged: list[str] = []
    for name, sha in new.files.items():
        new_docs = list(new.documents.get(name, {}))
        if name not in old.files:
            listed = f" ({_names(new_docs)})" if new_docs else ""
            items.append(f"{shown(name)} added{listed}")
            continue
        if old.files[name] == sha:
            unchanged.append(shown(name))
            continue
        before = old.documents.get(name, {})
        after = new.documents.get(name, {})
        parts = [f"{key} changed" for key in after if key in before and before[key] != after[key]]
        parts += [f"{key} added" for key in after if key not in before]
        parts += [f"{key} removed" for key in before if key not in after]
        if parts:
            items.append(f"{shown(name)}: {', '.join(parts)}")
        elif before or after:
            items.append(f"{shown(name)} changed in comments or layout only (no document changed)")
        else:
            items.append(f"{shown(name)} changed")
    for name in old.files:
        if name not in new.files:
            old_docs = list(old.documents.get(name, {}))
            listed = f" ({_names(old_docs)})" if old_docs else ""
            items.append(f"{shown(name)} removed{listed}")
    if items and unchanged:
        items.append(f"{_names(unchanged)} unchanged")
    return items
