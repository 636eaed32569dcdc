"""How a diagnostic is shown on a terminal."""

from __future__ import annotations

from rpllearn.diagnostics import Diagnostic, SourcePos


def test_a_binary_line_shows_only_its_location() -> None:
    elf = "\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x02\x00>\x00"
    d = Diagnostic("E002", "byte 0xd0 is not valid UTF-8", SourcePos("ls", 1, 25), elf)
    assert d.render_text() == "ls:1:25: error[E002]: byte 0xd0 is not valid UTF-8"


def test_a_text_line_is_shown_with_a_caret_whatever_its_line_ending() -> None:
    d = Diagnostic("E108", "bad unit", SourcePos("a.yaml", 3, 5), "x: 1 m + 2 s\r\n", length=3)
    assert d.render_text().splitlines()[1:] == ["  x: 1 m + 2 s", "      ^^^"]
