"""Load a spec project: YAML documents with the source position of every node.

PyYAML's composer gives each node a start mark; we build plain Python data from the
nodes ourselves so that every value, and every mapping key, keeps its position. Later
stages (pydantic validation, semantic checks) report errors through these positions.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from rpllearn.diagnostics import Diagnostic, SourcePos

__all__ = [
    "MAX_FILE_BYTES",
    "NodePos",
    "RawDocument",
    "discover",
    "load_files",
]

MAX_FILE_BYTES = 1 << 20  # 1 MiB: a spec larger than this is a mistake, not a spec

PathKey = tuple[str | int, ...]


@dataclass(frozen=True, slots=True)
class NodePos:
    """Where a YAML node starts (0-based, as PyYAML marks) and how its scalar was written."""

    line: int
    col: int
    style: str | None = None
    single_line: bool = True
    key_line: int | None = None
    key_col: int | None = None


@dataclass(frozen=True)
class RawDocument:
    """One YAML document of a spec file, with positions for every path into its data."""

    file: str
    index: int
    data: dict[str, Any]
    positions: dict[PathKey, NodePos] = field(repr=False)
    lines: tuple[str, ...] = field(repr=False)

    @property
    def kind(self) -> str:
        return str(self.data.get("kind", ""))

    @property
    def name(self) -> str:
        return str(self.data.get("name", ""))

    def pos(
        self, path: Sequence[str | int] = (), *, key: bool = False, offset: int = 0
    ) -> SourcePos:
        """The position of the value (or key) at `path`; the nearest ancestor if absent.

        `offset` moves into a single-line scalar, so an error inside an expression string
        points at the offending character.
        """
        p: PathKey = tuple(path)
        while p not in self.positions and p:
            p = p[:-1]
            key = False
            offset = 0
        node = self.positions.get(p)
        if node is None:
            return SourcePos(self.file, 1, 1)
        if key and node.key_line is not None and node.key_col is not None:
            return SourcePos(self.file, node.key_line + 1, node.key_col + 1)
        col = node.col
        if offset and node.single_line:
            col += offset + (1 if node.style in ("'", '"') else 0)
        return SourcePos(self.file, node.line + 1, col + 1)

    def diag(
        self,
        code: str,
        message: str,
        path: Sequence[str | int] = (),
        *,
        key: bool = False,
        offset: int = 0,
        length: int = 1,
    ) -> Diagnostic:
        """A diagnostic located at `path` of this document."""
        pos = self.pos(path, key=key, offset=offset)
        return _diag_at(self.lines, pos, code, message, length)


def _diag_at(
    lines: Sequence[str], pos: SourcePos, code: str, message: str, length: int = 1
) -> Diagnostic:
    src = lines[pos.line - 1] if 0 < pos.line <= len(lines) else None
    return Diagnostic(code, message, pos, src, length)


def discover(paths: Iterable[Path]) -> list[Path]:
    """Every `.yaml`/`.yml` file under the given files or directories, in a stable order."""
    found: list[Path] = []
    for p in paths:
        if p.is_dir():
            for root, dirs, files in os.walk(p):
                dirs[:] = sorted(d for d in dirs if not d.startswith("."))
                found.extend(Path(root) / f for f in sorted(files) if f.endswith((".yaml", ".yml")))
        else:
            found.append(p)
    return found


def display_path(path: Path) -> str:
    """A path as the user typed it or relative to the working directory."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def load_files(files: Sequence[Path]) -> tuple[list[RawDocument], list[Diagnostic]]:
    """Load every document of the given files; collect all errors instead of stopping."""
    docs: list[RawDocument] = []
    diags: list[Diagnostic] = []
    for path in files:
        d, e = _load_file(path)
        docs.extend(d)
        diags.extend(e)
    return docs, diags


def _load_file(path: Path) -> tuple[list[RawDocument], list[Diagnostic]]:
    name = display_path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            msg = f"file is {size} bytes, more than the limit of {MAX_FILE_BYTES} bytes"
            return [], [Diagnostic("E001", msg, SourcePos(name, 1, 1))]
        raw = path.read_bytes()
    except OSError as exc:
        return [], [Diagnostic("E001", f"cannot read file: {exc.strerror}", SourcePos(name, 1, 1))]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        msg = f"byte 0x{raw[exc.start]:02x} is not valid UTF-8"
        return [], [Diagnostic("E002", msg, SourcePos(name, line, col))]
    lines = tuple(text.splitlines())
    diags = list(_tab_errors(name, lines))
    if diags:
        return [], diags
    diags = list(_event_errors(name, text, lines))
    if diags:
        return [], diags
    return _compose(name, text, lines)


def _tab_errors(name: str, lines: Sequence[str]) -> Iterator[Diagnostic]:
    for i, line in enumerate(lines):
        indent = line[: len(line) - len(line.lstrip(" \t"))]
        if "\t" in indent:
            col = indent.index("\t") + 1
            yield _diag_at(
                lines,
                SourcePos(name, i + 1, col),
                "E003",
                "tab character in indentation; YAML indents with spaces",
            )


def _mark_diag(name: str, lines: Sequence[str], exc: yaml.MarkedYAMLError) -> Diagnostic:
    mark = exc.problem_mark or exc.context_mark
    problem = exc.problem or "invalid YAML"
    context = f" {exc.context}" if exc.context else ""
    if mark is None:
        return Diagnostic("E004", f"{problem}{context}", SourcePos(name, 1, 1))
    pos = SourcePos(name, mark.line + 1, mark.column + 1)
    return _diag_at(lines, pos, "E004", f"{problem}{context}".strip())


def _event_errors(name: str, text: str, lines: Sequence[str]) -> Iterator[Diagnostic]:
    """Anchors and aliases are refused before composing: they hide where a value comes from."""
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            anchor = getattr(event, "anchor", None)
            if isinstance(event, yaml.AliasEvent) or anchor is not None:
                mark = event.start_mark
                if mark is None:  # pragma: no cover - the parser always marks events
                    continue
                what = "alias" if isinstance(event, yaml.AliasEvent) else "anchor"
                yield _diag_at(
                    lines,
                    SourcePos(name, mark.line + 1, mark.column + 1),
                    "E005",
                    f"YAML {what} '{anchor}' is not allowed; write the value out",
                    len(str(anchor)) + 1,
                )
    except yaml.MarkedYAMLError as exc:
        yield _mark_diag(name, lines, exc)
    except yaml.YAMLError as exc:  # pragma: no cover - PyYAML raises marked errors
        yield Diagnostic("E004", str(exc), SourcePos(name, 1, 1))


def _compose(
    name: str, text: str, lines: tuple[str, ...]
) -> tuple[list[RawDocument], list[Diagnostic]]:
    loader = yaml.SafeLoader(text)
    docs: list[RawDocument] = []
    diags: list[Diagnostic] = []
    try:
        index = 0
        while loader.check_node():
            node = loader.get_node()
            if node is None:
                break
            builder = _Builder(loader, name, lines)
            data = builder.build(node, ())
            diags.extend(builder.diags)
            if not isinstance(data, dict) or "kind" not in data or "name" not in data:
                pos = SourcePos(name, node.start_mark.line + 1, node.start_mark.column + 1)
                diags.append(
                    _diag_at(
                        lines,
                        pos,
                        "E007",
                        f"document {index + 1} must be a mapping with 'kind' and 'name'",
                    )
                )
            elif not builder.diags:
                docs.append(RawDocument(name, index, data, builder.positions, lines))
            index += 1
    except yaml.MarkedYAMLError as exc:
        diags.append(_mark_diag(name, lines, exc))
    finally:
        loader.dispose()
    return docs, diags


class _Builder:
    """Turns a composed node tree into dicts, lists and scalars, recording positions."""

    def __init__(self, loader: yaml.SafeLoader, name: str, lines: Sequence[str]) -> None:
        self.loader = loader
        self.name = name
        self.lines = lines
        self.positions: dict[PathKey, NodePos] = {}
        self.diags: list[Diagnostic] = []

    def build(self, node: yaml.Node, path: PathKey, key_mark: yaml.Mark | None = None) -> Any:
        start, end = node.start_mark, node.end_mark
        style = node.style if isinstance(node, yaml.ScalarNode) else None
        self.positions[path] = NodePos(
            start.line,
            start.column,
            style,
            start.line == end.line and style not in ("|", ">"),
            key_mark.line if key_mark else None,
            key_mark.column if key_mark else None,
        )
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                key = self.loader.construct_object(key_node, deep=True)
                kpos = SourcePos(
                    self.name, key_node.start_mark.line + 1, key_node.start_mark.column + 1
                )
                if key == "<<":
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E005", "YAML merge keys are not allowed")
                    )
                    continue
                if not isinstance(key, str | int | float | bool):
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E004", "mapping keys must be plain scalars")
                    )
                    continue
                skey = str(key)
                if skey in out:
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E006", f"duplicate key '{skey}'", len(skey))
                    )
                    continue
                out[skey] = self.build(value_node, (*path, skey), key_node.start_mark)
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.build(item, (*path, i)) for i, item in enumerate(node.value)]
        return self.loader.construct_object(node, deep=True)
