"""YAML loading with positions: every refused construct is a located diagnostic."""

from __future__ import annotations

from pathlib import Path

import pytest

from rpllearn.diagnostics import Diagnostic
from rpllearn.spec.loader import MAX_DEPTH, RawDocument, discover, load_files


def _load(
    tmp_path: Path, text: str | bytes, name: str = "spec.yaml"
) -> tuple[list[RawDocument], list[Diagnostic]]:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return load_files([path])


def _one_error(tmp_path: Path, text: str | bytes) -> Diagnostic:
    docs, diags = _load(tmp_path, text)
    assert len(diags) == 1, diags
    assert docs == []
    return diags[0]


def test_positions_of_values_and_keys(tmp_path: Path) -> None:
    docs, diags = _load(tmp_path, "kind: A\nname: b\nitems:\n  - x: 1\n    y: [2, 3]\n")
    assert diags == []
    (doc,) = docs
    assert doc.data == {"kind": "A", "name": "b", "items": [{"x": 1, "y": [2, 3]}]}
    assert (doc.pos(("items", 0, "y", 1)).line, doc.pos(("items", 0, "y", 1)).col) == (5, 12)
    key = doc.pos(("items", 0, "y"), key=True)
    assert (key.line, key.col) == (5, 5)
    # A path that is not in the document falls back to its nearest ancestor.
    assert doc.pos(("items", 0, "nope", 3)) == doc.pos(("items", 0))


def test_a_key_yaml_reads_as_a_boolean_is_the_word_written(tmp_path: Path) -> None:
    # `off`, `yes`, `on` are booleans to YAML 1.1; as keys they are names (as YAML 1.2 reads
    # them); as values they stay booleans.
    text = "kind: A\nname: b\ndraw:\n  off: 1\n  yes: 2\n  On: 3\nflag: off\n"
    docs, diags = _load(tmp_path, text)
    assert diags == []
    (doc,) = docs
    assert doc.data["draw"] == {"off": 1, "yes": 2, "On": 3}
    assert doc.data["flag"] is False
    assert doc.pos(("draw", "yes"), key=True).line == 5
    # the word is what duplicates are told by: `off` and `no` are two keys, `off` twice is one
    docs, diags = _load(tmp_path, "kind: A\nname: b\nd:\n  off: 1\n  no: 2\n  off: 3\n")
    assert [d.code for d in diags] == ["E006"] and "duplicate key 'off'" in diags[0].message


def test_multi_document_files_keep_their_index(tmp_path: Path) -> None:
    docs, diags = _load(tmp_path, "kind: A\nname: a\n---\nkind: B\nname: b\n")
    assert diags == []
    assert [(d.index, d.kind, d.name) for d in docs] == [(0, "A", "a"), (1, "B", "b")]
    assert docs[1].pos(("name",)).line == 5


@pytest.mark.parametrize(
    ("text", "line", "col", "fragment"),
    [
        ("kind: A\nname: &n b\n", 2, 7, "anchor 'n'"),
        ("kind: A\nname: b\nc: [1]\nd: *c\n", 4, 4, "alias 'c'"),
    ],
)
def test_anchors_and_aliases_are_refused(
    tmp_path: Path, text: str, line: int, col: int, fragment: str
) -> None:
    d = _one_error(tmp_path, text)
    assert d.code == "E005"
    assert fragment in d.message
    assert d.pos is not None and (d.pos.line, d.pos.col) == (line, col)


def test_merge_key_is_refused_as_e005(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: b\n<<: {c: 1}\n")
    assert d.code == "E005"
    assert "merge keys" in d.message
    assert d.pos is not None and (d.pos.line, d.pos.col) == (3, 1)


def test_duplicate_key(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: b\nkind: C\n")
    assert d.code == "E006"
    assert d.message == "duplicate key 'kind'"
    assert d.pos is not None and (d.pos.line, d.pos.col) == (3, 1)
    assert d.length == 4


def test_tab_in_indentation(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: b\nc:\n \td: 1\n")
    assert d.code == "E003"
    assert d.pos is not None and (d.pos.line, d.pos.col) == (4, 2)


def test_tabs_inside_values_are_fine(tmp_path: Path) -> None:
    docs, diags = _load(tmp_path, "kind: A\nname: 'b\tc'\n")
    assert diags == []
    assert docs[0].name == "b\tc"


def test_tab_on_a_blank_line_is_e003(tmp_path: Path) -> None:
    # PyYAML refuses it too, with a less helpful message.
    assert _one_error(tmp_path, "kind: A\n\t\nname: b\n").code == "E003"


def test_non_utf8_column_counts_characters(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: é".encode() + b"\xff\n")
    assert d.code == "E002"
    assert d.message.startswith("byte 0xff is not valid UTF-8")
    assert d.pos is not None and (d.pos.line, d.pos.col) == (2, 8)
    assert d.source_line is not None and d.source_line.startswith("name: é")


def test_control_character_is_located(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: b\x01\n")
    assert d.code == "E004"
    assert "U+0001" in d.message
    assert d.pos is not None and (d.pos.line, d.pos.col) == (2, 8)


def test_syntax_error_is_located(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: [b\n")
    assert d.code == "E004"
    assert d.pos is not None and d.pos.line >= 2


def test_deep_nesting_is_refused_without_recursing(tmp_path: Path) -> None:
    depth = MAX_DEPTH * 20
    d = _one_error(tmp_path, "[" * depth + "]" * depth + "\n")
    assert d.code == "E004"
    assert f"more than {MAX_DEPTH} levels" in d.message


@pytest.mark.parametrize("value", ["!!int abc", "!!float x", "!!bool maybe", "!!timestamp now"])
def test_tags_that_cannot_construct_are_e004(tmp_path: Path, value: str) -> None:
    d = _one_error(tmp_path, f"kind: A\nname: b\nc: {value}\n")
    assert d.code == "E004"
    assert d.pos is not None and (d.pos.line, d.pos.col) == (3, 4)


def test_python_tags_are_refused(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: !!python/object:os.system b\n")
    assert d.code == "E004"


def test_complex_keys_are_refused(tmp_path: Path) -> None:
    d = _one_error(tmp_path, "kind: A\nname: b\n? [1, 2]\n: c\n")
    assert d.code == "E004"
    assert d.message == "mapping keys must be plain scalars"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("- a\n- b\n", "document 1 is a list; it must be a mapping with 'kind' and 'name'"),
        (
            "just text\n",
            "document 1 is a single value; it must be a mapping with 'kind' and 'name'",
        ),
        ("kind: A\n", "document 1 has no 'name'"),
        ("a: 1\n", "document 1 has no 'kind' and 'name'"),
    ],
)
def test_documents_must_be_mappings_with_kind_and_name(
    tmp_path: Path, text: str, message: str
) -> None:
    d = _one_error(tmp_path, text)
    assert (d.code, d.message) == ("E007", message)


def test_empty_file_has_no_documents(tmp_path: Path) -> None:
    assert _load(tmp_path, "# nothing here\n") == ([], [])


def test_all_files_are_loaded_and_all_errors_collected(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("kind: A\nname: &x a\n", encoding="utf-8")
    (tmp_path / "b.yaml").write_text("kind: B\nname: b\nname: c\n", encoding="utf-8")
    (tmp_path / "c.yaml").write_text("kind: C\nname: c\n", encoding="utf-8")
    docs, diags = load_files(discover([tmp_path]))
    assert [d.name for d in docs] == ["c"]
    assert [d.code for d in diags] == ["E005", "E006"]


def test_discover_is_sorted_and_skips_hidden_directories(tmp_path: Path) -> None:
    for rel in ("b/z.yaml", "a.yml", "b/a.yaml", ".hidden/x.yaml", "notes.txt"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("", encoding="utf-8")
    found = [p.relative_to(tmp_path).as_posix() for p in discover([tmp_path])]
    assert found == ["a.yml", "b/a.yaml", "b/z.yaml"]


# --- offsets into scalars: where an expression error's caret goes ------------------------

SCALARS = {
    "plain": "e: x + yy\n",
    "double": 'e: "x + yy"\n',
    "single": "e: 'x + yy'\n",
    "flow": "e: {v: x + yy}\n",
}


@pytest.mark.parametrize("style", sorted(SCALARS))
def test_offset_into_one_line_scalars(tmp_path: Path, style: str) -> None:
    text = SCALARS[style]
    docs, diags = _load(tmp_path, "kind: A\nname: b\n" + text)
    assert diags == []
    path = ("e", "v") if style == "flow" else ("e",)
    pos = docs[0].pos(path, offset=4)
    assert pos.line == 3
    assert text[pos.col - 1 : pos.col + 1] == "yy"
    first = docs[0].pos(path)
    assert text[first.col - 1] == "x"


@pytest.mark.parametrize(
    ("scalar", "offset", "expect"),
    [
        ('"a\\"b + cc"', 6, "cc"),  # an escaped quote is one character of the value
        ("'it''s + cc'", 7, "cc"),  # so is a doubled single quote
    ],
)
def test_offset_skips_escapes(tmp_path: Path, scalar: str, offset: int, expect: str) -> None:
    line = f"e: {scalar}"
    docs, _ = _load(tmp_path, f"kind: A\nname: b\n{line}\n")
    pos = docs[0].pos(("e",), offset=offset)
    assert line[pos.col - 1 : pos.col + 1] == expect


@pytest.mark.parametrize("indicator", ["|", ">", "|-", ">+"])
def test_offset_into_block_scalars(tmp_path: Path, indicator: str) -> None:
    text = f"kind: A\nname: b\ne: {indicator}\n  x > 1 m\n  and yy < 2 s\n"
    docs, _ = _load(tmp_path, text)
    value = docs[0].data["e"]
    pos = docs[0].pos(("e",), offset=value.index("yy"))
    assert (pos.line, pos.col) == (5, 7)


def test_offset_into_multi_line_plain_scalar(tmp_path: Path) -> None:
    docs, _ = _load(tmp_path, "kind: A\nname: b\ne: x > 1 m\n   and yy < 2 s\n")
    value = docs[0].data["e"]
    assert value == "x > 1 m and yy < 2 s"
    pos = docs[0].pos(("e",), offset=value.index("yy"))
    assert (pos.line, pos.col) == (4, 8)


def test_default_caret_length_covers_the_scalar(tmp_path: Path) -> None:
    docs, _ = _load(tmp_path, "kind: A\nname: b\nref: 'nav_feature'\nother: v\n")
    d = docs[0].diag("E021", "no such thing", ("ref",))
    assert d.pos is not None and d.pos.col == 7
    assert d.length == len("nav_feature")
    k = docs[0].diag("E010", "unknown key", ("other",), key=True)
    assert k.length == len("other")
