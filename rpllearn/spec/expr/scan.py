"""Checks on the raw expression text, and the quantity literals found in it.

Both run before Python's parser sees the text: the checks keep hostile input away from it,
and each ``<number> <unit>`` literal is replaced by a placeholder name of the same length.
"""

from __future__ import annotations

import keyword
import re
from dataclasses import dataclass
from typing import Final

from rpllearn.errors import ExprError
from rpllearn.spec.expr.limits import MAX_DEPTH, MAX_EXPR_LENGTH

__all__ = ["QuantityLiteral", "find_literals", "prescan"]


# A number as Python writes it; hexadecimal, octal, binary and imaginary numbers are matched
# only so that they are not mistaken for a decimal number followed by a unit.
_NUMBER_RE: Final = re.compile(
    r"0[xXoObB][0-9a-fA-F_]*"
    r"|(?P<dec>(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9][0-9_]*)(?:[eE][+-]?[0-9][0-9_]*)?)(?P<imag>[jJ])?"
)
_IDENT_RE: Final = re.compile(r"[^\W\d]\w*")
# A unit right after a number: names joined by * or /, each with an optional integer power,
# without spaces, or such a unit under ``1/`` (``3 1/s``, as units are written elsewhere in
# a spec); ``2 m / s`` is therefore (2 m) / s, with ``s`` a name.
_UNIT_PART: Final = r"[A-Za-z_][A-Za-z0-9_]*(?:(?:\*\*|\^)-?[0-9]+)?"
_UNIT_RE: Final = re.compile(rf" *(?P<unit>(?:1/)?{_UNIT_PART}(?:[*/](?!\*){_UNIT_PART})*)")
_KEYWORDS: Final = frozenset(keyword.kwlist)

# Whitespace that may split a long YAML string over lines; each becomes one space so the
# expression stays on one line and offsets do not move.
_SPACES: Final = str.maketrans({"\t": " ", "\n": " ", "\r": " ", "\f": " ", "\v": " "})


@dataclass(frozen=True)
class QuantityLiteral:
    """A quantity literal found in the source, replaced by a placeholder of the same length."""

    offset: int
    length: int
    number: str
    unit: str
    unit_offset: int


def find_literals(text: str) -> list[QuantityLiteral]:
    """Find ``<number> <unit>`` literals, skipping identifiers and keywords."""
    found: list[QuantityLiteral] = []
    pos = 0
    while pos < len(text):
        ident = _IDENT_RE.match(text, pos)
        if ident is not None:
            pos = ident.end()
            continue
        num = _NUMBER_RE.match(text, pos)
        if num is None:
            pos += 1
            continue
        pos = num.end()
        if num.group("dec") is None or num.group("imag") is not None:
            continue
        unit = _UNIT_RE.match(text, pos)
        if unit is None:
            continue
        first = re.match(r"[A-Za-z_0-9]*", unit.group("unit"))
        if first is not None and first.group() in _KEYWORDS:
            continue  # ``1 if c else 2``, ``x > 1 and y``
        end = unit.end()
        # Neither end may touch an identifier character, or the placeholder would merge
        # with it into one name (``x.5 s``, ``5 sé``); Python reports such text instead.
        start = num.start()
        if start > 0 and ("a" + text[start - 1]).isidentifier():
            continue
        if end < len(text) and ("a" + text[end]).isidentifier():
            continue
        found.append(
            QuantityLiteral(
                offset=num.start(),
                length=end - num.start(),
                number=num.group(),
                unit=unit.group("unit"),
                unit_offset=unit.start("unit"),
            )
        )
        pos = end
    return found


def prescan(source: str) -> str:
    """Checks on the raw text that protect Python's parser; returns the one-line text."""
    if len(source) > MAX_EXPR_LENGTH:
        raise ExprError(
            "E101",
            f"expression is {len(source)} characters long, the limit is {MAX_EXPR_LENGTH}",
            MAX_EXPR_LENGTH,
            len(source) - MAX_EXPR_LENGTH,
        )
    try:
        source.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ExprError("E103", "expression is not valid text", exc.start, 1) from None
    text = source.translate(_SPACES)
    if not text.strip():
        raise ExprError("E103", "expression is empty", 0, max(1, len(source)))
    depth = 0
    for i, ch in enumerate(text):
        if ch < " " or ch == "\x7f":
            raise ExprError("E103", f"invalid character {ch!r} in expression", i, 1)
        if ch in "'\"":
            raise ExprError("E104", "strings are not allowed", i, 1)
        if ch == "#":
            raise ExprError("E104", "comments are not allowed", i, 1)
        if ch in "([{":
            depth += 1
            # Python's parser recurses on brackets; stop long before it could.
            if depth > MAX_DEPTH:
                raise ExprError("E102", f"brackets are nested more than {MAX_DEPTH} deep", i, 1)
        elif ch in ")]}" and depth > 0:
            depth -= 1
    return text
