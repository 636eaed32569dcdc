"""Tests of rpllearn.spec.units: parsing, SI conversion and dimension questions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rpllearn.errors import ExprError
from rpllearn.spec.units import (
    dimension_name,
    dimensionless,
    format_unit,
    from_si,
    is_angle,
    is_compatible,
    is_dimensionless,
    is_length,
    is_time,
    parse_unit,
    radian,
    si_factor,
    si_unit,
    to_si,
    ureg,
)

ACCEPTED = {
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "deg": math.pi / 180,
    "degrees": math.pi / 180,
    "rad": 1.0,
    "s": 1.0,
    "ms": 0.001,
    "m/s": 1.0,
    "deg/s": math.pi / 180,
    "rad/s": 1.0,
    "cm/s": 0.01,
    "m/s**2": 1.0,
    "m/s^2": 1.0,
    "m / s": 1.0,
    "1": 1.0,
    "dimensionless": 1.0,
    "": 1.0,
    "turn": 2 * math.pi,
    "kg*m/s**2": 1.0,
}


@pytest.mark.parametrize(("text", "factor"), sorted(ACCEPTED.items()))
def test_parse_accepted_units(text: str, factor: float) -> None:
    unit = parse_unit(text)
    assert si_factor(unit) == pytest.approx(factor, rel=1e-15)
    # The short spelling reads back to the same unit.
    assert parse_unit(format_unit(unit)) == unit


@pytest.mark.parametrize(
    ("text", "short"),
    [("m", "m"), ("m/s", "m/s"), ("deg/s", "deg/s"), ("m/s^2", "m/s**2"), ("", "1"),
     ("degrees", "deg"), ("m / s", "m/s")],
)  # fmt: skip
def test_format_unit(text: str, short: str) -> None:
    assert format_unit(parse_unit(text)) == short


@pytest.mark.parametrize(
    "text", ["foo", "Degrees", "m/", "2 m", "m**9**9", "__class__", "m**12", "(m)", "x" * 200]
)
def test_unknown_units_are_e109(text: str) -> None:
    with pytest.raises(ExprError) as info:
        parse_unit(text)
    assert info.value.code == "E109"
    assert info.value.offset == 0


def test_unknown_unit_message_and_suggestion() -> None:
    with pytest.raises(ExprError) as info:
        parse_unit("foo")
    assert info.value.message == "unknown unit 'foo'"
    with pytest.raises(ExprError) as info:
        parse_unit("Degrees")
    assert "did you mean 'degrees'" in info.value.message


@pytest.mark.parametrize("text", ["degC", "degF", "dB"])
def test_offset_units_are_rejected(text: str) -> None:
    with pytest.raises(ExprError) as info:
        parse_unit(text)
    assert info.value.code == "E109"
    assert "offset" in info.value.message


def test_dimension_predicates() -> None:
    m, deg, rad, s = (parse_unit(u) for u in ("m", "deg", "rad", "s"))
    assert not is_compatible(m, deg)
    assert is_compatible(deg, rad)
    # pint semantics: the radian is dimensionless, so an angle fits a plain number.
    assert is_compatible(deg, dimensionless)
    assert is_compatible(parse_unit("cm/s"), parse_unit("m/s"))
    assert not is_compatible(parse_unit("deg/s"), parse_unit("m/s"))
    assert is_angle(deg) and is_angle(rad) and is_angle(parse_unit("turn"))
    assert not is_angle(dimensionless)
    assert not is_angle(parse_unit("deg/s"))
    assert not is_angle(m)
    assert is_length(m) and is_length(parse_unit("cm")) and not is_length(s)
    assert is_time(s) and is_time(parse_unit("ms")) and not is_time(m)
    assert is_dimensionless(dimensionless) and is_dimensionless(deg)
    assert not is_dimensionless(m)


@pytest.mark.parametrize(
    ("text", "name"),
    [("m", "length"), ("cm", "length"), ("deg", "angle"), ("rad", "angle"), ("s", "time"),
     ("m/s", "length/time"), ("deg/s", "angle/time"), ("m/s**2", "length/time**2"),
     ("", "dimensionless"), ("m**2", "length**2"), ("1/s", "1/time")],
)  # fmt: skip
def test_dimension_name(text: str, name: str) -> None:
    assert dimension_name(parse_unit(text)) == name


def test_si_unit() -> None:
    assert si_unit(parse_unit("deg/s")) == parse_unit("rad/s")
    assert si_unit(parse_unit("cm")) == parse_unit("m")
    assert si_unit(parse_unit("deg")) == radian
    assert si_unit(parse_unit("kg*cm")) == parse_unit("kg*m")


def test_one_registry() -> None:
    assert parse_unit("m") == ureg.meter
    assert (parse_unit("m") / parse_unit("s")) == parse_unit("m/s")


ROUND_TRIP_UNITS = ["cm", "rad", "deg", "m/s", "deg/s"]
# Subnormals lose relative precision in any multiplication; they are not physical values.
finite = st.floats(-1e12, 1e12, allow_nan=False, allow_subnormal=False)


@settings(max_examples=200)
@given(value=finite, text=st.sampled_from(ROUND_TRIP_UNITS))
def test_round_trip_floats(value: float, text: str) -> None:
    unit = parse_unit(text)
    si = to_si(value, unit)
    assert si == pytest.approx(value * si_factor(unit))
    assert from_si(si, unit) == pytest.approx(value, rel=1e-12, abs=1e-300)


@settings(max_examples=100)
@given(
    values=hnp.arrays(np.float64, st.integers(0, 16), elements=finite),
    text=st.sampled_from(ROUND_TRIP_UNITS),
)
def test_round_trip_arrays(values: np.ndarray, text: str) -> None:
    unit = parse_unit(text)
    si = to_si(values, unit)
    assert isinstance(si, np.ndarray) and si.shape == values.shape
    np.testing.assert_allclose(from_si(si, unit), values, rtol=1e-12)


def test_known_conversions() -> None:
    assert to_si(90.0, parse_unit("deg")) == pytest.approx(math.pi / 2)
    assert to_si(25.0, parse_unit("cm")) == pytest.approx(0.25)
    assert from_si(math.pi, parse_unit("deg")) == pytest.approx(180.0)
    assert from_si(1.0, parse_unit("rad/s")) == pytest.approx(1.0)
    assert from_si(math.pi, parse_unit("deg/s")) == pytest.approx(180.0)


def test_a_damaged_unit_cache_falls_back_to_an_uncached_registry(tmp_path: Path) -> None:
    # pint's parsed definitions are cached in the user's cache directory; a cache that cannot
    # be read gives the same registry, built afresh.
    import os
    import subprocess
    import sys

    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    code = "from rpllearn.spec.units import ureg; print(ureg.Quantity(90, 'deg').to('rad').m)"
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    pickles = list((tmp_path / "pint").glob("*.pickle"))
    assert pickles  # the cache was written
    for p in pickles:
        p.write_bytes(b"not a pickle")
    again = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert float(again.stdout) == float(first.stdout) == pytest.approx(1.5707963267948966)
