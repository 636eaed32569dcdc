"""Load a spec project: YAML documents with the source position of every node.

PyYAML's composer gives each node a start mark; we build plain Python data from the
nodes ourselves so that every value, and every mapping key, keeps its position. Later
stages (pydantic validation, semantic checks) report errors through these positions.
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from rpllearn.diagnostics import Diagnostic, SourcePos

__all__ = [
    "MAX_DOCUMENTS",
    "MAX_FILE_BYTES",
    "NodePos",
    "RawDocument",
    "discover",
    "load_files",
    "printable_path",
]

MAX_FILE_BYTES = 1 << 20  # 1 MiB: a spec larger than this is a mistake, not a spec
#: Documents of a project, over all its files: a hand-written project has tens. The checks
#: resolve references by name, so this also bounds their work.
MAX_DOCUMENTS = 1000
MAX_DEPTH = 100  # nesting of mappings and sequences; deeper YAML is refused, not recursed into

# The line breaks YAML counts (and PyYAML's marks use); str.splitlines knows more.
_LINE_BREAK = re.compile("\r\n|[\r\n\x85\u2028\u2029]")
_MERGE_TAG = "tag:yaml.org,2002:merge"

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
    end_line: int | None = None
    end_col: int | None = None
    scalar: bool = False
    value: str | None = field(default=None, repr=False)  # a string scalar's value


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

        `offset` is a character offset into the scalar's value, so an error inside an
        expression string points at the offending character, whether the string is plain,
        quoted (with escapes) or a block scalar spanning several lines.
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
        if node.scalar and not key:
            found = _locate_in_scalar(self.lines, node, offset)
            if found is not None:
                return SourcePos(self.file, found[0] + 1, found[1] + 1)
        return SourcePos(self.file, node.line + 1, node.col + 1)

    def diag(
        self,
        code: str,
        message: str,
        path: Sequence[str | int] = (),
        *,
        key: bool = False,
        offset: int = 0,
        length: int | None = None,
    ) -> Diagnostic:
        """A diagnostic located at `path` of this document.

        Without `length`, the caret underlines the whole key or one-line scalar at `path`.
        """
        pos = self.pos(path, key=key, offset=offset)
        if length is None:
            length = self._span(tuple(path), key=key) if offset == 0 else 1
        return _diag_at(self.lines, pos, code, message, length)

    def _span(self, path: PathKey, *, key: bool) -> int:
        node = self.positions.get(path)
        if node is None:
            return 1
        if key and path and node.key_line is not None:
            return len(str(path[-1]))
        if node.scalar and node.single_line and node.end_col is not None:
            quotes = 2 if node.style in ("'", '"') else 0
            return max(1, node.end_col - node.col - quotes)
        return 1


_ESCAPE_DIGITS = {"x": 2, "u": 4, "U": 8}


def _locate_in_scalar(lines: Sequence[str], node: NodePos, offset: int) -> tuple[int, int] | None:
    """The 0-based (line, col) in the source of character `offset` of a scalar's value.

    A plain one-line scalar is its own value. Otherwise the value's characters are matched
    in order against the source text of the node, skipping what YAML drops: quotes, escape
    backslashes, a block scalar's header, indentation and folded line breaks. When the
    source cannot be matched (an escape such as `\\t`), a one-line scalar falls back to
    counting from its first character and a multi-line one to its start.
    """
    quoted = node.style in ("'", '"')
    naive = (node.line, node.col + offset + (1 if quoted else 0))
    if node.style is None and node.single_line:
        return naive
    if node.end_line is None or node.end_col is None or node.value is None:
        return naive if node.single_line else None
    src: list[tuple[int, int, str]] = []
    last = min(node.end_line, len(lines) - 1)
    for ln in range(node.line, last + 1):
        text = lines[ln]
        start = node.col if ln == node.line else 0
        stop = min(node.end_col if ln == node.end_line else len(text), len(text))
        src.extend((ln, c, text[c]) for c in range(start, stop))
        if ln != last:
            src.append((ln, len(text), "\n"))
    double = node.style == '"'
    i = 0
    started = False
    for k, ch in enumerate(node.value):
        step = 1
        while i < len(src):
            s = src[i][2]
            if double and s == "\\" and i + 1 < len(src) and src[i + 1][2] != "\n":
                step = 2 + _ESCAPE_DIGITS.get(src[i + 1][2], 0)  # `\t`, `\x41`: one char
                break
            if s == ch or (ch in " \n" and s in " \n"):
                break
            if not (s in " \t\n'\"\\" or (not started and s in "|>+-0123456789")):
                return naive if node.single_line else None
            i += 1
        else:
            break
        if k == offset:
            return src[i][0], src[i][1]
        started = True
        i += step
    if offset >= len(node.value) and src:
        return src[-1][0], src[-1][1]
    return naive if node.single_line else None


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


def printable_path(path: Path) -> str | None:
    """None if `path` is valid UTF-8 (as every name in a diagnostic must be), else the
    path with its undecodable bytes shown as U+FFFD."""
    text = display_path(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return os.fsencode(text).decode("utf-8", "replace")
    return None


def load_files(
    files: Sequence[Path], contents: dict[Path, bytes] | None = None
) -> tuple[list[RawDocument], list[Diagnostic]]:
    """Load every document of the given files; collect all errors instead of stopping.

    `contents`, if given, receives the bytes read of every file that could be read, so that
    they are read once (a file may change, or be a pipe, between two reads). At most
    :data:`MAX_DOCUMENTS` documents are loaded over all the files.
    """
    docs: list[RawDocument] = []
    diags: list[Diagnostic] = []
    budget = MAX_DOCUMENTS
    for path in files:
        d, e, n = _load_file(path, budget, contents)
        docs.extend(d)
        diags.extend(e)
        budget -= n
    return docs, diags


def _read(path: Path, name: str) -> bytes | Diagnostic:
    """The bytes of a regular file, at most MAX_FILE_BYTES of them; else an E001.

    Whether the file is too large is decided by the bytes read, not by `stat` (a file in
    /proc says 0 bytes, a device any); a pipe or device is not opened at all, since opening
    a pipe blocks until someone writes to it.
    """
    where = SourcePos(name, 1, 1)
    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):
            return Diagnostic("E001", _not_regular(mode), where)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
        try:
            st = os.fstat(fd)  # the file opened, which may not be the one looked at
            if not stat.S_ISREG(st.st_mode):
                return Diagnostic("E001", _not_regular(st.st_mode), where)
            chunks: list[bytes] = []
            n = 0
            while n <= MAX_FILE_BYTES:
                chunk = os.read(fd, MAX_FILE_BYTES + 1 - n)
                if not chunk:
                    break
                chunks.append(chunk)
                n += len(chunk)
        finally:
            os.close(fd)
    except FileNotFoundError:
        return Diagnostic(
            "E001", "no such file or directory: give spec project directories or YAML files", where
        )
    except OSError as exc:
        return Diagnostic("E001", f"cannot read file: {exc.strerror or exc}", where)
    if n > MAX_FILE_BYTES:
        size = f"is {st.st_size} bytes," if st.st_size > MAX_FILE_BYTES else "holds"
        msg = f"file {size} more than the limit of {MAX_FILE_BYTES} bytes"
        return Diagnostic("E001", msg, where)
    return b"".join(chunks)


def _not_regular(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        what = "a named pipe"
    elif stat.S_ISDIR(mode):
        what = "a directory"
    elif stat.S_ISSOCK(mode):
        what = "a socket"
    elif stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        what = "a device"
    else:
        what = "a special file"
    return f"cannot read file: it is {what}, not a regular file; give spec files or directories"


def _load_file(
    path: Path, budget: int, contents: dict[Path, bytes] | None
) -> tuple[list[RawDocument], list[Diagnostic], int]:
    """The documents of one file, its errors and how many documents it has (at most
    `budget` are loaded: the documents of the project left to load)."""
    bad_name = printable_path(path)
    if bad_name is not None:
        msg = "the file's path is not valid UTF-8; rename it (or the directory) in UTF-8"
        return [], [Diagnostic("E001", msg, SourcePos(bad_name, 1, 1))], 0
    name = display_path(path)
    raw = _read(path, name)
    if isinstance(raw, Diagnostic):
        return [], [raw], 0
    if contents is not None:
        contents[path] = raw
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line_start = before.rfind(b"\n") + 1
        line = before.count(b"\n") + 1
        # The column counts characters, like every other column, not bytes.
        col = len(raw[line_start : exc.start].decode("utf-8", "replace")) + 1
        line_end = raw.find(b"\n", exc.start)
        shown = raw[line_start : None if line_end < 0 else line_end].decode("utf-8", "replace")
        msg = f"byte 0x{raw[exc.start]:02x} is not valid UTF-8; save the file as UTF-8"
        return [], [Diagnostic("E002", msg, SourcePos(name, line, col), shown.rstrip("\r"))], 0
    lines = tuple(_LINE_BREAK.split(text))
    diags = list(_tab_errors(name, lines))
    if diags:
        return [], diags, 0
    counted = [0]
    diags = list(_event_errors(name, text, lines, max(budget, 0), counted))
    if diags:
        return [], diags, counted[0]
    docs, diags = _compose(name, text, lines)
    return docs, diags, counted[0]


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


def _reader_diag(name: str, text: str, lines: Sequence[str], exc: yaml.YAMLError) -> Diagnostic:
    """A character PyYAML's reader refuses (control characters and the like)."""
    if isinstance(exc, yaml.reader.ReaderError) and isinstance(exc.position, int):
        before = text[: exc.position]
        line = len(_LINE_BREAK.findall(before)) + 1
        last = _LINE_BREAK.split(before)[-1]
        char = exc.character if isinstance(exc.character, str) else chr(exc.character)
        msg = f"character U+{ord(char):04X} is not allowed in YAML: {exc.reason}"
        return _diag_at(lines, SourcePos(name, line, len(last) + 1), "E004", msg)
    return Diagnostic("E004", str(exc).splitlines()[0], SourcePos(name, 1, 1))


def _event_errors(
    name: str, text: str, lines: Sequence[str], budget: int, counted: list[int]
) -> Iterator[Diagnostic]:
    """Anchors and aliases are refused before composing: they hide where a value comes from.

    This pass also bounds the nesting depth, so composing and building cannot recurse
    without limit, and the number of documents: more than `budget` (the documents the
    project may still hold) is an error at the first one too many, and the rest of the
    file is not parsed. `counted[0]` is set to the number of documents seen.
    """
    depth = 0
    try:
        for event in yaml.parse(text, Loader=yaml.SafeLoader):
            if isinstance(event, yaml.DocumentStartEvent):
                counted[0] += 1
                if counted[0] > budget:
                    mark = event.start_mark
                    line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
                    msg = (
                        f"too many documents: a spec project may hold at most {MAX_DOCUMENTS} "
                        "(over all its files); is this file generated? split the project"
                    )
                    pos = SourcePos(name, line, col)
                    marker = 3 if lines[line - 1][col - 1 : col + 2] == "---" else 1
                    yield _diag_at(lines, pos, "E001", msg, marker)
                    return
            elif isinstance(event, yaml.CollectionStartEvent):
                depth += 1
                if depth > MAX_DEPTH:
                    mark = event.start_mark
                    line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
                    pos = SourcePos(name, line, col)
                    yield _diag_at(
                        lines, pos, "E004", f"YAML is nested more than {MAX_DEPTH} levels deep"
                    )
                    return
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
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
    except yaml.YAMLError as exc:  # a ReaderError: a character YAML does not allow
        yield _reader_diag(name, text, lines, exc)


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
                if isinstance(data, dict):
                    missing = " and ".join(f"'{k}'" for k in ("kind", "name") if k not in data)
                    msg = f"document {index + 1} has no {missing}"
                else:
                    what = "a list" if isinstance(data, list) else "a single value"
                    msg = (
                        f"document {index + 1} is {what}; "
                        "it must be a mapping with 'kind' and 'name'"
                    )
                diags.append(_diag_at(lines, pos, "E007", msg))
            elif not builder.diags:
                docs.append(RawDocument(name, index, data, builder.positions, lines))
            index += 1
    except yaml.MarkedYAMLError as exc:
        diags.append(_mark_diag(name, lines, exc))
    except yaml.YAMLError as exc:  # pragma: no cover - the event pass reports these first
        diags.append(_reader_diag(name, text, lines, exc))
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
        scalar = isinstance(node, yaml.ScalarNode)
        style = node.style if isinstance(node, yaml.ScalarNode) else None
        self.positions[path] = NodePos(
            start.line,
            start.column,
            style,
            start.line == end.line and style not in ("|", ">"),
            key_mark.line if key_mark else None,
            key_mark.column if key_mark else None,
            end.line,
            end.column,
            scalar,
            node.value if scalar and isinstance(node.value, str) else None,
        )
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for key_node, value_node in node.value:
                kpos = SourcePos(
                    self.name, key_node.start_mark.line + 1, key_node.start_mark.column + 1
                )
                if key_node.tag == _MERGE_TAG:
                    self.diags.append(
                        _diag_at(
                            self.lines,
                            kpos,
                            "E005",
                            "YAML merge keys ('<<') are not allowed; write the keys out",
                            2,
                        )
                    )
                    continue
                if not isinstance(key_node, yaml.ScalarNode):
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E004", "mapping keys must be plain scalars")
                    )
                    continue
                key = self.scalar(key_node)
                if key is _INVALID:
                    continue
                if not isinstance(key, str | int | float | bool):
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E004", "mapping keys must be plain scalars")
                    )
                    continue
                # A key is a name: a plain `off:` or `yes:` (a boolean to YAML 1.1) means the
                # word written, as YAML 1.2 reads it.
                skey = key_node.value if isinstance(key, bool) else str(key)
                if skey in out:
                    self.diags.append(
                        _diag_at(self.lines, kpos, "E006", f"duplicate key '{skey}'", len(skey))
                    )
                    continue
                out[skey] = self.build(value_node, (*path, skey), key_node.start_mark)
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self.build(item, (*path, i)) for i, item in enumerate(node.value)]
        return self.scalar(node)

    def scalar(self, node: yaml.Node) -> Any:
        """Construct one scalar; a tag that cannot construct it (`!!int abc`) is an error."""
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or node.start_mark
            problem = exc.problem or "cannot construct this value"
        except Exception as exc:  # PyYAML's constructors raise ValueError, KeyError, ...
            mark = node.start_mark
            problem = f"cannot read {node.value!r} as {node.tag} ({type(exc).__name__})"
        pos = SourcePos(self.name, mark.line + 1, mark.column + 1)
        self.diags.append(_diag_at(self.lines, pos, "E004", problem))
        return _INVALID


_INVALID: Any = object()  # a scalar that could not be constructed (already reported)
