"""Lowering to DuckDB SQL: the text a view or a query computes a checked expression with.

The SQL computes what the generated numpy code computes, operation for operation: the
same float64 arithmetic in the same order, numpy's treatment of nan (a comparison with
nan is false, except ``!=``; ``min``, ``max``, ``clip`` and ``sign`` propagate it, where
DuckDB orders nan above every number), numpy's choice between 0 and -0 on a tie of
``min``, ``max`` and ``clip`` (which decides ``atan2``'s 0 or 180 deg), and the runtime
library's ``wrap_angle`` and ``min_travel_time``. Functions of more than one SQL call
are the macros of :data:`MACROS`, which every episode database holds. On the machines we
measured, libm and numpy round every function alike, so the results are the same bits,
with one exception: DuckDB has no ``hypot``, and ``sqrt(a*a + b*b)`` rounds differently
from libm's ``hypot`` in about one result of six, by one unit in the last place.

Nothing here evaluates anything; the same input always gives the same string.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Final

from rpllearn.errors import ExprError
from rpllearn.spec.expr import tree
from rpllearn.spec.expr.dimensions import const_exponent
from rpllearn.spec.expr.emit import episode_key, si_value
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS
from rpllearn.spec.expr.kernels import nest, np_call
from rpllearn.spec.expr.walk import final_names_used, initial_names_used, names_used

__all__ = ["MACROS", "NAN", "emit_sql", "sql_number", "sql_quote", "sql_text"]


def sql_number(value: float) -> str:
    """A DOUBLE literal of a finite float: DuckDB reads ``0.1`` as a DECIMAL (exact decimal
    arithmetic, not float64's); ``0.1e0`` is a DOUBLE of the float64 ``repr`` round-trips."""
    if not math.isfinite(value):
        raise ValueError(f"not a finite number: {value}")
    text = repr(float(value))
    body = text if "e" in text else text + "e0"
    return f"({body})" if body.startswith("-") else body


def sql_quote(name: str) -> str:
    """A quoted SQL identifier."""
    return '"' + name.replace('"', '""') + '"'


def sql_text(text: str) -> str:
    """A SQL string literal."""
    return "'" + text.replace("'", "''") + "'"


#: Not a number, as SQL.
NAN: Final = "CAST('NaN' AS DOUBLE)"
_INF = "CAST('Infinity' AS DOUBLE)"
# The constants of rpllearn.angles, computed as it computes them.
_PI_SQL, _TWO_PI_SQL, _INV_SQL = (
    sql_number(v) for v in (math.pi, 2.0 * math.pi, 1.0 / (2.0 * math.pi))
)


def _nan_false(op: str) -> str:
    return f"(a {op} b AND NOT isnan(a) AND NOT isnan(b))"


#: The macros the lowered SQL calls (name, parameters, body), in an order in which each
#: body calls only macros defined before it.
MACROS: Final[tuple[tuple[str, str, str], ...]] = (
    # Comparisons as numpy makes them: false when either side is nan, except !=.
    ("rpllearn_lt", "a, b", _nan_false("<")),
    ("rpllearn_le", "a, b", _nan_false("<=")),
    ("rpllearn_gt", "a, b", _nan_false(">")),
    ("rpllearn_ge", "a, b", _nan_false(">=")),
    ("rpllearn_eq", "a, b", _nan_false("=")),
    ("rpllearn_ne", "a, b", "(a <> b OR isnan(a) OR isnan(b))"),
    # numpy's minimum, maximum and sign propagate nan.
    # On a tie (0 and -0) numpy's minimum and maximum give their second argument.
    (
        "rpllearn_min",
        "a, b",
        f"(CASE WHEN isnan(a) OR isnan(b) THEN {NAN} WHEN a < b THEN a ELSE b END)",
    ),
    (
        "rpllearn_max",
        "a, b",
        f"(CASE WHEN isnan(a) OR isnan(b) THEN {NAN} WHEN a > b THEN a ELSE b END)",
    ),
    # numpy's clip with constant bounds keeps x on a tie with a bound (with array bounds it
    # is minimum(maximum(x, lo), hi)).
    ("rpllearn_at_least", "x, lo", "(CASE WHEN x >= lo THEN x ELSE lo END)"),
    (
        "rpllearn_clip_constant",
        "x, lo, hi",
        f"(CASE WHEN isnan(x) OR isnan(lo) OR isnan(hi) THEN {NAN} "
        "WHEN rpllearn_at_least(x, lo) <= hi THEN rpllearn_at_least(x, lo) ELSE hi END)",
    ),
    ("rpllearn_sign", "a", "(CASE WHEN isnan(a) THEN a ELSE CAST(sign(a) AS DOUBLE) END)"),
    # hypot: infinite if either is, nan if either is; the squares where they neither
    # overflow nor underflow, else scaled by the larger magnitude.
    (
        "rpllearn_hypot",
        "a, b",
        f"(CASE WHEN isinf(a) OR isinf(b) THEN {_INF} WHEN isnan(a) OR isnan(b) THEN {NAN} "
        "WHEN greatest(abs(a), abs(b)) = 0 THEN 0.0e0 "
        "WHEN greatest(abs(a), abs(b)) < 1e150 AND greatest(abs(a), abs(b)) > 1e-150 "
        "THEN sqrt(a * a + b * b) "
        "ELSE greatest(abs(a), abs(b)) * sqrt(1.0e0 + (least(abs(a), abs(b)) / "
        "greatest(abs(a), abs(b))) * (least(abs(a), abs(b)) / greatest(abs(a), abs(b)))) END)",
    ),
    # wrap_angle (rpllearn.angles.wrap_angle): theta - 2 pi floor((theta + pi) / 2 pi),
    # then the fix-ups at the interval ends, in the same order.
    (
        "rpllearn_wrap_raw",
        "a",
        f"(a - floor((a + {_PI_SQL}) * {_INV_SQL}) * {_TWO_PI_SQL})",
    ),
    (
        "rpllearn_wrap_low",
        "w",
        f"(CASE WHEN rpllearn_lt(w, -{_PI_SQL}) THEN w + {_TWO_PI_SQL} ELSE w END)",
    ),
    (
        "rpllearn_wrap_high",
        "w",
        f"(CASE WHEN rpllearn_ge(w, {_PI_SQL}) THEN w - {_TWO_PI_SQL} ELSE w END)",
    ),
    ("rpllearn_wrap_angle", "a", "rpllearn_wrap_high(rpllearn_wrap_low(rpllearn_wrap_raw(a)))"),
    # min_travel_time (rpllearn.planlib.min_travel_time), for x = max(d, 0) and the
    # clipped speed u.
    (
        "rpllearn_travel_xu",
        "x, u, top, acc",
        "(CASE WHEN rpllearn_gt(top, 0.0e0) AND rpllearn_gt(acc, 0.0e0) THEN "
        "CASE WHEN rpllearn_ge(x, (top - u) * (top + u) / (2.0e0 * acc)) "
        "THEN (top - u) / acc + (x - (top - u) * (top + u) / (2.0e0 * acc)) / top "
        "ELSE 2.0e0 * x / (CASE WHEN sqrt(rpllearn_max(u * u + 2.0e0 * acc * x, 0.0e0)) + u = 0 "
        "THEN 1.0e0 ELSE sqrt(rpllearn_max(u * u + 2.0e0 * acc * x, 0.0e0)) + u END) END "
        f"ELSE {NAN} END)",
    ),
    (
        "rpllearn_min_travel_time",
        "d, v0, top, acc",
        "rpllearn_travel_xu(rpllearn_max(d, 0.0e0), "
        "rpllearn_min(rpllearn_max(v0, 0.0e0), top), top, acc)",
    ),
)


#: How each function of the expression language is computed in SQL.
_FUNCTIONS: Final[Mapping[str, Callable[[Sequence[str]], str]]] = {
    "abs": np_call("abs"),
    "sqrt": np_call("sqrt"),
    "hypot": np_call("rpllearn_hypot"),
    "atan2": np_call("atan2"),
    "sin": np_call("sin"),
    "cos": np_call("cos"),
    "tan": np_call("tan"),
    "asin": np_call("asin"),
    "acos": np_call("acos"),
    "atan": np_call("atan"),
    "exp": np_call("exp"),
    "log": np_call("ln"),
    "min": nest("rpllearn_min"),
    "max": nest("rpllearn_max"),
    "clip": lambda a: f"rpllearn_min(rpllearn_max({a[0]}, {a[1]}), {a[2]})",  # array bounds
    "sign": np_call("rpllearn_sign"),
    "angle_diff": lambda a: f"rpllearn_wrap_angle(({a[0]} - {a[1]}))",
    "wrap_angle": np_call("rpllearn_wrap_angle"),
    "min_travel_time": np_call("rpllearn_min_travel_time"),
}
if set(_FUNCTIONS) != set(FUNCTIONS) - EPISODE_FUNCTIONS:  # pragma: no cover - a new function
    raise ImportError("every function of the expression language needs a SQL lowering")

_COMPARE: Final = {
    "<": "rpllearn_lt",
    "<=": "rpllearn_le",
    ">": "rpllearn_gt",
    ">=": "rpllearn_ge",
    "==": "rpllearn_eq",
    "!=": "rpllearn_ne",
}


def _power(base: str, exponent: float) -> str:
    """``np.power(base, k)`` for a constant ``k``: numpy takes the exact shortcuts for
    these exponents, libm's ``pow`` for the others."""
    if exponent == 2.0:
        return f"({base} * {base})"
    if exponent == 0.5:
        return f"sqrt({base})"
    if exponent == -1.0:
        return f"(1.0e0 / {base})"
    if exponent == 1.0:
        return f"(+ {base})"
    if exponent == 0.0:
        return "1.0e0"
    return f"pow({base}, {sql_number(exponent)})"


def _constant(expr: tree.Expr) -> bool:
    """Whether an expression reads nothing: numpy computes it as a scalar, not an array."""
    return not (names_used(expr) or initial_names_used(expr) or final_names_used(expr))


def emit_sql(expr: tree.Expr, columns: Mapping[str, str]) -> str:
    """SQL of a checked expression in SI units; `columns` maps each name it reads (and
    ``initial(x)``, ``final(x)``) to the SQL of its SI value. E107 for a name without one."""

    def column(key: str, node: tree.Node) -> str:
        target = columns.get(key)
        if target is None:
            raise ExprError("E107", f"no column for '{key}'", node.offset, node.length)
        return target

    def go(e: tree.Expr) -> str:
        if isinstance(e, tree.Num):
            return sql_number(si_value(e))
        if isinstance(e, tree.Name):
            return column(e.id, e)
        if isinstance(e, tree.Unary):
            # The space keeps "-" from joining an operand's leading "-" into a "--" comment.
            return f"({e.op} {go(e.operand)})"
        if isinstance(e, tree.Binary):
            if e.op == "**":
                return _power(go(e.left), const_exponent(e.right))
            return f"({go(e.left)} {e.op} {go(e.right)})"
        if isinstance(e, tree.Compare):
            ops = [go(o) for o in e.operands]
            parts = [f"{_COMPARE[op]}({ops[i]}, {ops[i + 1]})" for i, op in enumerate(e.ops)]
            return parts[0] if len(parts) == 1 else "(" + " AND ".join(parts) + ")"
        if isinstance(e, tree.BoolOp):
            return "(" + f" {e.op.upper()} ".join(go(v) for v in e.values) + ")"
        if isinstance(e, tree.Not):
            return f"(NOT {go(e.operand)})"
        if isinstance(e, tree.IfExp):
            return f"(CASE WHEN {go(e.test)} THEN {go(e.body)} ELSE {go(e.orelse)} END)"
        if isinstance(e, tree.Call):
            if e.func in EPISODE_FUNCTIONS:
                return column(episode_key(e), e)
            args = [go(a) for a in e.args]
            if e.func == "clip" and all(_constant(a) for a in e.args[1:]):
                return f"rpllearn_clip_constant({', '.join(args)})"
            return _FUNCTIONS[e.func](args)
        raise TypeError(f"not an expression node: {type(e).__name__}")

    return go(expr)
