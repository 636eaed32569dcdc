"""Unit rules of the callable functions: the unit of a call from the units of its arguments.

Each rule raises E108 at the offending argument when the units do not fit; the dimension
checker (:mod:`rpllearn.spec.expr.dimensions`) shares the message helpers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Final, TypeAlias

import pint

from rpllearn.errors import ExprError
from rpllearn.spec.expr.tree import Call, Node
from rpllearn.spec.units import (
    dimension_name,
    dimensionless,
    format_unit,
    is_compatible,
    parse_unit,
    radian,
)

__all__ = [
    "UnitRule",
    "as_unit",
    "describe",
    "in_text",
    "need_compatible",
    "rule_angles",
    "rule_atan2",
    "rule_compatible",
    "rule_inverse_trig",
    "rule_plain",
    "rule_same",
    "rule_sign",
    "rule_sqrt",
    "rule_travel_time",
    "rule_trig",
    "unit_error",
]

UnitRule: TypeAlias = Callable[["Call", Sequence[pint.Unit]], pint.Unit]


def as_unit(value: object) -> pint.Unit:
    """The result of pint's arithmetic on units as a Unit (pint types it loosely)."""
    if not isinstance(value, pint.Unit):  # pragma: no cover - pint always returns a Unit
        raise TypeError(f"unexpected pint result {type(value).__name__}")
    return value


def describe(unit: pint.Unit) -> str:
    """A unit and its dimension, as error messages show it: ``'m/s' (speed)``."""
    return f"'{format_unit(unit)}' ({dimension_name(unit)})"


def in_text(node: Node) -> str:
    """`` in '<source of node>'``, telling which part of a long expression an error is in."""
    return f" in '{node.text}'" if node.text else ""


def unit_error(at: Node, message: str) -> ExprError:
    """E108, units that do not fit, at ``at``."""
    return ExprError("E108", message, at.offset, at.length)


def need_compatible(unit: pint.Unit, wanted: pint.Unit, at: Node, where: str) -> None:
    """E108 at ``at`` unless ``unit`` is compatible with ``wanted``; ``where`` ends the
    message (`` in '<source>'``, as :func:`in_text` gives it)."""
    if not is_compatible(unit, wanted):
        raise unit_error(
            at, f"unit {describe(unit)} is not compatible with {describe(wanted)}{where}"
        )


def rule_same(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """The unit of the first argument, whatever it is."""
    return units[0]


def rule_compatible(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """The unit of the first argument; the others must be compatible with it."""
    where = f" in the arguments of {call.func}(){in_text(call)}"
    for arg, unit in zip(call.args[1:], units[1:], strict=True):
        need_compatible(unit, units[0], arg, where)
    return units[0]


def rule_sqrt(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """The square root of the argument's unit."""
    return as_unit(units[0] ** 0.5)


def rule_atan2(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """An angle, from two compatible coordinates."""
    rule_compatible(call, units)
    return radian


def _need_plain(call: Call, units: Sequence[pint.Unit], what: str) -> None:
    """E108 at the first argument that is not dimensionless; ``what`` names the need."""
    for arg, unit in zip(call.args, units, strict=True):
        if not is_compatible(unit, dimensionless):
            raise unit_error(
                arg, f"{call.func}() needs {what}, got {describe(unit)}{in_text(call)}"
            )


def rule_trig(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """A plain number, from an angle or a plain number."""
    _need_plain(call, units, "an angle or a plain number")
    return dimensionless


def rule_inverse_trig(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """An angle, from a plain number."""
    _need_plain(call, units, "a plain number")
    return radian


def rule_plain(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """A plain number, from plain numbers (``exp``, ``log``)."""
    _need_plain(call, units, "a plain number")
    return dimensionless


def rule_sign(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """A plain number, from any unit."""
    return dimensionless


def rule_angles(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """An angle, from angles; plain numbers pass (pint: the radian is 1) as radians."""
    _need_plain(call, units, "angles")
    return radian


_SECOND: Final = parse_unit("s")
# The parameters of min_travel_time() and the power of time that separates each from distance.
_TRAVEL_PARAMS: Final = (("distance", 0), ("v0", 1), ("v_max", 1), ("a_max", 2))


def rule_travel_time(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """Distance in some dimension X, speeds in X/time, acceleration in X/time**2; a time.

    Each argument implies an X; the largest group of arguments that agree on it (the earliest
    on a tie) sets X, so the caret lands on the odd one out, e.g. on ``1 s`` in
    ``min_travel_time(1 m, 1 m/s, 1 m/s, 1 s)``.
    """
    implied = [
        as_unit(unit * _SECOND**power)
        for unit, (_, power) in zip(units, _TRAVEL_PARAMS, strict=True)
    ]
    agree = [sum(is_compatible(a, b) for b in implied) for a in implied]
    ref = agree.index(max(agree))
    for arg, unit, dim, (param, power) in zip(
        call.args, units, implied, _TRAVEL_PARAMS, strict=True
    ):
        if not is_compatible(dim, implied[ref]):
            expected = as_unit(implied[ref] / _SECOND**power)
            raise unit_error(
                arg,
                f"{call.func}() needs {param} in {dimension_name(expected)} to match "
                f"{_TRAVEL_PARAMS[ref][0]} in {describe(units[ref])}, got {describe(unit)}"
                f"{in_text(call)}",
            )
    return _SECOND
