"""The SQL lowering of expressions computes what the numpy lowering computes.

The abstract experiences are views whose columns `rpllearn.spec.expr.sql` lowers from the
spec's expressions; the generated numpy code lowers the same expressions with
`emit_numpy`. Both run here over the same float64 values, hostile ones included (nan,
infinities, signed zeros, huge and tiny numbers), and must agree bit for bit (nan for nan),
except `hypot`, which DuckDB lacks: there they agree within one unit in the last place.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import duckdb
import numpy as np
import pyarrow as pa
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rpllearn.compiler.views import macro_ddl
from rpllearn.errors import ExprError
from rpllearn.spec.expr import (
    FUNCTIONS,
    Expr,
    check_expr,
    emit_numpy,
    final_names_used,
    initial_names_used,
    names_used,
    parse_expr,
)
from rpllearn.spec.expr.sql import MACROS, emit_sql, sql_number
from tests.spec.test_expr import ENV, NAMES, REPRESENTATIVE, compile_emitted, expression_strategy

_con = duckdb.connect()
for _macro in macro_ddl():
    _con.execute(_macro)

HOSTILE = [
    0.0, -0.0, 1.0, -1.0, 0.5, math.pi, -math.pi, 2 * math.pi, 1e-310, -1e-310, 1e-200,
    1e200, -1e200, 1.7e308, math.inf, -math.inf, math.nan, 3.0, -7.25, 100.0,
]  # fmt: skip


def _names(expr: Expr) -> dict[str, str]:
    """Every name the expression reads, spelled as a numpy lowering reads it."""
    names = {n: f"v[{n!r}]" for n in names_used(expr)}
    names.update({f"initial({n})": f"v0[{n!r}]" for n in initial_names_used(expr)})
    names.update({f"final({n})": f"v[{('final_' + n)!r}]" for n in final_names_used(expr)})
    return names


def _columns(expr: Expr) -> dict[str, str]:
    """The same names as columns of the table the SQL reads."""
    cols = {n: f'"{n}"' for n in names_used(expr)}
    cols.update({f"initial({n})": f'"initial_{n}"' for n in initial_names_used(expr)})
    cols.update({f"final({n})": f'"final_{n}"' for n in final_names_used(expr)})
    return cols


def _both(expr: Expr, values: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The expression over `values` (name -> array; `initial_x`, `final_x` for initial(x)
    and final(x)), by the numpy lowering and by the SQL one."""
    check_expr(expr, ENV)
    fn = compile_emitted(emit_numpy(expr, ENV, _names(expr)))
    v = {k: np.asarray(a, np.float64) for k, a in values.items()}
    initial = {k[len("initial_") :]: a for k, a in v.items() if k.startswith("initial_")}
    n = len(next(iter(v.values())))
    with np.errstate(all="ignore"):
        numpy_value = np.broadcast_to(np.asarray(fn(v, initial)), (n,))
    table = pa.table({**{k: pa.array(a) for k, a in v.items()}, "_i": pa.array(np.arange(n))})
    _con.register("t", table)
    try:
        rows = _con.execute(f"SELECT {emit_sql(expr, _columns(expr))} FROM t ORDER BY _i")
        sql_value = np.array([r[0] for r in rows.fetchall()])
    finally:
        _con.unregister("t")
    return numpy_value, sql_value


def _values(expr: Expr, column: np.ndarray) -> dict[str, np.ndarray]:
    """Every name (and initial, final value) the expression reads, from `column` rolled."""
    keys = [*names_used(expr)]
    keys += [f"initial_{n}" for n in initial_names_used(expr)]
    keys += [f"final_{n}" for n in final_names_used(expr)]
    return {k: np.roll(column, 3 * i) for i, k in enumerate(keys)} or {"_": column}


def _assert_bits(numpy_value: np.ndarray, sql_value: np.ndarray, source: str) -> None:
    if numpy_value.dtype == np.bool_:
        np.testing.assert_array_equal(sql_value.astype(np.bool_), numpy_value, err_msg=source)
        return
    got = sql_value.astype(np.float64)
    np.testing.assert_array_equal(got, numpy_value, err_msg=source)  # nan equals nan here
    numbers = ~np.isnan(numpy_value)  # and the sign of every zero
    np.testing.assert_array_equal(
        np.signbit(got[numbers]), np.signbit(numpy_value[numbers]), err_msg=source
    )


def _assert_ulp(numpy_value: np.ndarray, sql_value: np.ndarray, source: str) -> None:
    got = sql_value.astype(np.float64)
    finite = np.isfinite(numpy_value)
    np.testing.assert_array_equal(got[~finite], numpy_value[~finite], err_msg=source)
    want = numpy_value[finite]
    with np.errstate(over="ignore"):  # the spacing of the largest double is infinite
        ulp = np.spacing(np.abs(want))
    assert np.all(np.abs(got[finite] - want) <= ulp), source


def test_every_function_has_a_sql_lowering_and_macros_are_defined_in_order() -> None:
    for name, fdef in FUNCTIONS.items():
        example = parse_expr(fdef.example)
        assert emit_sql(example, {**_columns(example), "t_start": "0.0e0"}), name
    defined: set[str] = set()
    for name, _, body in MACROS:
        called = {m for m, _, _ in MACROS if f"{m}(" in body}
        assert called <= defined, f"{name} calls {called - defined} before it is defined"
        defined.add(name)


@pytest.mark.parametrize("source", [f.example for f in FUNCTIONS.values()], ids=list(FUNCTIONS))
def test_each_function_on_hostile_values_agrees_with_numpy(source: str) -> None:
    expr = parse_expr(source)
    column = np.array(HOSTILE * 3)
    numpy_value, sql_value = _both(expr, _values(expr, column))
    (_assert_ulp if "hypot" in source else _assert_bits)(numpy_value, sql_value, source)


@pytest.mark.parametrize("source", [s for s, _ in REPRESENTATIVE])
def test_representative_expressions_agree_with_numpy_bit_for_bit(source: str) -> None:
    expr = parse_expr(source)
    column = np.concatenate([HOSTILE, np.random.default_rng(5).uniform(-40.0, 40.0, 200)])
    numpy_value, sql_value = _both(expr, _values(expr, column))
    (_assert_ulp if "hypot" in source else _assert_bits)(numpy_value, sql_value, source)


def _angles_and_conditions(lengths: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    """Expressions in metres over the lengths, through angles, powers and conditions."""
    pair = st.tuples(lengths, lengths)
    return st.one_of(
        lengths,
        pair.map(lambda p: f"angle_diff(atan2({p[0]}, {p[1]}), theta) * 1 m/rad"),
        lengths.map(lambda a: f"wrap_angle(theta + {a} / 1 m * 1 rad) * 1 m/rad"),
        lengths.map(lambda a: f"sin(theta) * {a} + cos(phi) * x"),
        lengths.map(lambda a: f"({a}) ** 2 / (1 m) + ({a}) ** 3 / (1 m**2)"),
        pair.map(lambda p: f"(x if ({p[0]} > y and not ({p[1]} == d)) or y != x else y)"),
        pair.map(lambda p: f"sign({p[0]}) * max({p[1]}, -{p[0]}, 2 m)"),
        lengths.map(lambda a: f"min_travel_time({a}, v_trans, 1.2 m/s, 1.5 m/s**2) * 1 m/s"),
    )


def _no_hypot() -> st.SearchStrategy[str]:
    return expression_strategy().filter(lambda s: "hypot" not in s)


_hostile = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(HOSTILE)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    source=_angles_and_conditions(_no_hypot()),
    data=hnp.arrays(np.float64, st.integers(1, 12), elements=_hostile),
)
def test_random_expressions_agree_with_numpy_bit_for_bit(source: str, data: np.ndarray) -> None:
    try:
        expr = parse_expr(source)
        check_expr(expr, ENV)
    except ExprError as exc:
        assert exc.code == "E102"  # valid, only possibly too deep
        return
    numpy_value, sql_value = _both(expr, _values(expr, data))
    _assert_bits(numpy_value, sql_value, source)


@settings(max_examples=80, deadline=None)
@given(
    a=hnp.arrays(np.float64, 8, elements=_hostile), b=hnp.arrays(np.float64, 8, elements=_hostile)
)
def test_hypot_is_within_one_unit_in_the_last_place_and_alike_where_not_finite(
    a: np.ndarray, b: np.ndarray
) -> None:
    expr = parse_expr("hypot(x, y)")
    numpy_value, sql_value = _both(expr, {"x": a, "y": b})
    _assert_ulp(numpy_value, sql_value, "hypot(x, y)")


def test_literals_are_doubles_and_names_without_a_column_are_located() -> None:
    assert sql_number(0.1) == "0.1e0" and sql_number(-2.5) == "(-2.5e0)"
    assert _con.execute(f"SELECT typeof({sql_number(0.1)})").fetchall() == [("DOUBLE",)]
    expr = parse_expr("x + 2 m")
    with pytest.raises(ExprError) as info:
        emit_sql(expr, {})
    assert info.value.code == "E107" and "'x'" in info.value.message
    assert NAMES  # the environment the expressions are checked in


@pytest.mark.parametrize("source", ["x ** 2", "x ** 3", "x ** 0.5", "x ** -1", "x ** 1", "x ** 0"])
def test_powers_take_numpys_shortcuts(source: str) -> None:
    # numpy squares, roots and inverts without pow(), which rounds some squares otherwise
    expr = parse_expr(source)
    column = np.concatenate([HOSTILE, np.random.default_rng(6).uniform(-10.0, 10.0, 20_000)])
    numpy_value, sql_value = _both(expr, {"x": column})
    _assert_bits(numpy_value, sql_value, source)


TIES = [
    "max(x, y)", "min(x, y, d)", "max(x, 0 m)", "min(0 m, x)", "clip(x, y, d)",
    "clip(x, -0 m, 0 m)", "clip(x, 0 m, 1 m)", "clip(x, y, 0 m)", "clip(x, -1 m, y)",
    "atan2(0 m, max(0 m, -x))",
]  # fmt: skip


@pytest.mark.parametrize("source", TIES)
def test_ties_of_zeros_give_numpys_signs(source: str) -> None:
    """numpy's minimum and maximum give the second argument on a tie (0 and -0), its clip
    with constant bounds keeps x: the sign of a zero decides atan2's 0 or 180 deg."""
    expr = parse_expr(source)
    grid = np.array([-0.0, 0.0, -1.0, 1.0, math.nan, -math.inf, math.inf])
    x, y, d = (a.ravel() for a in np.meshgrid(grid, grid, grid, indexing="ij"))
    values = {"x": x, "y": y, "d": d}
    numpy_value, sql_value = _both(expr, {k: v for k, v in values.items() if k in names_used(expr)})
    _assert_bits(numpy_value, sql_value, source)
