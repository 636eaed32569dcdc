"""The names an expression reads, and through which episode function (initial, final)."""

from __future__ import annotations

from collections.abc import Iterator

from rpllearn.spec.expr import tree
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS

__all__ = ["final_names_used", "initial_names_used", "name_uses", "names_used"]


def _children(expr: tree.Expr) -> tuple[tree.Expr, ...]:
    """Children in source order."""
    if isinstance(expr, tree.Num | tree.Name):
        return ()
    if isinstance(expr, tree.Unary | tree.Not):
        return (expr.operand,)
    if isinstance(expr, tree.Binary):
        return (expr.left, expr.right)
    if isinstance(expr, tree.Compare):
        return expr.operands
    if isinstance(expr, tree.BoolOp):
        return expr.values
    if isinstance(expr, tree.Call):
        return expr.args
    if isinstance(expr, tree.IfExp):
        return (expr.body, expr.test, expr.orelse)
    raise TypeError(f"not an expression node: {type(expr).__name__}")


def _walk(expr: tree.Expr, around: str | None = None) -> Iterator[tuple[tree.Name, str | None]]:
    """Every name with the episode function (initial, final) it is read through, if any."""
    if isinstance(expr, tree.Name):
        yield expr, around
        return
    if around is None and isinstance(expr, tree.Call) and expr.func in EPISODE_FUNCTIONS:
        around = expr.func
    for child in _children(expr):
        yield from _walk(child, around)


def name_uses(expr: tree.Expr) -> Iterator[tuple[tree.Name, str | None]]:
    """Every name node of ``expr`` in source order, with ``"initial"`` or ``"final"`` when it
    is read through that function (else None)."""
    return _walk(expr)


def names_used(expr: tree.Expr) -> tuple[str, ...]:
    """Names read by ``expr`` in first-use order, not counting those inside ``initial()`` or
    ``final()``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around is None))


def initial_names_used(expr: tree.Expr) -> tuple[str, ...]:
    """Names whose episode-start value ``expr`` reads through ``initial(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "initial"))


def final_names_used(expr: tree.Expr) -> tuple[str, ...]:
    """Names whose episode-end value ``expr`` reads through ``final(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "final"))
