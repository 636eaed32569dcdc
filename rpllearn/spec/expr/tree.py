"""The expression tree: frozen dataclasses for each allowed construct, and an expression's type.

Every node keeps its character offset and length in the original source (and the source text
it covers), so an error can be shown with a caret under the offending token.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeAlias

import pint

__all__ = [
    "Binary",
    "BoolOp",
    "Call",
    "Compare",
    "Expr",
    "ExprType",
    "IfExp",
    "Name",
    "Node",
    "Not",
    "Num",
    "Unary",
]


@dataclass(frozen=True)
class Node:
    """Where a node is in the source: character offset, length and the text it covers."""

    # Location fields do not take part in equality, so the same expression written with
    # different spacing compares equal.
    offset: int = field(default=0, kw_only=True, compare=False)
    length: int = field(default=1, kw_only=True, compare=False)
    text: str = field(default="", kw_only=True, compare=False, repr=False)


@dataclass(frozen=True)
class Num(Node):
    """A number, or a quantity literal such as ``2 deg`` (``value`` is in ``unit``, not SI)."""

    value: float
    unit: str | None = None


@dataclass(frozen=True)
class Name(Node):
    """A state variable, parameter, feature, ``t`` or ``t_start``."""

    id: str


@dataclass(frozen=True)
class Unary(Node):
    """``-operand`` or ``+operand``."""

    op: str
    operand: Expr


@dataclass(frozen=True)
class Binary(Node):
    """``left op right`` with ``op`` one of ``+ - * / **``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Compare(Node):
    """A comparison chain ``a < b <= c``: ``len(operands) == len(ops) + 1``."""

    ops: tuple[str, ...]
    operands: tuple[Expr, ...]


@dataclass(frozen=True)
class BoolOp(Node):
    """``a and b and ...`` or ``a or b or ...``."""

    op: str
    values: tuple[Expr, ...]


@dataclass(frozen=True)
class Not(Node):
    """``not operand``."""

    operand: Expr


@dataclass(frozen=True)
class Call(Node):
    """A call of a function from :data:`FUNCTIONS`."""

    func: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class IfExp(Node):
    """``body if test else orelse``."""

    test: Expr
    body: Expr
    orelse: Expr


Expr: TypeAlias = Num | Name | Unary | Binary | Compare | BoolOp | Not | Call | IfExp


@dataclass(frozen=True)
class ExprType:
    """The type of an expression: a condition (``is_bool``) or a quantity in ``unit``."""

    is_bool: bool
    unit: pint.Unit | None
