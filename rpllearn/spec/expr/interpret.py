"""A tree-walking interpreter of checked expressions over SI arrays.

The reference the emitted numpy source is cross-checked against, and how the sampler and the
log checker evaluate expressions without generated code.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Final

import numpy as np

from rpllearn.errors import ExprError
from rpllearn.spec.expr import tree
from rpllearn.spec.expr.dimensions import const_exponent
from rpllearn.spec.expr.emit import si_value
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS
from rpllearn.spec.expr.kernels import Array, fold

__all__ = ["evaluate"]


_COMPARE: Final[Mapping[str, Callable[[Array, Array], Array]]] = {
    "<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal,
    "==": np.equal, "!=": np.not_equal,
}  # fmt: skip
_ARITH: Final[Mapping[str, Callable[[Array, Array], Array]]] = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide,
}  # fmt: skip


def evaluate(
    expr: tree.Expr,
    values: Mapping[str, Array | float],
    initial: Mapping[str, Array | float] | None = None,
    final: Mapping[str, Array | float] | None = None,
) -> Array:
    """Interpret ``expr`` over SI values (a reference for :func:`emit_numpy`, used in tests).

    ``values`` maps names to SI arrays or floats, ``initial`` maps the names read through
    ``initial()`` to their episode-start values. Returns a float or bool array (0-d for scalar
    inputs). Floating-point warnings are suppressed: the result holds nan or inf instead.
    """
    with np.errstate(all="ignore"):
        return _Interpreter(values, initial or {}, final or {}).run(expr)


class _Interpreter:
    """Values of each node, from the values of its children."""

    def __init__(
        self,
        values: Mapping[str, Array | float],
        initial: Mapping[str, Array | float],
        final: Mapping[str, Array | float],
    ) -> None:
        self.values = values
        self.initial = initial
        self.final = final

    def lookup(self, table: Mapping[str, Array | float], key: str, node: tree.Node) -> Array:
        if key not in table:
            raise ExprError("E107", f"no value for '{key}'", node.offset, node.length)
        return np.asarray(table[key], dtype=np.float64)

    def run(self, expr: tree.Expr) -> Array:
        if isinstance(expr, tree.Num):
            return np.asarray(si_value(expr), dtype=np.float64)
        if isinstance(expr, tree.Name):
            return self.lookup(self.values, expr.id, expr)
        if isinstance(expr, tree.Unary):
            operand = self.run(expr.operand)
            return np.negative(operand) if expr.op == "-" else operand
        if isinstance(expr, tree.Binary):
            left = self.run(expr.left)
            if expr.op == "**":
                return np.power(left, const_exponent(expr.right))
            return _ARITH[expr.op](left, self.run(expr.right))
        if isinstance(expr, tree.Compare):
            operands = [self.run(o) for o in expr.operands]
            result = np.asarray(True)
            for i, op in enumerate(expr.ops):
                result = np.logical_and(result, _COMPARE[op](operands[i], operands[i + 1]))
            return result
        if isinstance(expr, tree.BoolOp):
            func = np.logical_and if expr.op == "and" else np.logical_or
            return fold(func)([self.run(v) for v in expr.values])
        if isinstance(expr, tree.Not):
            return np.logical_not(self.run(expr.operand))
        if isinstance(expr, tree.Call):
            if expr.func in EPISODE_FUNCTIONS:
                arg = expr.args[0]
                name = arg.id if isinstance(arg, tree.Name) else ""
                table = self.initial if expr.func == "initial" else self.final
                return self.lookup(table, name, expr)
            apply = FUNCTIONS[expr.func].apply
            if apply is None:  # pragma: no cover - only initial() has no interpreter
                raise TypeError(f"no interpreter for {expr.func}()")
            return apply([self.run(a) for a in expr.args])
        if isinstance(expr, tree.IfExp):
            return np.where(self.run(expr.test), self.run(expr.body), self.run(expr.orelse))
        raise TypeError(f"not an expression node: {type(expr).__name__}")
