"""Tests of rpllearn.spec.expr: parsing, error locations, dimension checks and lowering."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rpllearn import planlib
from rpllearn.errors import ExprError
from rpllearn.spec.expr import (
    FUNCTIONS,
    MAX_EXPR_LENGTH,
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
    check_condition,
    check_expr,
    check_quantity,
    emit_numpy,
    evaluate,
    final_names_used,
    initial_names_used,
    names_used,
    parse_expr,
)
from rpllearn.spec.units import dimensionless, parse_unit, radian

ENV = {
    "x": parse_unit("m"),
    "y": parse_unit("m"),
    "d": parse_unit("cm"),
    "theta": parse_unit("deg"),
    "theta_end": parse_unit("deg"),
    "phi": parse_unit("deg"),
    "t": parse_unit("s"),
    "t_start": parse_unit("s"),
    "v_trans": parse_unit("m/s"),
    "c_trans": parse_unit("m/s"),
    "v_rot": parse_unit("deg/s"),
    "k": dimensionless,
    "é": parse_unit("m"),
}
NAMES = [n for n in ENV if n.isascii()]


def error(source: str, env: Mapping[str, Any] | None = None) -> ExprError:
    """The ExprError that parsing and checking ``source`` raises."""
    with pytest.raises(ExprError) as info:
        check_expr(parse_expr(source), ENV if env is None else env)
    return info.value


def pointed(source: str, exc: ExprError) -> str:
    """The text a caret line under ``source`` would underline."""
    return source[exc.offset : exc.offset + exc.length]


# --------------------------------------------------------------------------------------------
# Parsing


def test_tree_shapes() -> None:
    assert parse_expr("x + 1") == Binary("+", Name("x"), Num(1.0))
    assert parse_expr("-x") == Unary("-", Name("x"))
    assert parse_expr("0 m < x <= 5 m") == Compare(
        ("<", "<="), (Num(0.0, "m"), Name("x"), Num(5.0, "m"))
    )
    assert parse_expr("a and b or not c") == BoolOp(
        "or", (BoolOp("and", (Name("a"), Name("b"))), Not(Name("c")))
    )
    assert parse_expr("a if c else b") == IfExp(Name("c"), Name("a"), Name("b"))
    assert parse_expr("hypot(x, y)") == Call("hypot", (Name("x"), Name("y")))


def test_equality_ignores_spacing_but_offsets_are_kept() -> None:
    a, b = parse_expr("x+1"), parse_expr("x  +  1")
    assert a == b
    assert isinstance(b, Binary)
    assert (b.right.offset, b.right.length) == (6, 1)
    assert (b.offset, b.length, b.text) == (0, 7, "x  +  1")


@pytest.mark.parametrize(
    ("source", "value", "unit"),
    [
        ("5 s", 5.0, "s"),
        ("10s", 10.0, "s"),
        ("2 deg", 2.0, "deg"),
        ("0.6 m/s", 0.6, "m/s"),
        ("1 m/s**2", 1.0, "m/s**2"),
        ("5 deg/s", 5.0, "deg/s"),
        ("1.5e-3 m/s^2", 1.5e-3, "m/s^2"),
        (".5 rad", 0.5, "rad"),
        ("1_000 mm", 1000.0, "mm"),
        ("3", 3.0, None),
        # an inverse unit, written as everywhere else in a spec
        ("3 1/s", 3.0, "1/s"),
        ("0.5 1/m", 0.5, "1/m"),
        ("2 1/s**2", 2.0, "1/s**2"),
    ],
)
def test_quantity_literals(source: str, value: float, unit: str | None) -> None:
    assert parse_expr(source) == Num(value, unit)


def test_an_inverse_unit_literal_is_a_rate_in_a_product() -> None:
    env = {"d": parse_unit("m")}
    typ = check_expr(parse_expr("3 1/s * d"), env)
    assert typ.unit is not None and typ.unit.dimensionality == parse_unit("m/s").dimensionality
    # `1` alone after a number is no unit: two numbers side by side are still an error
    with pytest.raises(ExprError) as info:
        parse_expr("3 1")
    assert info.value.code == "E103"


def test_literal_offsets_point_into_the_original() -> None:
    source = "x > 2 deg and t - t_start > 10s"
    expr = parse_expr(source)
    assert isinstance(expr, BoolOp)
    first, second = expr.values
    assert isinstance(first, Compare) and isinstance(second, Compare)
    assert pointed(source, _exc(first.operands[1])) == "2 deg"
    assert pointed(source, _exc(second.operands[1])) == "10s"


def _exc(node: Expr) -> ExprError:
    return ExprError("E000", "", node.offset, node.length)


def test_unit_is_the_run_without_spaces() -> None:
    # ``2 m / s`` is (2 m) divided by the name s.
    assert parse_expr("2 m / s") == Binary("/", Num(2.0, "m"), Name("s"))
    assert parse_expr("x**2 + 1 m**2") == Binary(
        "+", Binary("**", Name("x"), Num(2.0)), Num(1.0, "m**2")
    )


def test_keywords_are_never_units() -> None:
    assert parse_expr("1 if c else 2") == IfExp(Name("c"), Num(1.0), Num(2.0))
    assert parse_expr("x > 1 and y") == BoolOp(
        "and", (Compare((">",), (Name("x"), Num(1.0))), Name("y"))
    )
    assert parse_expr("1 m if c else 2 m") == IfExp(Name("c"), Num(1.0, "m"), Num(2.0, "m"))


def test_whitespace_and_newlines_keep_offsets() -> None:
    source = "x +\n\t2 foo"
    exc = error(source)
    assert exc.code == "E109"
    assert pointed(source, exc) == "foo"


def test_unicode_offsets_are_characters() -> None:
    source = "é + 2 foo"
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E109", "foo")
    source = "é + z"
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E107", "z")
    source = "éé + )"
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E103", ")")


@pytest.mark.parametrize("source", ["d < 16 in", "max(d, 2.5 in) > 1", "d < 1e1 in and d > 0"])
def test_inches_written_in_say_to_write_inch_and_point_at_it(source: str) -> None:
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E103", "in")
    assert "write the unit as 'inch'" in exc.message
    fixed = source.replace(" in", " inch")
    assert parse_expr(fixed).text == fixed


# Every error code, with the text its caret must underline.
ERRORS = [
    # E101 too long: points just past the limit.
    ("x" * (MAX_EXPR_LENGTH + 5), "E101", "x" * 5),
    # E102 too many nodes / too deep.
    ("(" * 51 + "x" + ")" * 51, "E102", "("),
    ("-" * 60 + "x", "E102", "-" * 9 + "x"),
    ("min(" + "x, " * 600 + "x)", "E102", "min(" + "x, " * 600 + "x)"),
    # E103 syntax.
    ("x +", "E103", ""),
    ("(x", "E103", "("),
    ("1 2", "E103", "2"),
    ("x if y", "E103", "x if y"),
    ("", "E103", ""),
    ("x\x00", "E103", "\x00"),
    ("x = 1", "E103", "="),
    # E104 not allowed.
    ("x.y", "E104", ".y"),
    ("().__class__.__bases__", "E104", ".__bases__"),
    ("a[0]", "E104", "[0]"),
    ("lambda: 1", "E104", "lambda: 1"),
    ("[i for i in x]", "E104", "[i for i in x]"),
    ("'str'", "E104", "'"),
    ("x + b'a'", "E104", "'"),
    ('f"{x}"', "E104", '"'),
    ("abs(*x)", "E104", "*x"),
    ("abs(x=1)", "E104", "x=1"),
    ("(y := 1)", "E104", "y := 1"),
    ("[x]", "E104", "[x]"),
    ("{x: 1}", "E104", "{x: 1}"),
    ("{x}", "E104", "{x}"),
    ("x, y", "E104", "x, y"),
    ("x is y", "E104", "is"),
    ("x is not y", "E104", "is not"),
    ("x in y", "E104", "in"),
    ("x not in y", "E104", "not in"),
    ("x & y", "E104", "&"),
    ("x | y", "E104", "|"),
    ("2 ^ 3", "E104", "^"),
    ("~x", "E104", "~"),
    ("x // y", "E104", "//"),
    ("x % y", "E104", "%"),
    ("x @ y", "E104", "@"),
    ("x << 1", "E104", "<<"),
    ("_x > 1", "E104", "_x"),
    ("__import__(x)", "E104", "__import__"),
    ("x.y(1)", "E104", ".y"),
    ("True", "E104", "True"),
    ("1j", "E104", "1j"),
    ("x # comment", "E104", "#"),
    ("initial(x + 1 m)", "E104", "x + 1 m"),
    # E105 unknown function.
    ("foo(x)", "E105", "foo"),
    ("hypto(x, y)", "E105", "hypto"),
    ("abs(x)(y)", "E104", "abs(x)(y)"),
    # E106 arity.
    ("hypot(x)", "E106", "hypot(x)"),
    ("abs(x, y)", "E106", "y"),
    ("min(x)", "E106", "min(x)"),
    ("initial(x, y)", "E106", "y"),
    ("clip(x, y)", "E106", "clip(x, y)"),
    # E107 unknown name.
    ("z > 1 m", "E107", "z"),
    ("xx > 1 m", "E107", "xx"),
    ("initial(z)", "E107", "z"),
    ("abs + 1", "E107", "abs"),
    # E108 units.
    ("x > 2 deg", "E108", "2 deg"),
    ("x + t", "E108", "t"),
    ("x > 0", "E108", "0"),
    ("hypot(x, t)", "E108", "t"),
    ("sin(x)", "E108", "x"),
    ("angle_diff(theta, x)", "E108", "x"),
    ("min(x, y, 1 s)", "E108", "1 s"),
    ("x if k > 0 else t", "E108", "t"),
    ("0 m < x < 5 s", "E108", "5 s"),
    ("v_rot > 5 deg", "E108", "5 deg"),
    # E109 unknown unit in a literal.
    ("5 foo", "E109", "foo"),
    ("t > 2 degC", "E109", "degC"),
    ("x > 3 m/foo", "E109", "m/foo"),
    ("x > 1 m**12", "E109", "m**12"),
    # E110 condition vs quantity.
    ("x and y", "E110", "x"),
    ("(x > 1 m) + 1 m", "E110", "x > 1 m"),
    ("not x", "E110", "x"),
    ("abs(x > y)", "E110", "x > y"),
    ("x if x else y", "E110", "x"),
    ("x if k > 0 else x > y", "E110", "x > y"),
    ("(x > y) < (x > y)", "E110", "x > y"),
    # E111 numbers and exponents.
    ("10**10000", "E111", "10000"),
    ("1e999", "E111", "1e999"),
    ("x > 1e999 m", "E111", "1e999 m"),
    ("x > 1e308 km", "E111", "1e308 km"),
    ("9**9**9", "E111", "9**9"),
    ("x ** y", "E111", "y"),
    ("x ** 0.3", "E111", "0.3"),
    ("x ** 2 m", "E111", "2 m"),
    ("k ** 9", "E111", "9"),
    ("1" * 400, "E111", "1" * 400),
]


@pytest.mark.parametrize(("source", "code", "token"), ERRORS)
def test_error_codes_and_locations(source: str, code: str, token: str) -> None:
    exc = error(source)
    assert exc.code == code, exc.message
    if token:
        assert pointed(source, exc) == token, exc.message
    else:
        # Missing input: the caret sits at the end of the text.
        assert exc.offset == len(source.rstrip())


def test_every_code_is_exercised() -> None:
    codes = {code for _, code, _ in ERRORS}
    assert codes == {f"E{n}" for n in range(101, 112)}


def test_messages() -> None:
    assert error("x > 2 deg").message == (
        "unit 'deg' (angle) is not compatible with 'm' (length) in 'x > 2 deg'"
    )
    assert "did you mean 'hypot'" in error("hypto(x, y)").message
    assert "did you mean 'x'" in error("xx > 1 m").message
    assert error("5 foo").message == "unknown unit 'foo'"
    assert "offset" in error("t > 2 degC").message
    assert error("hypot(x)").message == "hypot() takes 2 arguments, got 1: hypot(a, b)"
    assert "condition" in error("x and y").message


# --------------------------------------------------------------------------------------------
# Dimension checking


@pytest.mark.parametrize(
    ("source", "is_bool", "unit"),
    [
        ("hypot(x - initial(x), y - initial(y))", False, "m"),
        ("t - t_start > 10 s", True, None),
        ("abs(x) > 6 m or abs(y) > 4 m", True, None),
        ("angle_diff(theta, theta_end) >= 0 deg", True, None),
        ("phi < 0 deg", True, None),
        ("c_trans >= 0.6 m/s", True, None),
        ("x**2 + 1 m**2", False, "m**2"),
        ("x if x > y else y", False, "m"),
        ("x * t", False, "m*s"),
        ("x / t", False, "m/s"),
        ("sqrt(x * x)", False, "m"),
        ("x ** -2", False, "1/m**2"),
        ("atan2(y, x)", False, "rad"),
        ("sin(theta) * cos(phi)", False, "1"),
        ("asin(k)", False, "rad"),
        ("exp(k) + log(k)", False, "1"),
        ("min(x, d, 1 m)", False, "m"),
        ("max(x, y)", False, "m"),
        ("clip(v_trans, 0 m/s, 1 m/s)", False, "m/s"),
        ("sign(x)", False, "1"),
        ("wrap_angle(theta + 180 deg)", False, "rad"),
        ("x + d", False, "m"),
        ("d + x", False, "cm"),
        ("v_rot > 5 deg/s", True, None),
        ("not (x > y)", True, None),
        ("(x > y) if k > 0 else (x < y)", True, None),
        # pint semantics: an angle is compatible with a plain number (radians).
        ("theta > 1", True, None),
        ("sin(k)", False, "1"),
    ],
)
def test_check_expr(source: str, is_bool: bool, unit: str | None) -> None:
    typ = check_expr(parse_expr(source), ENV)
    assert typ.is_bool is is_bool
    if unit is None:
        assert typ.unit is None
    else:
        assert typ.unit == parse_unit(unit)


def test_fractional_exponent() -> None:
    typ = check_expr(parse_expr("x ** (1/2) + sqrt(y)"), ENV)
    assert typ.unit == parse_unit("m") ** 0.5


def test_check_condition_and_quantity() -> None:
    cond, quantity = parse_expr("x > y"), parse_expr("x - y")
    assert check_condition(cond, ENV).is_bool
    assert check_quantity(quantity, ENV, parse_unit("cm")).unit == parse_unit("m")
    assert check_quantity(quantity, ENV).unit == parse_unit("m")
    with pytest.raises(ExprError) as info:
        check_condition(quantity, ENV)
    assert info.value.code == "E110"
    assert "expected a condition" in info.value.message
    with pytest.raises(ExprError) as info:
        check_quantity(cond, ENV)
    assert info.value.code == "E110"
    with pytest.raises(ExprError) as info:
        check_quantity(quantity, ENV, parse_unit("deg"))
    assert (info.value.code, info.value.offset, info.value.length) == ("E108", 0, 5)


def test_angle_results_are_radians() -> None:
    assert check_expr(parse_expr("angle_diff(theta, theta_end)"), ENV).unit == radian


def test_function_table() -> None:
    expected = {
        "abs",
        "sqrt",
        "hypot",
        "atan2",
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "exp",
        "log",
        "min",
        "max",
        "clip",
        "sign",
        "angle_diff",
        "wrap_angle",
        "min_travel_time",
        "initial",
        "final",
    }
    assert set(FUNCTIONS) == expected
    assert FUNCTIONS["min"].max_args is None and FUNCTIONS["min"].min_args == 2
    assert (FUNCTIONS["clip"].min_args, FUNCTIONS["clip"].max_args) == (3, 3)


def test_every_function_has_units_and_an_example_that_checks() -> None:
    units = {
        "x": "m",
        "y": "m",
        "theta": "rad",
        "v_trans": "m/s",
        "v_rot": "rad/s",
        "c_trans": "m/s",
        "t": "s",
    }
    env = {k: parse_unit(u) for k, u in units.items()}
    for name, f in FUNCTIONS.items():
        assert f.units and f.example, name
        expr = parse_expr(f.example)
        check_expr(expr, env)  # raises on a unit error
        assert name in f.example


def test_final_reads_the_end_of_the_episode_like_initial_its_start() -> None:
    expr = parse_expr("final(x) - initial(x) + y")
    assert names_used(expr) == ("y",)
    assert initial_names_used(expr) == ("x",)
    assert final_names_used(expr) == ("x",)
    got = evaluate(expr, {"y": 1.0}, {"x": 2.0}, {"x": 5.0})
    assert float(got) == 4.0
    src = emit_numpy(
        expr,
        {"x": parse_unit("m"), "y": parse_unit("m")},
        {"x": "s.x", "y": "s.y", "initial(x)": "s0.x", "final(x)": "sf.x"},
    )
    assert "sf.x" in src and "s0.x" in src
    with pytest.raises(ExprError) as err:
        parse_expr("final(x + 1)")
    assert err.value.code == "E104"


def test_names_used() -> None:
    expr = parse_expr("hypot(x - initial(x), y - initial(y)) > d or t > x")
    assert names_used(expr) == ("x", "y", "d", "t")
    assert initial_names_used(expr) == ("x", "y")
    # Source order, also for if-else (body comes first in the text).
    assert names_used(parse_expr("y if t > t_start else x")) == ("y", "t", "t_start", "x")


# --------------------------------------------------------------------------------------------
# Lowering to numpy and the reference interpreter


def emitted_names(expr: Expr) -> dict[str, str]:
    names = {n: f"v[{n!r}]" for n in names_used(expr)}
    names.update({f"initial({n})": f"v0[{n!r}]" for n in initial_names_used(expr)})
    return names


def compile_emitted(source: str) -> Callable[[Mapping[str, Any], Mapping[str, Any]], Any]:
    """Turn emitted source into a function; only a test may do this."""
    code = compile(f"lambda v, v0: {source}", "<emitted>", "eval")
    fn: Callable[[Mapping[str, Any], Mapping[str, Any]], Any] = eval(
        code, {"np": np, "planlib": planlib}
    )
    return fn


def run_emitted(expr: Expr, values: Mapping[str, Any], initial: Mapping[str, Any]) -> Any:
    fn = compile_emitted(emit_numpy(expr, ENV, emitted_names(expr)))
    with np.errstate(all="ignore"):
        return fn(values, initial)


def assert_same(a: Any, b: Any) -> None:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == np.bool_ or b.dtype == np.bool_:
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, equal_nan=True)


def test_emitted_wrap_stays_in_range_agrees_with_remainder_and_reads_its_argument_once() -> None:
    values = {
        "theta": np.concatenate(
            [
                np.random.default_rng(3).uniform(-40.0, 40.0, 10_000),
                np.pi * np.arange(-9, 10),
                np.nextafter(np.pi * np.arange(-9, 10), 0.0),
            ]
        )
    }
    values["theta_end"] = np.zeros_like(values["theta"])
    expr = parse_expr("angle_diff(theta, theta_end)")
    got = run_emitted(expr, values, {})
    assert np.all(got >= -np.pi - 1e-14) and np.all(got < np.pi + 1e-14)
    want = np.remainder(values["theta"] + np.pi, 2.0 * np.pi) - np.pi
    # The same angle: equal up to rounding, or the two ends of the interval.
    err = np.abs(got - want)
    assert np.all((err < 1e-12) | (np.abs(err - 2.0 * np.pi) < 1e-12))
    assert_same(got, evaluate(expr, values, {}))
    # Nesting does not repeat the argument's text: the source grows linearly.
    nested = "theta"
    for _ in range(12):
        nested = f"angle_diff({nested}, theta_end)"
    assert len(emit_numpy(parse_expr(nested), ENV, emitted_names(parse_expr(nested)))) < 2000


def test_emit_exact_text() -> None:
    names = {"x": "s.x", "y": "s.y", "initial(x)": "s0.x", "initial(y)": "s0.y"}
    names |= {"theta": "s.theta", "theta_end": "p.theta_end", "t": "t", "t_start": "t_start"}

    def emit(source: str) -> str:
        return emit_numpy(parse_expr(source), ENV, names)

    assert emit("2 deg") == "0.03490658503988659"
    assert emit("hypot(x - initial(x), y - initial(y))") == ("np.hypot((s.x - s0.x), (s.y - s0.y))")
    assert emit("t - t_start > 10 s") == "((t - t_start) > 10.0)"
    assert emit("abs(x) > 6 m or abs(y) > 4 m") == (
        "np.logical_or((np.abs(s.x) > 6.0), (np.abs(s.y) > 4.0))"
    )
    assert emit("angle_diff(theta, theta_end) >= 0 deg") == (
        "(planlib.wrap_angle(s.theta - p.theta_end) >= 0.0)"
    )
    assert emit("0 m < x <= 50 cm") == "((0.0 < s.x) & (s.x <= 0.5))"
    assert emit("min(x, y, 1 m)") == "np.minimum(np.minimum(s.x, s.y), 1.0)"
    assert emit("x if x > y else -y") == "np.where((s.x > s.y), s.x, (-s.y))"
    assert emit("x**2") == "np.power(s.x, 2.0)"
    assert emit("not x > y and x < y") == (
        "np.logical_and(np.logical_not((s.x > s.y)), (s.x < s.y))"
    )


def test_emit_is_deterministic_and_checked() -> None:
    source = "clip(x, -1 m, 2 m) + max(x, y, 3 cm) * sign(y) > hypot(x, y)"
    expr = parse_expr(source)
    outputs = {emit_numpy(parse_expr(source), ENV, emitted_names(expr)) for _ in range(3)}
    assert len(outputs) == 1
    with pytest.raises(ExprError) as info:
        emit_numpy(parse_expr("x > 2 deg"), ENV, {"x": "s.x"})
    assert info.value.code == "E108"
    with pytest.raises(ExprError) as info:
        emit_numpy(parse_expr("x > y"), ENV, {"x": "s.x"})
    assert info.value.code == "E107"
    with pytest.raises(ValueError, match="not an atom"):
        emit_numpy(parse_expr("x > y"), ENV, {"x": "s.x", "y": "__import__('os')"})


def _wrap_reference(a: Any) -> Any:
    """Angles wrapped into [-pi, pi) with the documented arithmetic of `angle_diff`.

    How it relates to `np.remainder` is the subject of its own test above.
    """
    return a - 2.0 * np.pi * np.floor((a + np.pi) * (1.0 / (2.0 * np.pi)))


REPRESENTATIVE: list[tuple[str, Callable[[dict[str, Any], dict[str, Any]], Any]]] = [
    (
        "hypot(x - initial(x), y - initial(y))",
        lambda v, v0: np.hypot(v["x"] - v0["x"], v["y"] - v0["y"]),
    ),
    ("t - t_start > 10 s", lambda v, v0: v["t"] - v["t_start"] > 10.0),
    ("abs(x) > 6 m or abs(y) > 4 m", lambda v, v0: (np.abs(v["x"]) > 6) | (np.abs(v["y"]) > 4)),
    (
        "angle_diff(theta, theta_end) >= 0 deg",
        lambda v, v0: _wrap_reference(v["theta"] - v["theta_end"]) >= 0,
    ),
    ("phi < 0 deg", lambda v, v0: v["phi"] < 0),
    ("c_trans >= 0.6 m/s", lambda v, v0: v["c_trans"] >= 0.6),
    ("x**2 + 1 m**2", lambda v, v0: v["x"] ** 2 + 1.0),
    ("x if x > y else y", lambda v, v0: np.maximum(v["x"], v["y"])),
    ("0 m < x <= 50 cm", lambda v, v0: (v["x"] > 0) & (v["x"] <= 0.5)),
    ("clip(x, -1 m, 2 m)", lambda v, v0: np.clip(v["x"], -1, 2)),
    ("max(x, y, 50 cm)", lambda v, v0: np.maximum(np.maximum(v["x"], v["y"]), 0.5)),
    ("atan2(y, x) > 90 deg", lambda v, v0: np.arctan2(v["y"], v["x"]) > np.pi / 2),
    ("sin(theta) * cos(theta)", lambda v, v0: np.sin(v["theta"]) * np.cos(v["theta"])),
    ("not (x > y) and -x < 2 * y", lambda v, v0: ~(v["x"] > v["y"]) & (-v["x"] < 2 * v["y"])),
    ("v_rot > 5 deg/s", lambda v, v0: v["v_rot"] > 5 * np.pi / 180),
    ("x * y / d - d * 3 ** 2", lambda v, v0: v["x"] * v["y"] / v["d"] - v["d"] * 9.0),
    ("wrap_angle(theta - 3 turn)", lambda v, v0: _wrap_reference(v["theta"] - 6 * np.pi)),
]

floats = st.floats(-100.0, 100.0, allow_nan=False, allow_subnormal=False)


@st.composite
def state(draw: st.DrawFn) -> tuple[dict[str, Any], dict[str, Any]]:
    n = draw(st.integers(1, 8))
    arrays = hnp.arrays(np.float64, n, elements=floats)
    values = {name: draw(arrays) for name in NAMES}
    initial = {name: draw(arrays) for name in NAMES}
    return values, initial


@pytest.mark.parametrize(
    ("source", "reference"), REPRESENTATIVE, ids=[s for s, _ in REPRESENTATIVE]
)
@settings(max_examples=20, suppress_health_check=[HealthCheck.too_slow])
@given(data=state())
def test_emit_agrees_with_evaluate_and_numpy(
    source: str,
    reference: Callable[[dict[str, Any], dict[str, Any]], Any],
    data: tuple[dict[str, Any], dict[str, Any]],
) -> None:
    values, initial = data
    expr = parse_expr(source)
    check_expr(expr, ENV)
    emitted = run_emitted(expr, values, initial)
    interpreted = evaluate(expr, values, initial)
    with np.errstate(all="ignore"):
        expected = reference(values, initial)
    assert_same(emitted, interpreted)
    assert_same(emitted, expected)


def test_evaluate_on_scalars() -> None:
    expr = parse_expr("hypot(x - initial(x), y) > 1 m")
    assert bool(evaluate(expr, {"x": 3.0, "y": 4.0}, {"x": 0.0})) is True
    assert float(evaluate(parse_expr("90 deg"), {})) == pytest.approx(math.pi / 2)
    with pytest.raises(ExprError) as info:
        evaluate(parse_expr("x + 1 m"), {})
    assert info.value.code == "E107"


# --------------------------------------------------------------------------------------------
# Hostile input and fuzzing: the only outcomes are a result or an ExprError.


def outcome(source: str) -> str:
    try:
        expr = parse_expr(source)
        typ = check_expr(expr, ENV)
    except ExprError as exc:
        assert exc.code in {f"E{n}" for n in range(101, 112)}
        assert 0 <= exc.offset <= len(source), (source, exc)
        assert exc.length >= 1
        return exc.code
    assert typ.is_bool or typ.unit is not None
    return "ok"


HOSTILE = [
    "__import__('os').system('x')",
    "__import__(os).system(x)",
    "().__class__.__bases__",
    "().__class__.__bases__[0].__subclasses__()",
    "x.y",
    "a[0]",
    "lambda: 1",
    "[i for i in x]",
    "'str'",
    "9**9**9",
    "10**10000",
    "1e999",
    "(" * 10_000 + ")" * 10_000,
    "(" * 10_000 + "1" + ")" * 10_000,
    "(" * 999 + "1" + ")" * 999,
    "[" * 999,
    "-" * 100_000 + "1",
    "-" * 1999 + "1",
    "not " * 499 + "x",
    "+".join(["1"] * 100_000),
    "+".join(["1"] * 999),
    "**".join(["2"] * 600),
    "1 if " * 333 + "1",
    "\x00",
    "x\x00y",
    "x > 1 m\x00",
    "\ufeffx",
    "x\u2028y",
    "π > 1",
    "θ > 1 deg",
    "x > 1 m²",
    "5 s" * 600,
    "5 m" + "/m" * 600,
    "1" * 1999,
    "1." + "0" * 1998,
    "0x" + "f" * 1998,
    "x" * 1999,
    "(x) " * 400,
    "min(" + "x," * 998 + ")",
    "yield x",
    "await x",
    "(yield)",
    "x if y else",
    "\\",
    "x\\\ny",
    "#",
    "",
    " ",
    "\n",
    "\t\t",
]


@pytest.mark.parametrize("source", HOSTILE, ids=range(len(HOSTILE)))
def test_hostile_strings(source: str) -> None:
    assert outcome(source) != "ok" or source in ("π > 1", "1." + "0" * 1998)


@settings(max_examples=300)
@given(source=st.text())
def test_fuzz_text(source: str) -> None:
    outcome(source)


@pytest.mark.slow
@settings(max_examples=300)
@given(source=st.text(alphabet=st.characters(codec="ascii"), max_size=60))
def test_fuzz_ascii(source: str) -> None:
    outcome(source)


TOKENS = [
    *NAMES,
    "1",
    "2.5",
    "0",
    "1e3",
    "5 s",
    "2 deg",
    "0.6 m/s",
    "1 m",
    "3 cm",
    "1 foo",
    "10s",
    " ",
    "(",
    ")",
    ",",
    "+",
    "-",
    "*",
    "/",
    "**",
    "<",
    "<=",
    ">",
    "==",
    "!=",
    " and ",
    " or ",
    " not ",
    " if ",
    " else ",
    *FUNCTIONS,
    "abs(",
    "hypot(",
    "initial(",
    ".",
    "[",
    "]",
    "_",
]


@pytest.mark.slow
@settings(max_examples=300)
@given(parts=st.lists(st.sampled_from(TOKENS), max_size=25))
def test_fuzz_tokens(parts: list[str]) -> None:
    outcome("".join(parts))


def expression_strategy() -> st.SearchStrategy[str]:
    """Well-formed arithmetic over quantities in metres, so many examples pass the checker."""
    leaves = st.sampled_from(["x", "y", "d", "1 m", "25 cm", "initial(x)", "2 mm"])

    def extend(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        pair = st.tuples(inner, inner)
        return st.one_of(
            pair.map(lambda p: f"({p[0]} + {p[1]})"),
            pair.map(lambda p: f"({p[0]} - {p[1]})"),
            inner.map(lambda a: f"-{a}"),
            inner.map(lambda a: f"abs({a})"),
            pair.map(lambda p: f"hypot({p[0]}, {p[1]})"),
            pair.map(lambda p: f"min({p[0]}, {p[1]}, x)"),
            pair.map(lambda p: f"max({p[0]}, {p[1]})"),
            st.tuples(inner, inner, inner).map(lambda p: f"clip({p[0]}, {p[1]}, {p[2]})"),
            pair.map(lambda p: f"({p[0]} if {p[0]} > {p[1]} else {p[1]})"),
            pair.map(lambda p: f"sqrt({p[0]} * {p[1]})"),
            pair.map(lambda p: f"({p[0]} * {p[1]} / {p[1]})"),
        )

    return st.recursive(leaves, extend, max_leaves=12)


@pytest.mark.slow
@settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(source=expression_strategy(), data=state())
def test_random_expressions_emit_agrees_with_evaluate(
    source: str, data: tuple[dict[str, Any], dict[str, Any]]
) -> None:
    values, initial = data
    try:
        expr = parse_expr(source)
        check_quantity(expr, ENV, parse_unit("m"))
    except ExprError as exc:
        # Generated expressions are valid, only possibly too large.
        assert exc.code == "E102"
        return
    assert_same(run_emitted(expr, values, initial), evaluate(expr, values, initial))
