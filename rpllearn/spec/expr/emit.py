"""Lowering to numpy: the source text the code generator writes for a checked expression.

Nothing here evaluates anything; the same input always gives the same string.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Final

from rpllearn.errors import ExprError
from rpllearn.spec.expr import tree
from rpllearn.spec.expr.dimensions import check_expr, const_exponent
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS
from rpllearn.spec.expr.kernels import nest
from rpllearn.spec.units import UnitEnv, parse_unit, si_factor

__all__ = ["emit_numpy", "episode_key", "si_value"]


def si_value(num: tree.Num) -> float:
    """A literal's value in SI; E111 when the conversion overflows."""
    factor = 1.0 if num.unit is None else si_factor(parse_unit(num.unit))
    value = num.value * factor
    if not math.isfinite(value):
        raise ExprError("E111", "number is out of range", num.offset, num.length)
    return value


def episode_key(call: tree.Call) -> str:
    """The key a lowering's names give ``initial(x)`` or ``final(x)``: the call's text."""
    arg = call.args[0]
    return f"{call.func}({arg.id})" if isinstance(arg, tree.Name) else ""


# What a generated name may look like: an identifier with attributes or constant subscripts.
_TARGET_RE: Final = re.compile(
    r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*|\[(?:[0-9]+|'[^'\\]*'|\"[^\"\\]*\")\])*"
)


def emit_numpy(expr: tree.Expr, env_units: UnitEnv, names: Mapping[str, str]) -> str:
    """Lower ``expr`` to a fully parenthesised Python/numpy source expression in SI units.

    ``env_units`` is the environment of :func:`check_expr` (the expression is checked again,
    so nothing unchecked is ever emitted). ``names`` maps each name, and ``initial(x)`` for
    each initial value, to the source text of an SI numpy array or float, such as ``"s.x"``;
    each must be an atom (identifier, attribute or constant subscript). Literals become their
    SI magnitude. The emitted text refers to numpy as ``np``; the same input always gives the
    same string.
    """
    check_expr(expr, env_units)
    for key, target in names.items():
        if _TARGET_RE.fullmatch(target) is None:
            raise ValueError(f"generated name for {key!r} is not an atom: {target!r}")
    return _Emitter(names).emit(expr)


class _Emitter:
    """Source text of each node, from the texts of its children."""

    def __init__(self, names: Mapping[str, str]) -> None:
        self.names = names

    def target(self, key: str, node: tree.Node) -> str:
        target = self.names.get(key)
        if target is None:
            raise ExprError("E107", f"no generated name for '{key}'", node.offset, node.length)
        return target

    def emit(self, expr: tree.Expr) -> str:
        if isinstance(expr, tree.Num):
            text = repr(si_value(expr))
            return f"({text})" if text.startswith("-") else text
        if isinstance(expr, tree.Name):
            return self.target(expr.id, expr)
        if isinstance(expr, tree.Unary):
            return f"({expr.op}{self.emit(expr.operand)})"
        if isinstance(expr, tree.Binary):
            left = self.emit(expr.left)
            if expr.op == "**":
                return f"np.power({left}, {const_exponent(expr.right)!r})"
            return f"({left} {expr.op} {self.emit(expr.right)})"
        if isinstance(expr, tree.Compare):
            operands = [self.emit(o) for o in expr.operands]
            parts = [f"({operands[i]} {op} {operands[i + 1]})" for i, op in enumerate(expr.ops)]
            return parts[0] if len(parts) == 1 else "(" + " & ".join(parts) + ")"
        if isinstance(expr, tree.BoolOp):
            func = "np.logical_and" if expr.op == "and" else "np.logical_or"
            return nest(func)([self.emit(v) for v in expr.values])
        if isinstance(expr, tree.Not):
            return f"np.logical_not({self.emit(expr.operand)})"
        if isinstance(expr, tree.Call):
            if expr.func in EPISODE_FUNCTIONS:
                return self.target(episode_key(expr), expr)
            fdef = FUNCTIONS[expr.func]
            if fdef.emit is None:  # pragma: no cover - only initial() has no lowering
                raise TypeError(f"no numpy lowering for {expr.func}()")
            return fdef.emit([self.emit(a) for a in expr.args])
        if isinstance(expr, tree.IfExp):
            test, body, orelse = (self.emit(e) for e in (expr.test, expr.body, expr.orelse))
            return f"np.where({test}, {body}, {orelse})"
        raise TypeError(f"not an expression node: {type(expr).__name__}")
