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

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.ir import AbstractionIR, LearningProblemIR, ProjectIR
from rpllearn.errors import CompileError
from rpllearn.spec.expr import names_used, parse_expr, tree
from rpllearn.spec.expr.sql import emit_sql, sql_number
from rpllearn.spec.expr.sql import sql_quote as _q

__all__ = ["expr_to_sql", "selection_sql"]


def _num(value: float) -> str:
    """A DOUBLE literal (`rpllearn.spec.expr.sql.sql_number`)."""
    if not math.isfinite(value):
        raise CompileError(f"non-finite constant {value} in a selection")
    return sql_number(value)


def expr_to_sql(expr: tree.Expr, columns: Mapping[str, str]) -> str:
    """SQL for an expression, as numpy computes it (`rpllearn.spec.expr.sql`); `columns`
    maps each name to SQL of its SI value."""
    for name in names_used(expr):
        if name not in columns:
            raise CompileError(f"'{name}' is not a column of the selection")
    return emit_sql(expr, columns)


def _si_column(ab: AbstractionIR, name: str, alias: str = "") -> str:
    e = ab.element(name)
    col = f"{alias}{_q(name)}"
    return col if e.si_factor == 1.0 else f"({col} * {_num(e.si_factor)})"


def selection_sql(
    ir: ProjectIR, problem: LearningProblemIR, rows_from: str | None = None
) -> tuple[str, list[object]]:
    """The query selecting a problem's training rows: inputs, then outputs, then keep.

    The rows are the abstraction's as these specs compute them from the raw steps (not the
    database's view, which is that of the specs of the last run stored), unless `rows_from`
    names a table of them."""
    cls = ir.experience_class(problem.experience_class)
    ab = cls.abstraction(problem.abstraction)
    name = cls.abstract_table(ab.name)
    table = rows_from or next(t for t in tables(ir) if t.name == name).source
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
