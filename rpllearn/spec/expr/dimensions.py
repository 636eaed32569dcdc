"""Dimension checking: whether an expression is a condition or a quantity, and in which unit.

Follows pint, so an angle is compatible with a plain number (the radian is dimensionless) but
never with a length or a time.
"""

from __future__ import annotations

import difflib
import math
from fractions import Fraction
from typing import Final

import pint

from rpllearn.errors import ExprError
from rpllearn.spec.expr import tree
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS, check_arity
from rpllearn.spec.expr.limits import MAX_EXPONENT, MAX_EXPONENT_DENOMINATOR
from rpllearn.spec.expr.rules import as_unit, describe, in_text, need_compatible, unit_error
from rpllearn.spec.units import UnitEnv, dimensionless, is_compatible, parse_unit

__all__ = ["check_condition", "check_expr", "check_quantity", "const_exponent"]


_BOOL: Final = tree.ExprType(True, None)


def check_expr(expr: tree.Expr, env: UnitEnv) -> tree.ExprType:
    """Dimension-check ``expr``; ``env`` maps every visible name to its unit.

    Returns whether the expression is a condition or a quantity, and the quantity's unit.
    Raises :class:`ExprError` (E105-E111) at the offending node.
    """
    return _Checker(env).check(expr)


def check_condition(expr: tree.Expr, env: UnitEnv) -> tree.ExprType:
    """Like :func:`check_expr`, and the expression must be a condition (E110 otherwise)."""
    return _Checker(env).condition(expr, expr)


def check_quantity(
    expr: tree.Expr, env: UnitEnv, expected: pint.Unit | None = None
) -> tree.ExprType:
    """Like :func:`check_expr`; the expression must be a quantity compatible with ``expected``."""
    typ = check_expr(expr, env)
    if typ.is_bool or typ.unit is None:
        raise ExprError(
            "E110", f"expected a quantity, got a condition{in_text(expr)}", expr.offset, expr.length
        )
    if expected is not None and not is_compatible(typ.unit, expected):
        raise unit_error(
            expr,
            f"unit {describe(typ.unit)} is not compatible with expected "
            f"{describe(expected)}{in_text(expr)}",
        )
    return typ


class _Checker:
    """Types of each node over one environment, raising at the first node that does not fit."""

    def __init__(self, env: UnitEnv) -> None:
        self.env = env

    def quantity(self, expr: tree.Expr, context: tree.Node) -> pint.Unit:
        typ = self.check(expr)
        if typ.is_bool or typ.unit is None:
            raise ExprError(
                "E110",
                f"a condition cannot be used as a quantity{in_text(context)}",
                expr.offset,
                expr.length,
            )
        return typ.unit

    def condition(self, expr: tree.Expr, context: tree.Node) -> tree.ExprType:
        typ = self.check(expr)
        if not typ.is_bool:
            unit = typ.unit if typ.unit is not None else dimensionless
            raise ExprError(
                "E110",
                f"expected a condition, got a quantity of unit {describe(unit)}{in_text(context)}",
                expr.offset,
                expr.length,
            )
        return typ

    def check(self, expr: tree.Expr) -> tree.ExprType:
        if isinstance(expr, tree.Num):
            if expr.unit is None:
                return tree.ExprType(False, dimensionless)
            try:
                return tree.ExprType(False, parse_unit(expr.unit))
            except ExprError as exc:
                raise ExprError("E109", exc.message, expr.offset, expr.length) from None
        if isinstance(expr, tree.Name):
            return tree.ExprType(False, self.name(expr))
        if isinstance(expr, tree.Unary):
            return tree.ExprType(False, self.quantity(expr.operand, expr))
        if isinstance(expr, tree.Binary):
            return tree.ExprType(False, self.binary(expr))
        if isinstance(expr, tree.Compare):
            units = [self.quantity(o, expr) for o in expr.operands]
            for i in range(1, len(units)):
                need_compatible(units[i], units[i - 1], expr.operands[i], in_text(expr))
            return _BOOL
        if isinstance(expr, tree.BoolOp):
            for value in expr.values:
                self.condition(value, expr)
            return _BOOL
        if isinstance(expr, tree.Not):
            self.condition(expr.operand, expr)
            return _BOOL
        if isinstance(expr, tree.Call):
            return tree.ExprType(False, self.call(expr))
        if isinstance(expr, tree.IfExp):
            self.condition(expr.test, expr)
            body = self.check(expr.body)
            orelse = self.check(expr.orelse)
            if body.is_bool != orelse.is_bool:
                raise ExprError(
                    "E110",
                    f"both branches must be conditions or both quantities{in_text(expr)}",
                    expr.orelse.offset,
                    expr.orelse.length,
                )
            if body.unit is not None and orelse.unit is not None:
                need_compatible(orelse.unit, body.unit, expr.orelse, in_text(expr))
            return body
        raise TypeError(f"not an expression node: {type(expr).__name__}")

    def name(self, expr: tree.Name) -> pint.Unit:
        unit = self.env.get(expr.id)
        if unit is not None:
            return unit
        if expr.id in FUNCTIONS:
            hint = f"; {expr.id} is a function, call it as {FUNCTIONS[expr.id].signature}"
        else:
            close = difflib.get_close_matches(expr.id, sorted(self.env), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ExprError("E107", f"unknown name '{expr.id}'{hint}", expr.offset, expr.length)

    def binary(self, expr: tree.Binary) -> pint.Unit:
        left = self.quantity(expr.left, expr)
        if expr.op == "**":
            exponent = const_exponent(expr.right)
            return as_unit(left**exponent)
        right = self.quantity(expr.right, expr)
        if expr.op in ("+", "-"):
            need_compatible(right, left, expr.right, in_text(expr))
            return left
        if expr.op == "*":
            return as_unit(left * right)
        if expr.op == "/":
            return as_unit(left / right)
        raise ExprError("E104", f"operator '{expr.op}' is not allowed", expr.offset, expr.length)

    def call(self, expr: tree.Call) -> pint.Unit:
        fdef = FUNCTIONS.get(expr.func)
        if fdef is None:
            raise ExprError("E105", f"unknown function '{expr.func}'", expr.offset, expr.length)
        check_arity(fdef, (expr.offset, expr.length), [(a.offset, a.length) for a in expr.args])
        if expr.func in EPISODE_FUNCTIONS and not isinstance(expr.args[0], tree.Name):
            arg = expr.args[0]
            raise ExprError(
                "E104", f"the argument of {expr.func}() must be a name", arg.offset, arg.length
            )
        units = [self.quantity(a, expr) for a in expr.args]
        return fdef.unit_rule(expr, units)


def const_exponent(expr: tree.Expr) -> float:
    """The value of a constant exponent (``2``, ``-1``, ``1/2``), or E111."""

    def value(node: tree.Expr) -> float:
        if isinstance(node, tree.Num) and node.unit is None:
            return node.value
        if isinstance(node, tree.Unary):
            inner = value(node.operand)
            return -inner if node.op == "-" else inner
        if isinstance(node, tree.Binary) and node.op == "/":
            num, den = value(node.left), value(node.right)
            if den == 0.0:
                raise ExprError("E111", "division by zero in an exponent", node.offset, node.length)
            return num / den
        raise ExprError(
            "E111",
            f"the exponent of '**' must be a constant plain number such as 2 or 1/2{in_text(node)}",
            node.offset,
            node.length,
        )

    exponent = value(expr)
    simple = math.isfinite(exponent) and abs(exponent) <= MAX_EXPONENT
    if simple:
        fraction = Fraction(exponent).limit_denominator(MAX_EXPONENT_DENOMINATOR)
        simple = abs(float(fraction) - exponent) <= 1e-9
    if not simple:
        raise ExprError(
            "E111",
            f"exponent {exponent:g} is not allowed; use an integer or a simple fraction "
            f"with absolute value at most {MAX_EXPONENT}",
            expr.offset,
            expr.length,
        )
    return float(Fraction(exponent).limit_denominator(MAX_EXPONENT_DENOMINATOR))
