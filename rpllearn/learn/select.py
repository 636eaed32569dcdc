"""Experience selection: a learning problem's `selection` compiled to SQL.

Filters (`where`) are expressions of the spec language over the abstraction's elements,
lowered to SQL in SI units (columns are stored in declared units and scaled here).
"Most efficient experience per region of the abstract input space" keeps, in each cell
of a grid over the inputs, the row minimising the `by` element (the paper's "we select
the most efficient experiences").
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from rpllearn.compiler.ir import AbstractionIR, LearningProblemIR, ProjectIR
from rpllearn.errors import CompileError
from rpllearn.spec.expr import parse_expr, tree
from rpllearn.spec.units import parse_unit, si_factor

__all__ = ["expr_to_sql", "selection_sql"]

_PI = "pi()"


def _q(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _num(value: float) -> str:
    """A DOUBLE literal: DuckDB reads `0.1` as a DECIMAL (exact decimal arithmetic, which
    differs from the float64 the features were computed in and overflows in products);
    `0.1e0` is a DOUBLE, parsed to the same float64 `repr` round-trips."""
    if not math.isfinite(value):
        raise CompileError(f"non-finite constant {value} in a selection")
    text = repr(float(value))
    return text if "e" in text else text + "e0"


def expr_to_sql(expr: tree.Expr, columns: Mapping[str, str]) -> str:
    """SQL for an expression; `columns` maps each name to SQL of its SI value."""

    def go(e: tree.Expr) -> str:
        if isinstance(e, tree.Num):
            factor = 1.0 if e.unit is None else si_factor(parse_unit(e.unit))
            return _num(e.value * factor)
        if isinstance(e, tree.Name):
            if e.id not in columns:
                raise CompileError(f"'{e.id}' is not a column of the selection")
            return columns[e.id]
        if isinstance(e, tree.Unary):
            # The space keeps "-" from joining an operand's leading "-" into a "--" comment.
            return f"({e.op} {go(e.operand)})"
        if isinstance(e, tree.Binary):
            if e.op == "**":
                return f"power({go(e.left)}, {go(e.right)})"
            return f"({go(e.left)} {e.op} {go(e.right)})"
        if isinstance(e, tree.Compare):
            ops = [go(o) for o in e.operands]
            sql_op = {"==": "=", "!=": "<>"}
            parts = [f"({ops[i]} {sql_op.get(op, op)} {ops[i + 1]})" for i, op in enumerate(e.ops)]
            return "(" + " AND ".join(parts) + ")"
        if isinstance(e, tree.BoolOp):
            return "(" + f" {e.op.upper()} ".join(go(v) for v in e.values) + ")"
        if isinstance(e, tree.Not):
            return f"(NOT {go(e.operand)})"
        if isinstance(e, tree.IfExp):
            return f"(CASE WHEN {go(e.test)} THEN {go(e.body)} ELSE {go(e.orelse)} END)"
        if isinstance(e, tree.Call):
            a = [go(x) for x in e.args]
            simple = {
                "abs": "abs", "sqrt": "sqrt", "sin": "sin", "cos": "cos", "tan": "tan",
                "asin": "asin", "acos": "acos", "atan": "atan", "exp": "exp", "log": "ln",
                "sign": "sign", "atan2": "atan2", "min": "least", "max": "greatest",
            }  # fmt: skip
            if e.func in simple:
                return f"{simple[e.func]}({', '.join(a)})"
            if e.func == "hypot":
                return f"sqrt({a[0]} * {a[0]} + {a[1]} * {a[1]})"
            if e.func == "clip":
                return f"least(greatest({a[0]}, {a[1]}), {a[2]})"
            if e.func in ("angle_diff", "wrap_angle"):
                d = f"({a[0]} - {a[1]})" if e.func == "angle_diff" else a[0]
                return f"({d} - 2 * {_PI} * floor(({d} + {_PI}) / (2 * {_PI})))"
            raise CompileError(f"{e.func}() cannot be used in a selection")
        raise CompileError(f"unsupported expression node {type(e).__name__}")

    return go(expr)


def _si_column(ab: AbstractionIR, name: str, alias: str = "") -> str:
    e = ab.element(name)
    col = f"{alias}{_q(name)}"
    return col if e.si_factor == 1.0 else f"({col} * {_num(e.si_factor)})"


def selection_sql(ir: ProjectIR, problem: LearningProblemIR) -> tuple[str, list[object]]:
    """The query selecting a problem's training rows: inputs, then outputs, then keep."""
    cls = ir.experience_class(problem.experience_class)
    ab = cls.abstraction(problem.abstraction)
    table = _q(cls.abstract_table(ab.name))
    elements = [e.name for e in ab.elements]
    cols = ", ".join(f"a.{_q(n)}" for n in elements)
    where = [
        "e.status = 'succeeded'",
        "e.informative",
        "r.experience_class = ?",
        f"r.distribution IN ({', '.join('?' for _ in problem.distributions)})",
    ]
    params: list[object] = [cls.name, *problem.distributions]
    sel = problem.selection
    if sel.where is not None:
        columns = {n: _si_column(ab, n, "a.") for n in elements}
        where.append(expr_to_sql(parse_expr(sel.where.source), columns))
    base = (
        f"SELECT a.episode_id, a.step, {cols} FROM {table} a "
        "JOIN episodes e USING (episode_id) JOIN runs r USING (run_id) "
        f"WHERE {' AND '.join(where)}"
    )
    out_cols = ", ".join(_q(n) for n in elements)
    if sel.by is None:
        return f"SELECT {out_cols} FROM ({base}) ORDER BY episode_id, step", params
    cells = ", ".join(
        f"floor({_si_column(ab, name)} / {_num(size)})" for name, size in sel.cells_si
    )
    ranked = (
        f"SELECT *, row_number() OVER (PARTITION BY {cells} "
        f"ORDER BY {_si_column(ab, sel.by)}, episode_id, step) AS _rank FROM ({base})"
    )
    return f"SELECT {out_cols} FROM ({ranked}) WHERE _rank = 1 ORDER BY episode_id, step", params
