"""The names an expression reads, and through which episode function (initial, final)."""

from __future__ import annotations

from collections.abc import Iterator

from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS
from rpllearn.spec.expr.tree import (
    Binary,
    BoolOp,
    Call,
    Compare,
    Expr,
    IfExp,
    Name,
    Not,
    Num,
    Unary,
)

__all__ = ["final_names_used", "initial_names_used", "name_uses", "names_used"]


def _children(expr: Expr) -> tuple[Expr, ...]:
    """Children in source order."""
    if isinstance(expr, Num | Name):
        return ()
    if isinstance(expr, Unary | Not):
        return (expr.operand,)
    if isinstance(expr, Binary):
        return (expr.left, expr.right)
    if isinstance(expr, Compare):
        return expr.operands
    if isinstance(expr, BoolOp):
        return expr.values
    if isinstance(expr, Call):
        return expr.args
    if isinstance(expr, IfExp):
        return (expr.body, expr.test, expr.orelse)
    raise TypeError(f"not an expression node: {type(expr).__name__}")


def _walk(expr: Expr, around: str | None = None) -> Iterator[tuple[Name, str | None]]:
    """Every name with the episode function (initial, final) it is read through, if any."""
    if isinstance(expr, Name):
        yield expr, around
        return
    if around is None and isinstance(expr, Call) and expr.func in EPISODE_FUNCTIONS:
        around = expr.func
    for child in _children(expr):
        yield from _walk(child, around)


def name_uses(expr: Expr) -> Iterator[tuple[Name, str | None]]:
    """Every name node of ``expr`` in source order, with ``"initial"`` or ``"final"`` when it
    is read through that function (else None)."""
    return _walk(expr)


def names_used(expr: Expr) -> tuple[str, ...]:
    """Names read by ``expr`` in first-use order, not counting those inside ``initial()`` or
    ``final()``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around is None))


def initial_names_used(expr: Expr) -> tuple[str, ...]:
    """Names whose episode-start value ``expr`` reads through ``initial(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "initial"))


def final_names_used(expr: Expr) -> tuple[str, ...]:
    """Names whose episode-end value ``expr`` reads through ``final(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "final"))
