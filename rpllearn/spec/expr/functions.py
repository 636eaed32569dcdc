"""The function table: every function an expression may call, with its arity, unit rule,
numpy lowering, interpreter and documentation (`rpllearn docs` renders docs/expressions.md
from :data:`FUNCTIONS`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Final

import numpy as np

from rpllearn.errors import ExprError
from rpllearn.spec.expr.kernels import (
    Array,
    emit_travel_time,
    emit_wrap,
    fold,
    nest,
    np_call,
    travel_time,
    unary,
    wrap,
)
from rpllearn.spec.expr.rules import (
    UnitRule,
    rule_angles,
    rule_atan2,
    rule_compatible,
    rule_inverse_trig,
    rule_plain,
    rule_same,
    rule_sign,
    rule_sqrt,
    rule_travel_time,
    rule_trig,
)

__all__ = ["EPISODE_FUNCTIONS", "FUNCTIONS", "FunctionDef", "check_arity"]


@dataclass(frozen=True)
class FunctionDef:
    """One entry of the function table: arity, unit rule, numpy lowering and interpreter."""

    name: str
    min_args: int
    max_args: int | None  # None: any number from min_args on
    signature: str
    doc: str
    unit_rule: UnitRule
    # Both None only for initial() and final(), which the emitter and interpreter handle.
    emit: Callable[[Sequence[str]], str] | None
    apply: Callable[[Sequence[Array]], Array] | None
    units: str = ""  # the unit rule in words, for the docs
    example: str = ""  # an expression that uses it (checked by the tests)


#: Functions whose argument is a name read at another moment of the episode.
EPISODE_FUNCTIONS: Final = frozenset({"initial", "final"})


def _fn(
    name: str,
    arity: tuple[int, int | None],
    signature: str,
    doc: str,
    rule: UnitRule,
    emit: Callable[[Sequence[str]], str] | None,
    apply: Callable[[Sequence[Array]], Array] | None,
) -> tuple[str, FunctionDef]:
    return name, FunctionDef(name, arity[0], arity[1], signature, doc, rule, emit, apply)


def _ufunc(
    name: str, arg: str, doc: str, rule: UnitRule, numpy: str, func: Callable[[Array], Array]
) -> tuple[str, FunctionDef]:
    """A function of one argument that numpy computes elementwise, as ``np.<numpy>``."""
    return _fn(name, (1, 1), f"{name}({arg})", doc, rule, np_call(f"np.{numpy}"), unary(func))


_TABLE: Final[dict[str, FunctionDef]] = (
    dict(
        [
            _ufunc("abs", "x", "absolute value", rule_same, "abs", np.abs),
            _ufunc("sqrt", "x", "square root", rule_sqrt, "sqrt", np.sqrt),
            _fn("hypot", (2, 2), "hypot(a, b)", "sqrt(a**2 + b**2)", rule_compatible,
                np_call("np.hypot"), lambda a: np.hypot(a[0], a[1])),
            _fn("atan2", (2, 2), "atan2(y, x)", "angle of the vector (x, y)", rule_atan2,
                np_call("np.arctan2"), lambda a: np.arctan2(a[0], a[1])),
            _ufunc("sin", "a", "sine", rule_trig, "sin", np.sin),
            _ufunc("cos", "a", "cosine", rule_trig, "cos", np.cos),
            _ufunc("tan", "a", "tangent", rule_trig, "tan", np.tan),
            _ufunc("asin", "x", "arc sine, an angle", rule_inverse_trig, "arcsin", np.arcsin),
            _ufunc("acos", "x", "arc cosine, an angle", rule_inverse_trig, "arccos", np.arccos),
            _ufunc("atan", "x", "arc tangent, an angle", rule_inverse_trig, "arctan", np.arctan),
            _ufunc("exp", "x", "exponential of a plain number", rule_plain, "exp", np.exp),
            _ufunc("log", "x", "natural logarithm of a plain number", rule_plain, "log", np.log),
            _fn("min", (2, None), "min(a, b, ...)", "smallest argument", rule_compatible,
                nest("np.minimum"), fold(np.minimum)),
            _fn("max", (2, None), "max(a, b, ...)", "largest argument", rule_compatible,
                nest("np.maximum"), fold(np.maximum)),
            _fn("clip", (3, 3), "clip(x, lo, hi)", "x limited to [lo, hi]", rule_compatible,
                np_call("np.clip"), lambda a: np.clip(a[0], a[1], a[2])),
            _ufunc("sign", "x", "-1, 0 or 1", rule_sign, "sign", np.sign),
            _fn("angle_diff", (2, 2), "angle_diff(a, b)", "a - b wrapped into [-pi, pi)",
                rule_angles,
                lambda a: emit_wrap(f"{a[0]} - {a[1]}"),
                lambda a: wrap(a[0] - a[1])),
            _fn("wrap_angle", (1, 1), "wrap_angle(a)", "a wrapped into [-pi, pi)",
                rule_angles,
                lambda a: emit_wrap(a[0]),
                lambda a: wrap(a[0])),
            _fn("min_travel_time", (4, 4), "min_travel_time(distance, v0, v_max, a_max)",
                "least time to cover distance from speed v0 with top speed v_max and"
                " acceleration limit a_max, not stopping at the end (a lower bound, in s)",
                rule_travel_time, emit_travel_time, travel_time),
            _fn("initial", (1, 1), "initial(name)",
                "the value of a name at the start of the episode", rule_same, None, None),
            _fn("final", (1, 1), "final(name)",
                "the value of a name (a state variable, or t) at the end of the episode (in"
                " features, reflections and metrics)", rule_same, None, None),
        ]
    )
)  # fmt: skip

# For the docs (`rpllearn docs` writes docs/expressions.md from them): how each function
# treats units, and an example.
_UNITS_AND_EXAMPLES: Final[Mapping[str, tuple[str, str]]] = {
    "abs": ("the unit of x", "abs(y) > 4 m"),
    "sqrt": ("the square root of the unit of x", "sqrt(x**2 + y**2)"),
    "hypot": ("compatible units; the unit of a", "hypot(x - initial(x), y - initial(y))"),
    "atan2": ("compatible units; an angle", "atan2(y - initial(y), x - initial(x))"),
    "sin": ("an angle or a plain number; a plain number", "sin(theta)"),
    "cos": ("an angle or a plain number; a plain number", "cos(theta) * v_trans"),
    "tan": ("an angle or a plain number; a plain number", "tan(10 deg)"),
    "asin": ("a plain number; an angle", "asin(0.5)"),
    "acos": ("a plain number; an angle", "acos(0.5)"),
    "atan": ("a plain number; an angle", "atan(y / x)"),
    "exp": ("a plain number; a plain number", "exp(-t / 1 s)"),
    "log": ("a plain number; a plain number", "log(v_trans / 1 m/s)"),
    "min": ("compatible units; the unit of the first", "min(v_trans, 0.5 m/s)"),
    "max": ("compatible units; the unit of the first", "max(abs(x), abs(y))"),
    "clip": ("compatible units; the unit of x", "clip(c_trans, -0.5 m/s, 0.5 m/s)"),
    "sign": ("any unit; a plain number", "sign(v_rot) * 1 rad/s"),
    "angle_diff": ("angles (plain numbers are radians); an angle",
                   "abs(angle_diff(theta, initial(theta))) < 2 deg"),
    "wrap_angle": ("an angle; an angle", "wrap_angle(theta + 180 deg)"),
    "min_travel_time": (
        "X, X/time, X/time, X/time**2 for any X; a time",
        "min_travel_time(hypot(x - initial(x), y - initial(y)), 0 m/s, 1.2 m/s, 1.5 m/s**2)",
    ),
    "initial": ("the unit of the name", "x - initial(x)"),
    "final": ("the unit of the name", "final(x) - initial(x)"),
}  # fmt: skip

#: The functions an expression may call, by name.
FUNCTIONS: Final[Mapping[str, FunctionDef]] = MappingProxyType(
    {
        name: dataclasses.replace(f, units=_UNITS_AND_EXAMPLES[name][0],
                                  example=_UNITS_AND_EXAMPLES[name][1])
        for name, f in _TABLE.items()
    }
)  # fmt: skip


def check_arity(
    fdef: FunctionDef, call_span: tuple[int, int], arg_spans: Sequence[tuple[int, int]]
) -> None:
    """E106 unless the call has as many arguments as ``fdef`` takes."""
    count = len(arg_spans)
    if count >= fdef.min_args and (fdef.max_args is None or count <= fdef.max_args):
        return
    if fdef.max_args is None:
        wanted = f"at least {fdef.min_args}"
    elif fdef.min_args == fdef.max_args:
        wanted = str(fdef.min_args)
    else:  # pragma: no cover - no such function yet
        wanted = f"{fdef.min_args} to {fdef.max_args}"
    plural = "" if wanted == "1" else "s"
    message = f"{fdef.name}() takes {wanted} argument{plural}, got {count}: {fdef.signature}"
    if fdef.max_args is not None and count > fdef.max_args:
        start, length = arg_spans[fdef.max_args]
        raise ExprError("E106", message, start, length)
    raise ExprError("E106", message, call_span[0], call_span[1])
