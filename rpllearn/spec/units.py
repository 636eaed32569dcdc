"""Units of measure: one shared pint registry and the few operations rpllearn needs.

Specs declare units at the edges (``m``, ``deg``, ``deg/s``); inside the IR and the simulator
every value is SI, with angles in radians. This module parses unit strings, converts to and
from SI and answers the dimension questions the expression checker asks.

Pint treats the radian as dimensionless, so an angle is *compatible* with a plain number
(``is_compatible(deg, dimensionless)`` is True) while it is still *not* compatible with a
length (``is_compatible(m, deg)`` is False). :func:`is_angle` and :func:`dimension_name` look at
the SI base units (where angles stay in radians) to tell angles and plain numbers apart in
messages.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from typing import Any, Final, TypeAlias, TypeVar

import numpy as np
import pint
from numpy.typing import NDArray

from rpllearn.errors import ExprError

__all__ = [
    "MAX_UNIT_LENGTH",
    "UnitEnv",
    "dimension_name",
    "dimensionless",
    "format_unit",
    "from_si",
    "is_angle",
    "is_compatible",
    "is_dimensionless",
    "is_length",
    "is_time",
    "parse_unit",
    "radian",
    "si_factor",
    "si_unit",
    "to_si",
    "ureg",
]

#: The units of the names an expression may read (a state variable, parameter or feature
#: name to its unit).
UnitEnv: TypeAlias = Mapping[str, pint.Unit]


def _registry() -> pint.UnitRegistry[Any]:
    """pint's registry, its parsed definitions cached in the user's cache directory (about
    0.2 s of every command's start); built afresh where the cache cannot be read or written."""
    try:
        return pint.UnitRegistry(cache_folder=":auto:")
    except Exception:  # an unwritable or damaged cache: the same registry, uncached
        return pint.UnitRegistry()


#: The one registry of the process; pint units from different registries cannot be mixed.
ureg: Final[pint.UnitRegistry[Any]] = _registry()

dimensionless: Final[pint.Unit] = ureg.parse_units("dimensionless")
radian: Final[pint.Unit] = ureg.parse_units("radian")

#: Unit strings are short; a cap keeps pint's prefix/plural search cheap on hostile input.
MAX_UNIT_LENGTH: Final = 100

# The accepted unit grammar, checked before pint sees the text: names joined by ``*`` or ``/``,
# each optionally raised to a small integer power (``**2`` or ``^2``). Pint's own parser accepts
# much more (numbers, parentheses, arbitrary powers such as ``m**9**9**9``), none of which a spec
# needs, so the allow-list keeps its behaviour on untrusted text predictable.
_TERM = r"(?:[A-Za-z][A-Za-z0-9_]*|1)(?:[ \t]*(?:\*\*|\^)[ \t]*-?[0-9])?"
_UNIT_RE: Final = re.compile(rf"[ \t]*{_TERM}(?:[ \t]*[*/][ \t]*{_TERM})*[ \t]*")

# Candidates for "did you mean" when a unit is unknown.
_COMMON_UNITS: Final = (
    "m", "cm", "mm", "km", "meter", "deg", "degree", "degrees", "rad", "radian", "turn",
    "s", "ms", "min", "hour", "second", "m/s", "cm/s", "deg/s", "rad/s", "m/s**2",
    "deg/s**2", "rad/s**2", "dimensionless",
)  # fmt: skip

# Root unit name -> dimension word, in the order words appear in a dimension name.
_DIMENSION_WORDS: Final = {
    "meter": "length",
    "radian": "angle",
    "kilogram": "mass",
    "second": "time",
    "kelvin": "temperature",
    "ampere": "current",
    "mole": "substance",
    "candela": "luminosity",
    "bit": "information",
}

_Value = TypeVar("_Value", float, NDArray[np.float64])


def _unit_error(text: str, reason: str) -> ExprError:
    return ExprError("E109", reason, 0, max(1, len(text)))


def parse_unit(text: str) -> pint.Unit:
    """Parse a unit string such as ``m``, ``deg/s``, ``m/s**2`` or ``1``.

    The empty string, ``1`` and ``dimensionless`` mean a plain number. Offset units (``degC``,
    ``degF``) and other non-multiplicative units (``dB``) are rejected because a value in them
    cannot be converted to SI by a factor. Raises :class:`ExprError` ``E109`` with an offset
    into ``text``.
    """
    if not isinstance(text, str):
        raise ExprError("E109", f"a unit must be a string, not {type(text).__name__}", 0, 1)
    if text.strip() in ("", "1"):
        return dimensionless
    if len(text) > MAX_UNIT_LENGTH:
        raise _unit_error(text, f"unit is longer than {MAX_UNIT_LENGTH} characters")
    if _UNIT_RE.fullmatch(text) is None:
        raise _unit_error(text, f"unknown unit {text!r}{_suggest(text)}")
    try:
        unit = ureg.parse_units(text)
    except Exception as exc:
        # Pint raises a variety of types (UndefinedUnitError, AssertionError, ValueError...)
        # for bad text; all of them mean the same thing to a spec author.
        raise _unit_error(text, f"unknown unit {text!r}{_suggest(text)}") from exc
    if not isinstance(unit, pint.Unit):
        raise _unit_error(text, f"unknown unit {text!r}")
    try:
        zero = float(ureg.Quantity(0.0, unit).to_base_units().magnitude)
        one = float(ureg.Quantity(1.0, unit).to_base_units().magnitude)
    except Exception as exc:
        raise _unit_error(text, f"unit {text!r} cannot be converted to SI") from exc
    if zero != 0.0 or not math.isfinite(one) or one == 0.0:
        raise _unit_error(
            text,
            f"unit {text!r} is an offset or non-multiplicative unit and cannot be used; "
            "use an absolute unit such as kelvin",
        )
    return unit


def _suggest(text: str) -> str:
    close = difflib.get_close_matches(text.strip(), _COMMON_UNITS, n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def _root(unit: pint.Unit) -> Any:
    # Base units of pint's default (mks) system: kilogram not gram, angles stay in radians.
    # Pint's annotations for quantities are loose (magnitudes may be complex or Decimal);
    # callers narrow the result with float() or isinstance right away.
    return ureg.Quantity(1.0, unit).to_base_units()


def si_factor(unit: pint.Unit) -> float:
    """The factor taking a magnitude in ``unit`` to SI (angles to radians): ``si = v * f``."""
    return float(_root(unit).magnitude)


def to_si(value: _Value, unit: pint.Unit) -> _Value:
    """Convert a float or float array given in ``unit`` to SI (angles in radians)."""
    return value * si_factor(unit)


def from_si(value: _Value, unit: pint.Unit) -> _Value:
    """Convert a float or float array given in SI (angles in radians) to ``unit``."""
    return value / si_factor(unit)


def si_unit(unit: pint.Unit) -> pint.Unit:
    """The SI unit of the same dimension, e.g. ``deg/s`` -> ``rad/s``, ``cm`` -> ``m``."""
    root = _root(unit).units
    if not isinstance(root, pint.Unit):  # pragma: no cover - pint always returns a Unit
        raise TypeError(f"unexpected pint unit type {type(root).__name__}")
    return root


def _root_items(unit: pint.Unit) -> dict[str, float]:
    return {str(name): float(power) for name, power in _root(unit).unit_items()}


def is_compatible(a: pint.Unit, b: pint.Unit) -> bool:
    """Whether values in ``a`` and ``b`` can be added or compared (pint semantics).

    Angles count as dimensionless here, as in pint: ``deg`` is compatible with ``rad`` and
    with a plain number, but not with ``m``.
    """
    return bool(a.is_compatible_with(b))


def is_dimensionless(unit: pint.Unit) -> bool:
    """Whether ``unit`` is a plain number or an angle (pint treats the radian as 1)."""
    return bool(unit.dimensionless)


def is_angle(unit: pint.Unit) -> bool:
    """Whether ``unit`` is an angle (``deg``, ``rad``, ``turn``); False for a plain number."""
    return _root_items(unit) == {"radian": 1.0}


def is_length(unit: pint.Unit) -> bool:
    """Whether ``unit`` measures a length."""
    return _root_items(unit) == {"meter": 1.0}


def is_time(unit: pint.Unit) -> bool:
    """Whether ``unit`` measures a duration."""
    return _root_items(unit) == {"second": 1.0}


def format_unit(unit: pint.Unit) -> str:
    """A short spelling of ``unit`` that :func:`parse_unit` reads back (``m/s``, ``deg/s``).

    A plain number is spelled ``1``.
    """
    text = format(unit, "~C")
    return text if text else "1"


def dimension_name(unit: pint.Unit) -> str:
    """A human-readable dimension for messages: ``length``, ``angle/time``, ``dimensionless``."""
    items = _root_items(unit)
    order = list(_DIMENSION_WORDS)
    words = sorted(items, key=lambda n: (order.index(n) if n in order else len(order), n))

    def word(name: str, power: float) -> str:
        base = _DIMENSION_WORDS.get(name, name)
        if power == 1.0:
            return base
        return f"{base}**{int(power) if power.is_integer() else power}"

    num = [word(n, items[n]) for n in words if items[n] > 0]
    den = [word(n, -items[n]) for n in words if items[n] < 0]
    if not num and not den:
        return "dimensionless"
    text = "*".join(num) if num else "1"
    if den:
        text += "/" + ("/".join(den))
    return text
