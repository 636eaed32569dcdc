"""Bounds on untrusted expression text and trees, so hostile input fails fast and politely.

The parser checks the text against these before Python's parser sees it (length, bracket
depth) and the tree after (node count, nesting depth); the dimension checker bounds powers.
"""

from __future__ import annotations

from typing import Final

__all__ = [
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_EXPONENT_DENOMINATOR",
    "MAX_EXPR_LENGTH",
    "MAX_NODES",
]


MAX_EXPR_LENGTH: Final = 2000
MAX_NODES: Final = 500
MAX_DEPTH: Final = 50
#: Largest absolute exponent of ``**``; larger powers are never needed and overflow easily.
MAX_EXPONENT: Final = 8
# Largest denominator of a fractional exponent (``x ** (1/2)``).
MAX_EXPONENT_DENOMINATOR: Final = 8
