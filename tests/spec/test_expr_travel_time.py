"""Tests of min_travel_time() in rpllearn.spec.expr: values, units, lowering and properties."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rpllearn import planlib
from rpllearn.errors import ExprError
from rpllearn.spec.expr import (
    FUNCTIONS,
    Call,
    check_condition,
    check_expr,
    emit_numpy,
    evaluate,
    names_used,
    parse_expr,
)
from rpllearn.spec.units import parse_unit

ENV = {
    "dist": parse_unit("m"),
    "v": parse_unit("m/s"),
    "vmax": parse_unit("m/s"),
    "amax": parse_unit("m/s**2"),
    "x": parse_unit("m"),
    "theta": parse_unit("deg"),
    "w": parse_unit("deg/s"),
    "t": parse_unit("s"),
}
CALL = "min_travel_time(dist, v, vmax, amax)"
# Rounding slack of the properties that hold exactly in real arithmetic: a few ulps.
RTOL = 8 * np.finfo(np.float64).eps


def error(source: str) -> ExprError:
    with pytest.raises(ExprError) as info:
        check_expr(parse_expr(source), ENV)
    return info.value


def pointed(source: str, exc: ExprError) -> str:
    return source[exc.offset : exc.offset + exc.length]


def compile_emitted(source: str) -> Callable[[Mapping[str, Any]], Any]:
    """Turn emitted source into a function of the value mapping ``v``; only tests do this."""
    code = compile(f"lambda v: {source}", "<emitted>", "eval")
    fn: Callable[[Mapping[str, Any]], Any] = eval(code, {"np": np, "planlib": planlib})
    return fn


def emitted(source: str) -> Callable[[Mapping[str, Any]], Any]:
    expr = parse_expr(source)
    return compile_emitted(emit_numpy(expr, ENV, {n: f"v[{n!r}]" for n in names_used(expr)}))


def both(source: str, values: Mapping[str, Any] | None = None) -> tuple[Any, Any]:
    """(emitted, interpreted) results; the emitted code runs with warnings as errors."""
    values = values or {}
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        got = emitted(source)(values)
    return got, evaluate(parse_expr(source), values)


# --------------------------------------------------------------------------------------------
# Hand-computed values


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        # 2 s to reach 1 m/s over 1 m, then 9 m at 1 m/s.
        ("min_travel_time(10 m, 0 m/s, 1 m/s, 0.5 m/s**2)", 11.0),
        # Top speed is never reached: 0.25 m = a t**2 / 2.
        ("min_travel_time(0.25 m, 0 m/s, 1 m/s, 0.5 m/s**2)", 1.0),
        # Already at top speed.
        ("min_travel_time(10 m, 1 m/s, 1 m/s, 0.5 m/s**2)", 10.0),
        # Exactly the distance needed to reach top speed: 1 m in 2 s.
        ("min_travel_time(1 m, 0 m/s, 1 m/s, 0.5 m/s**2)", 2.0),
        # From 0.5 m/s: 1 s to reach 1 m/s over 0.75 m, then 9.25 m in 9.25 s.
        ("min_travel_time(10 m, 0.5 m/s, 1 m/s, 0.5 m/s**2)", 10.25),
        # From 0.5 m/s over 0.3125 m: 0.5 t + 0.25 t**2 = 0.3125 at t = 0.5 s.
        ("min_travel_time(0.3125 m, 0.5 m/s, 1 m/s, 0.5 m/s**2)", 0.5),
        # Turning 90 deg at up to 180 deg/s and 360 deg/s**2: 0.5 s to reach 180 deg/s over
        # 45 deg, then 45 deg in 0.25 s.
        ("min_travel_time(90 deg, 0 deg/s, 180 deg/s, 360 deg/s**2)", 0.75),
        # Mixed units of the same dimension: 2 s to 1 m/s over 1 m, 9 m in 9 s.
        ("min_travel_time(1000 cm, 0 km/s, 3.6 km/hour, 50 cm/s**2)", 11.0),
        # Distance 0, from standstill or moving.
        ("min_travel_time(0 m, 0 m/s, 1 m/s, 0.5 m/s**2)", 0.0),
        ("min_travel_time(0 m, 0.5 m/s, 1 m/s, 0.5 m/s**2)", 0.0),
        # A negative distance counts as 0.
        ("min_travel_time(-3 m, 0 m/s, 1 m/s, 0.5 m/s**2)", 0.0),
        ("min_travel_time(-3 m, 1 m/s, 1 m/s, 0.5 m/s**2)", 0.0),
        # v0 above v_max is clipped to v_max, a negative v0 to 0.
        ("min_travel_time(10 m, 5 m/s, 1 m/s, 0.5 m/s**2)", 10.0),
        ("min_travel_time(10 m, -2 m/s, 1 m/s, 0.5 m/s**2)", 11.0),
    ],
)
def test_hand_computed_values(source: str, expected: float) -> None:
    got, want = both(source)
    assert float(want) == pytest.approx(expected, rel=1e-15, abs=0.0)
    assert float(got) == float(want)


@pytest.mark.parametrize(
    ("dist", "vmax", "amax", "expected"),
    [
        # No acceleration limit: 10 m at 1 m/s.
        (10.0, 1.0, math.inf, 10.0),
        # No speed limit: 1 m = 2 m/s**2 t**2 / 2.
        (1.0, math.inf, 2.0, 1.0),
    ],
)
def test_an_infinite_limit_is_no_limit(
    dist: float, vmax: float, amax: float, expected: float
) -> None:
    # Literals are bounded, so infinite limits come in as values. The unused branch may
    # compute inf / inf, so numpy may warn here, but the result is right.
    values = {"dist": dist, "v": 0.0, "vmax": vmax, "amax": amax}
    with np.errstate(all="ignore"):
        got = emitted(CALL)(values)
    assert float(got) == float(evaluate(parse_expr(CALL), values)) == expected


def test_check_expr_infers_seconds() -> None:
    assert check_expr(parse_expr(CALL), ENV).unit == parse_unit("s")
    assert check_expr(parse_expr("min_travel_time(theta, w, 90 deg/s, w / t)"), ENV).unit == (
        parse_unit("s")
    )
    # Dimension-generic: a plain-number distance with speeds in 1/s.
    typ = check_expr(parse_expr("min_travel_time(3, 1 / t, 2 / t, 1 / t**2)"), ENV)
    assert typ.unit == parse_unit("s")


def test_result_is_a_time_in_conditions() -> None:
    assert check_condition(parse_expr(f"{CALL} > 2 s"), ENV).is_bool
    assert check_condition(parse_expr(f"{CALL} <= t - 100 ms"), ENV).is_bool
    source = f"{CALL} > 2 m"
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E108", "2 m")


def test_listed_in_the_function_table() -> None:
    fdef = FUNCTIONS["min_travel_time"]
    assert (fdef.min_args, fdef.max_args) == (4, 4)
    assert fdef.signature == "min_travel_time(distance, v0, v_max, a_max)"
    assert "v_max" in fdef.doc and "a_max" in fdef.doc


# --------------------------------------------------------------------------------------------
# Dimension and arity errors


@pytest.mark.parametrize(
    ("source", "index", "message"),
    [
        ("min_travel_time(1 m, 1 m/s, 1 m/s, 1 s)", 3,
         "min_travel_time() needs a_max in length/time**2 to match distance in 'm' (length),"
         " got 's' (time) in 'min_travel_time(1 m, 1 m/s, 1 m/s, 1 s)'"),
        # Mixing metres and degrees: the caret goes to the odd one out.
        ("min_travel_time(90 deg, 1 m/s, 1 m/s, 1 m/s**2)", 0,
         "min_travel_time() needs distance in length to match v0 in 'm/s' (length/time),"
         " got 'deg' (angle)"),
        ("min_travel_time(x, w, 1 m/s, 1 m/s**2)", 1,
         "min_travel_time() needs v0 in length/time to match distance in 'm' (length),"
         " got 'deg/s' (angle/time)"),
        ("min_travel_time(theta, w, 1 m/s, 1 deg/s**2)", 2,
         "min_travel_time() needs v_max in angle/time to match distance in 'deg' (angle),"
         " got 'm/s' (length/time)"),
        # Speed and acceleration swapped: v_max is the first to disagree with the distance.
        ("min_travel_time(x, v, amax, vmax)", 2,
         "min_travel_time() needs v_max in length/time to match distance in 'm' (length),"
         " got 'm/s**2' (length/time**2)"),
        ("min_travel_time(x, x, vmax, amax)", 1,
         "min_travel_time() needs v0 in length/time to match distance in 'm' (length),"
         " got 'm' (length)"),
    ],
)  # fmt: skip
def test_incompatible_units_are_e108_at_the_argument(source: str, index: int, message: str) -> None:
    exc = error(source)
    assert exc.code == "E108"
    call = parse_expr(source)
    assert isinstance(call, Call)
    arg = call.args[index]
    assert (exc.offset, exc.length) == (arg.offset, arg.length), exc.message
    assert exc.message.startswith(message), exc.message


def test_wrong_arity_is_e106() -> None:
    source = "min_travel_time(x, v, vmax)"
    exc = error(source)
    assert exc.code == "E106"
    assert pointed(source, exc) == source
    assert exc.message == (
        "min_travel_time() takes 4 arguments, got 3: min_travel_time(distance, v0, v_max, a_max)"
    )
    source = "min_travel_time(x, v, vmax, amax, t)"
    exc = error(source)
    assert (exc.code, pointed(source, exc)) == ("E106", "t")


# --------------------------------------------------------------------------------------------
# Lowering


class CountingValues(Mapping[str, Any]):
    """A value mapping that counts how often each name is read."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        self.values = dict(values)
        self.reads: dict[str, int] = dict.fromkeys(values, 0)

    def __getitem__(self, key: str) -> Any:
        self.reads[key] += 1
        return self.values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.values)

    def __len__(self) -> int:
        return len(self.values)


def test_emitted_source_reads_each_argument_once() -> None:
    values = CountingValues({"dist": 10.0, "v": 0.0, "vmax": 1.0, "amax": 0.5})
    assert float(emitted(CALL)(values)) == 11.0
    assert values.reads == {"dist": 1, "v": 1, "vmax": 1, "amax": 1}
    # Nesting does not repeat an argument's text: the source grows linearly.
    nested = "dist"
    for _ in range(10):
        nested = f"min_travel_time({nested}, v, vmax, amax) * vmax"
    expr = parse_expr(nested)
    assert len(emit_numpy(expr, ENV, {n: f"v[{n!r}]" for n in names_used(expr)})) < 6000


def test_emitted_names_cannot_clash_with_the_lambda_parameters() -> None:
    # Generated names that look like the lambda's parameters are read outside the lambda.
    names = {"dist": "_a", "v": "_m", "vmax": "_v", "amax": "_d"}
    src = emit_numpy(parse_expr(CALL), ENV, names)
    fn = eval(
        compile(f"lambda _a, _m, _v, _d: {src}", "<emitted>", "eval"),
        {"np": np, "planlib": planlib},
    )
    assert float(fn(10.0, 0.0, 1.0, 0.5)) == 11.0


def test_emitted_is_vectorised_and_quiet_in_both_branches() -> None:
    values = {
        # Lanes in the cruise branch, the acceleration branch, at the switch and at rest.
        "dist": np.array([10.0, 0.25, 1.0, 0.0, 0.0, -1.0, 1e-12]),
        "v": np.array([0.0, 0.0, 0.0, 0.0, 0.7, -3.0, 0.0]),
        "vmax": np.float64(1.0),
        "amax": 0.5,
    }
    got, want = both(CALL, values)
    assert got.shape == (7,)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_allclose(
        got, [11.0, 1.0, 2.0, 0.0, 0.0, 0.0, math.sqrt(4e-12)], rtol=1e-15, atol=0.0
    )


@pytest.mark.parametrize(
    ("dist", "v0", "vmax", "amax"),
    [
        (1.0, 0.0, 1.0, 0.0),
        (1.0, 0.0, 1.0, -0.5),
        (1.0, 0.5, 0.0, 0.5),
        (1.0, 0.0, -1.0, 0.5),
        (0.0, 0.0, -1.0, -1.0),
        (math.nan, 0.0, 1.0, 0.5),
        (1.0, math.nan, 1.0, 0.5),
        (1.0, 0.0, math.nan, 0.5),
        (1.0, 0.0, 1.0, math.nan),
    ],
)
def test_invalid_limits_and_nan_give_nan_without_raising(
    dist: float, v0: float, vmax: float, amax: float
) -> None:
    values = {"dist": dist, "v": v0, "vmax": vmax, "amax": amax}
    with np.errstate(all="ignore"):
        got = emitted(CALL)(values)
    assert math.isnan(float(got))
    assert math.isnan(float(evaluate(parse_expr(CALL), values)))


# --------------------------------------------------------------------------------------------
# Properties


limits = st.floats(1e-3, 1e3, allow_nan=False, allow_infinity=False)
speeds = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False, allow_subnormal=False)
# Distances with magnitude 0 or at least 1e-200: below that, 2 a_max d leaves the normal range
# and the precision the relative tolerances below assume is lost.
distances = st.one_of(st.just(0.0), st.floats(1e-200, 1e4), st.floats(-1e4, -1e-200))


@st.composite
def problems(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(1, 8))
    return {
        "dist": draw(hnp.arrays(np.float64, n, elements=distances)),
        "v": draw(hnp.arrays(np.float64, n, elements=speeds)),
        "vmax": draw(hnp.arrays(np.float64, n, elements=limits)),
        "amax": draw(hnp.arrays(np.float64, n, elements=limits)),
    }


@pytest.mark.slow
@settings(max_examples=300)
@given(values=problems())
def test_emitted_equals_interpreted_and_bounds_hold(values: dict[str, Any]) -> None:
    got, want = both(CALL, values)
    # The same arithmetic in the same order: equal bit for bit.
    np.testing.assert_array_equal(got, want)
    assert np.all(np.isfinite(got))
    assert np.all(got >= 0.0)
    # Never faster than covering the distance at top speed.
    bound = np.maximum(values["dist"], 0.0) / values["vmax"]
    assert np.all(got >= bound * (1.0 - RTOL))
    # Never slower than starting from rest (v0 only helps).
    rest = evaluate(parse_expr(CALL), {**values, "v": np.zeros_like(values["v"])})
    assert np.all(got <= rest * (1.0 + RTOL))


@pytest.mark.slow
@settings(max_examples=300)
@given(
    v0=speeds,
    vmax=limits,
    amax=limits,
    lo=distances,
    step=st.one_of(st.integers(0, 4), st.floats(0.0, 1e4)),
)
def test_nondecreasing_in_distance(
    v0: float, vmax: float, amax: float, lo: float, step: int | float
) -> None:
    # A step of a few ulps, or a longer one.
    hi = lo
    if isinstance(step, int):
        for _ in range(step):
            hi = math.nextafter(hi, math.inf)
    else:
        hi = lo + step
    values = {
        "dist": np.array([lo, hi]),
        "v": np.float64(v0),
        "vmax": np.float64(vmax),
        "amax": np.float64(amax),
    }
    got, want = both(CALL, values)
    np.testing.assert_array_equal(got, want)
    assert got[1] >= got[0] * (1.0 - RTOL)


@pytest.mark.slow
@settings(max_examples=200)
@given(v0=st.floats(0.0, 1e3), vmax=limits, amax=limits)
def test_continuous_where_top_speed_is_reached(v0: float, vmax: float, amax: float) -> None:
    # Around the distance needed to reach v_max, both branches give the time to reach it.
    u = min(v0, vmax)
    reach = (vmax - u) * (vmax + u) / (2.0 * amax)
    dists = np.array([math.nextafter(reach, -math.inf), reach, math.nextafter(reach, math.inf)])
    values = {"dist": dists, "v": v0, "vmax": vmax, "amax": amax}
    got, want = both(CALL, values)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_allclose(got, (vmax - u) / amax, rtol=1e-12, atol=1e-300)
