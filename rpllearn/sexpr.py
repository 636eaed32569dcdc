"""A reader of s-expressions, as the paper's logs are written: forms of keys (`:T`), numbers,
symbols and strings in parentheses, in any layout, `;` comments to the end of a line.

:func:`forms` yields a text's top-level forms; :func:`plist` reads a form's `:KEY value`
plist. A :class:`SexprError` carries the position of the offending token, which the caller
turns into a line and column.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

__all__ = [
    "NUMBER",
    "Atom",
    "Form",
    "Item",
    "SexprError",
    "forms",
    "is_key",
    "plist",
    "position",
    "show",
]

# Whitespace matches no alternative, so `finditer` skips it; every other character starts a
# token. A number is a whole token (else the token is a symbol).
_DELIM = r"""(?=[\s()";]|\Z)"""
_TOKEN = re.compile(
    rf"""(?P<comment>;[^\n]*)|(?P<open>\()|(?P<close>\))
    |(?P<string>"(?:[^"\\]|\\.)*")|(?P<quote>")
    |(?P<key>:[^\s()";]*)
    |(?P<number>[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?{_DELIM}
        |(?i:[+-]?(?:inf|infinity|nan)){_DELIM})
    |(?P<symbol>[^\s()";]+)""",
    re.VERBOSE,
)
NUMBER = re.compile(
    r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|infinity|nan)", re.I
)

# An atom: (kind, text, position): a `key` (its name in upper case), a `number`, a `symbol`
# or a `string` (its contents). Tuples, as a log has millions of them.
Atom = tuple[str, str, int]


@dataclass(slots=True)
class Form:
    """A parenthesised list, with its extent in the text."""

    items: list[Atom | Form]
    start: int
    end: int = -1


Item = Atom | Form


class SexprError(Exception):
    """A format error at a position of the text, located (line, column) when reported."""

    def __init__(self, pos: int, message: str, *, column: bool = True) -> None:
        super().__init__(message)
        self.pos = pos
        self.message = message
        self.column = column


def position(item: Item) -> int:
    """Where an item starts in the text."""
    return item.start if isinstance(item, Form) else item[2]


def _string(raw: str, pos: int) -> str:
    try:
        text: str = json.loads(raw, strict=False)
    except json.JSONDecodeError:
        raise SexprError(pos, "a bad escape in this string") from None
    return text


def forms(text: str) -> Iterator[Form]:
    """The top-level forms of a text, in order, whatever its layout; anything at the top
    level but a form is an error at its place."""
    stack: list[Form] = []
    for m in _TOKEN.finditer(text):
        kind, pos = m.lastgroup, m.start()
        if kind == "comment":
            continue
        if kind == "open":
            stack.append(Form([], pos))
        elif kind == "close":
            if not stack:
                raise SexprError(pos, "a ')' that closes nothing")
            form = stack.pop()
            form.end = m.end()
            if stack:
                stack[-1].items.append(form)
            else:
                yield form
        elif kind == "quote":
            raise SexprError(pos, "a string that never ends")
        elif not stack:
            raise SexprError(pos, f"not a log form (outside parentheses): {m.group()!r}")
        elif kind == "key":
            if len(m.group()) == 1:
                raise SexprError(pos, "a ':' without a keyword name")
            stack[-1].items.append(("key", m.group()[1:].upper(), pos))
        elif kind == "string":
            stack[-1].items.append(("string", _string(m.group(), pos), pos))
        else:
            stack[-1].items.append((kind or "symbol", m.group(), pos))
    if stack:
        raise SexprError(stack[-1].start, "a '(' that is never closed")


def show(item: Item) -> str:
    """An item as an error message quotes it."""
    if isinstance(item, Form):
        return "a list"
    kind, text, _ = item
    return repr(f":{text}" if kind == "key" else text)


def is_key(item: Item | None) -> bool:
    """Whether an item is a `:KEY`."""
    return isinstance(item, tuple) and item[0] == "key"


def plist(items: Sequence[Item]) -> dict[str, tuple[int, Item]]:
    """`:KEY value` pairs, each value with its key's position; anything else is an error."""
    pairs: dict[str, tuple[int, Item]] = {}
    for k in range(0, len(items), 2):
        key = items[k]
        if not isinstance(key, tuple) or key[0] != "key":
            raise SexprError(position(key), f"expected ':KEY value', got {show(key)}")
        value = items[k + 1] if k + 1 < len(items) else None
        if value is None or is_key(value):
            raise SexprError(key[2], f":{key[1]} has no value")
        if key[1] in pairs:
            raise SexprError(key[2], f":{key[1]} given twice")
        pairs[key[1]] = (key[2], value)
    return pairs
