"""The expression language of specs: parse, dimension-check and lower to numpy source.

Conditions and features are short strings such as ``t - t_start > 10 s`` or
``hypot(x - initial(x), y - initial(y))``. The syntax is a small subset of Python expressions
plus *quantity literals* (``5 s``, ``2 deg``, ``0.6 m/s``), parsed with :mod:`ast` against an
allow-list and turned into this module's own frozen dataclasses (:data:`Expr`). Every node keeps
its character offset and length in the original source, so each :class:`ExprError` can be shown
with a caret under the offending token.

Untrusted text is bounded before Python's parser sees it (length, bracket depth, characters),
and the tree is bounded after (node count, depth). Nothing here ever ``eval``\\s or ``exec``\\s:
:func:`emit_numpy` produces source text for the code generator and :func:`evaluate` is a
tree-walking interpreter used to cross-check it.

Dimension checking follows pint, so an angle is compatible with a plain number (the radian is
dimensionless) but never with a length or a time.

The callable functions are listed in :data:`FUNCTIONS`: elementwise math (``abs``, ``sqrt``,
``hypot``, trigonometry, ``min``, ``max``, ``clip``...), angle wrapping (``angle_diff``,
``wrap_angle``), ``initial(name)``, and ``min_travel_time(distance, v0, v_max, a_max)``, the least
time to cover a distance from speed ``v0`` under a top speed and an acceleration limit, without
stopping at the end. It is a lower bound usable in conditions such as
``min_travel_time(hypot(x_goal - x, y_goal - y), v_trans, 0.6 m/s, 0.5 m/s**2) > t_max - t``,
works for any dimension of ``distance`` (metres with m/s and m/s**2, or degrees with deg/s and
deg/s**2 for turning) and gives a time in seconds; see :func:`_travel_time` for the formula.

Error codes: E101 too long, E102 too many nodes or too deeply nested, E103 syntax error,
E104 construct not allowed, E105 unknown function, E106 wrong number of arguments,
E107 unknown name, E108 incompatible units, E109 unknown unit in a quantity literal,
E110 condition used as a quantity or quantity used as a condition, E111 number out of range
or exponent not allowed.
"""

from __future__ import annotations

import ast
import bisect
import dataclasses
import difflib
import keyword
import math
import re
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType
from typing import Any, Final, TypeAlias

import numpy as np
import pint
from numpy.typing import NDArray

from rpllearn.errors import ExprError
from rpllearn.spec.units import (
    dimension_name,
    dimensionless,
    format_unit,
    is_compatible,
    parse_unit,
    radian,
    si_factor,
)

__all__ = [
    "EPISODE_FUNCTIONS",
    "FUNCTIONS",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_EXPR_LENGTH",
    "MAX_NODES",
    "Binary",
    "BoolOp",
    "Call",
    "Compare",
    "Expr",
    "ExprType",
    "FunctionDef",
    "IfExp",
    "Name",
    "Not",
    "Num",
    "Unary",
    "check_condition",
    "check_expr",
    "check_quantity",
    "emit_numpy",
    "evaluate",
    "final_names_used",
    "initial_names_used",
    "name_uses",
    "names_used",
    "parse_expr",
]

MAX_EXPR_LENGTH: Final = 2000
MAX_NODES: Final = 500
MAX_DEPTH: Final = 50
#: Largest absolute exponent of ``**``; larger powers are never needed and overflow easily.
MAX_EXPONENT: Final = 8
# Largest denominator of a fractional exponent (``x ** (1/2)``).
_MAX_EXPONENT_DENOMINATOR: Final = 8


# --------------------------------------------------------------------------------------------
# The tree


@dataclass(frozen=True)
class _Node:
    # Location fields do not take part in equality, so the same expression written with
    # different spacing compares equal.
    offset: int = field(default=0, kw_only=True, compare=False)
    length: int = field(default=1, kw_only=True, compare=False)
    text: str = field(default="", kw_only=True, compare=False, repr=False)


@dataclass(frozen=True)
class Num(_Node):
    """A number, or a quantity literal such as ``2 deg`` (``value`` is in ``unit``, not SI)."""

    value: float
    unit: str | None = None


@dataclass(frozen=True)
class Name(_Node):
    """A state variable, parameter, feature, ``t`` or ``t_start``."""

    id: str


@dataclass(frozen=True)
class Unary(_Node):
    """``-operand`` or ``+operand``."""

    op: str
    operand: Expr


@dataclass(frozen=True)
class Binary(_Node):
    """``left op right`` with ``op`` one of ``+ - * / **``."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Compare(_Node):
    """A comparison chain ``a < b <= c``: ``len(operands) == len(ops) + 1``."""

    ops: tuple[str, ...]
    operands: tuple[Expr, ...]


@dataclass(frozen=True)
class BoolOp(_Node):
    """``a and b and ...`` or ``a or b or ...``."""

    op: str
    values: tuple[Expr, ...]


@dataclass(frozen=True)
class Not(_Node):
    """``not operand``."""

    operand: Expr


@dataclass(frozen=True)
class Call(_Node):
    """A call of a function from :data:`FUNCTIONS`."""

    func: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class IfExp(_Node):
    """``body if test else orelse``."""

    test: Expr
    body: Expr
    orelse: Expr


Expr: TypeAlias = Num | Name | Unary | Binary | Compare | BoolOp | Not | Call | IfExp


@dataclass(frozen=True)
class ExprType:
    """The type of an expression: a condition (``is_bool``) or a quantity in ``unit``."""

    is_bool: bool
    unit: pint.Unit | None


_BOOL: Final = ExprType(True, None)


# --------------------------------------------------------------------------------------------
# The function table

# Values of the interpreter: float arrays for quantities, bool arrays for conditions.
_Array: TypeAlias = NDArray[Any]
_UnitRule: TypeAlias = Callable[["Call", Sequence[pint.Unit]], pint.Unit]


@dataclass(frozen=True)
class FunctionDef:
    """One entry of the function table: arity, unit rule, numpy lowering and interpreter."""

    name: str
    min_args: int
    max_args: int | None  # None: any number from min_args on
    signature: str
    doc: str
    unit_rule: _UnitRule
    # Both None only for initial() and final(), which the emitter and interpreter handle.
    emit: Callable[[Sequence[str]], str] | None
    apply: Callable[[Sequence[_Array]], _Array] | None
    units: str = ""  # the unit rule in words, for the docs
    example: str = ""  # an expression that uses it (checked by the tests)


def _as_unit(value: object) -> pint.Unit:
    # Pint's arithmetic on units is typed loosely; narrow it once, here.
    if not isinstance(value, pint.Unit):  # pragma: no cover - pint always returns a Unit
        raise TypeError(f"unexpected pint result {type(value).__name__}")
    return value


def _describe(unit: pint.Unit) -> str:
    return f"'{format_unit(unit)}' ({dimension_name(unit)})"


def _in(node: _Node) -> str:
    return f" in '{node.text}'" if node.text else ""


def _rule_same(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    return units[0]


def _rule_compatible(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    for arg, unit in zip(call.args[1:], units[1:], strict=True):
        if not is_compatible(unit, units[0]):
            raise ExprError(
                "E108",
                f"unit {_describe(unit)} is not compatible with {_describe(units[0])}"
                f" in the arguments of {call.func}(){_in(call)}",
                arg.offset,
                arg.length,
            )
    return units[0]


def _rule_sqrt(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    return _as_unit(units[0] ** 0.5)


def _rule_atan2(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    _rule_compatible(call, units)
    return radian


def _need_plain(call: Call, units: Sequence[pint.Unit], what: str) -> None:
    for arg, unit in zip(call.args, units, strict=True):
        if not is_compatible(unit, dimensionless):
            raise ExprError(
                "E108",
                f"{call.func}() needs {what}, got {_describe(unit)}{_in(call)}",
                arg.offset,
                arg.length,
            )


def _rule_trig(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    _need_plain(call, units, "an angle or a plain number")
    return dimensionless


def _rule_inverse_trig(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    _need_plain(call, units, "a plain number")
    return radian


def _rule_plain(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    _need_plain(call, units, "a plain number")
    return dimensionless


def _rule_sign(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    return dimensionless


def _rule_angles(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    # Plain numbers pass (pint: the radian is 1) and are taken as radians.
    _need_plain(call, units, "angles")
    return radian


_SECOND: Final = parse_unit("s")
# The parameters of min_travel_time() and the power of time that separates each from distance.
_TRAVEL_PARAMS: Final = (("distance", 0), ("v0", 1), ("v_max", 1), ("a_max", 2))


def _rule_travel_time(call: Call, units: Sequence[pint.Unit]) -> pint.Unit:
    """Distance in some dimension X, speeds in X/time, acceleration in X/time**2; a time.

    Each argument implies an X; the largest group of arguments that agree on it (the earliest
    on a tie) sets X, so the caret lands on the odd one out, e.g. on ``1 s`` in
    ``min_travel_time(1 m, 1 m/s, 1 m/s, 1 s)``.
    """
    implied = [
        _as_unit(unit * _SECOND**power)
        for unit, (_, power) in zip(units, _TRAVEL_PARAMS, strict=True)
    ]
    agree = [sum(is_compatible(a, b) for b in implied) for a in implied]
    ref = agree.index(max(agree))
    for arg, unit, dim, (param, power) in zip(
        call.args, units, implied, _TRAVEL_PARAMS, strict=True
    ):
        if not is_compatible(dim, implied[ref]):
            expected = _as_unit(implied[ref] / _SECOND**power)
            raise ExprError(
                "E108",
                f"{call.func}() needs {param} in {dimension_name(expected)} to match "
                f"{_TRAVEL_PARAMS[ref][0]} in {_describe(units[ref])}, got {_describe(unit)}"
                f"{_in(call)}",
                arg.offset,
                arg.length,
            )
    return _SECOND


def _nest(func: str) -> Callable[[Sequence[str]], str]:
    def emit(args: Sequence[str]) -> str:
        out = args[0]
        for arg in args[1:]:
            out = f"{func}({out}, {arg})"
        return out

    return emit


def _np_call(func: str) -> Callable[[Sequence[str]], str]:
    def emit(args: Sequence[str]) -> str:
        return f"{func}({', '.join(args)})"

    return emit


def _reduce(func: Callable[[_Array, _Array], _Array]) -> Callable[[Sequence[_Array]], _Array]:
    def apply(args: Sequence[_Array]) -> _Array:
        out = args[0]
        for arg in args[1:]:
            out = func(out, arg)
        return out

    return apply


def _wrap(a: _Array) -> _Array:
    out: _Array = a - 6.283185307179586 * np.floor((a + 3.141592653589793) * 0.15915494309189535)
    return out


#: Functions whose argument is a name read at another moment of the episode.
EPISODE_FUNCTIONS: Final = frozenset({"initial", "final"})


def _emit_wrap(arg: str) -> str:
    """Numpy source wrapping ``arg`` into [-pi, pi): ``a - 2 pi floor((a + pi) / 2 pi)``.

    The interpreter's arithmetic, about three times cheaper than ``np.remainder``; the
    result may pass an end of the interval by a rounding error. ``arg`` is evaluated
    once: it is the argument of the lambda.
    """
    return (
        "(lambda _a: _a - 6.283185307179586 * np.floor((_a + 3.141592653589793)"
        f" * 0.15915494309189535))({arg})"
    )


def _travel_time(args: Sequence[_Array]) -> _Array:
    """``min_travel_time(distance, v0, v_max, a_max)`` over SI arrays.

    The least time to cover ``distance`` starting at speed ``v0`` along it, with top speed
    ``v_max`` and acceleration limit ``a_max``, without having to stop at the end: accelerate
    to ``v_max``, then cruise. ``v0`` is clipped into ``[0, v_max]`` (moving away, or faster
    than allowed, is treated as the bounding case) and a negative ``distance`` counts as 0, so
    the result is a lower bound, never below ``distance / v_max`` and never negative. With
    ``u`` the clipped speed and ``x`` the distance, reaching ``v_max`` takes
    ``r = (v_max - u) / a_max`` and the distance ``e = (v_max**2 - u**2) / (2 a_max)``; the
    time is ``r + (x - e) / v_max`` if ``x >= e``, else ``(sqrt(u**2 + 2 a_max x) - u) / a_max``,
    computed as ``2 x / (sqrt(u**2 + 2 a_max x) + u)`` so that short distances keep their
    precision (the subtraction would cancel) and ``x = u = 0`` gives 0.

    Limits must be positive: ``v_max <= 0``, ``a_max <= 0`` or a nan argument give nan, never
    an error. An infinite ``a_max`` or ``v_max`` means no such limit. :func:`_emit_travel_time`
    is the same arithmetic in the same order, so emitted and interpreted results are equal bit
    for bit; the emitted numpy is quiet for finite arguments and finite positive limits, and
    otherwise may warn (as ``x / 0`` does) while giving the same result.
    """
    d, v0, v_max, a_max = args
    x = np.maximum(d, 0.0)
    u = np.minimum(np.maximum(v0, 0.0), v_max)
    r = (v_max - u) / a_max
    e = (v_max - u) * (v_max + u) / (2.0 * a_max)
    # u**2 + 2 a x >= 0 for valid limits; the max only keeps masked lanes (a < 0) quiet.
    w = np.sqrt(np.maximum(u * u + 2.0 * a_max * x, 0.0)) + u
    # w is 0 only for x = u = 0, where the time is 0; a nan w stays nan.
    t = np.where(x >= e, r + (x - e) / v_max, 2.0 * x / np.where(w == 0.0, 1.0, w))
    out: _Array = np.where((v_max > 0.0) & (a_max > 0.0), t, np.nan)
    return out


def _emit_travel_time(args: Sequence[str]) -> str:
    """Numpy source of :func:`_travel_time`; each argument is evaluated once.

    The arguments and the intermediate values are parameters of nested lambdas (``_d, _v,
    _m, _a``, then ``_x, _u``, ``_r, _e`` and ``_w``). The argument texts are evaluated
    outside every lambda, so they cannot clash with these names. Both branches of the inner
    ``np.where`` are finite for finite arguments and finite positive limits, so nothing warns.
    """
    d, v0, v_max, a_max = args
    return (
        "(lambda _d, _v, _m, _a: np.where((_m > 0.0) & (_a > 0.0),"
        " (lambda _x, _u: (lambda _r, _e: np.where(_x >= _e, _r + (_x - _e) / _m,"
        " (lambda _w: 2.0 * _x / np.where(_w == 0.0, 1.0, _w))"
        "(np.sqrt(np.maximum(_u * _u + 2.0 * _a * _x, 0.0)) + _u)))"
        "((_m - _u) / _a, (_m - _u) * (_m + _u) / (2.0 * _a)))"
        "(np.maximum(_d, 0.0), np.minimum(np.maximum(_v, 0.0), _m)), np.nan))"
        f"({d}, {v0}, {v_max}, {a_max})"
    )


def _fn(
    name: str,
    arity: tuple[int, int | None],
    signature: str,
    doc: str,
    rule: _UnitRule,
    emit: Callable[[Sequence[str]], str] | None,
    apply: Callable[[Sequence[_Array]], _Array] | None,
) -> tuple[str, FunctionDef]:
    return name, FunctionDef(name, arity[0], arity[1], signature, doc, rule, emit, apply)


def _unary(func: Callable[[_Array], _Array]) -> Callable[[Sequence[_Array]], _Array]:
    return lambda args: func(args[0])


_TABLE: Final[dict[str, FunctionDef]] = (
    dict(
        [
            _fn("abs", (1, 1), "abs(x)", "absolute value", _rule_same,
                _np_call("np.abs"), _unary(np.abs)),
            _fn("sqrt", (1, 1), "sqrt(x)", "square root", _rule_sqrt,
                _np_call("np.sqrt"), _unary(np.sqrt)),
            _fn("hypot", (2, 2), "hypot(a, b)", "sqrt(a**2 + b**2)", _rule_compatible,
                _np_call("np.hypot"), lambda a: np.hypot(a[0], a[1])),
            _fn("atan2", (2, 2), "atan2(y, x)", "angle of the vector (x, y)", _rule_atan2,
                _np_call("np.arctan2"), lambda a: np.arctan2(a[0], a[1])),
            _fn("sin", (1, 1), "sin(a)", "sine", _rule_trig,
                _np_call("np.sin"), _unary(np.sin)),
            _fn("cos", (1, 1), "cos(a)", "cosine", _rule_trig,
                _np_call("np.cos"), _unary(np.cos)),
            _fn("tan", (1, 1), "tan(a)", "tangent", _rule_trig,
                _np_call("np.tan"), _unary(np.tan)),
            _fn("asin", (1, 1), "asin(x)", "arc sine, an angle", _rule_inverse_trig,
                _np_call("np.arcsin"), _unary(np.arcsin)),
            _fn("acos", (1, 1), "acos(x)", "arc cosine, an angle", _rule_inverse_trig,
                _np_call("np.arccos"), _unary(np.arccos)),
            _fn("atan", (1, 1), "atan(x)", "arc tangent, an angle", _rule_inverse_trig,
                _np_call("np.arctan"), _unary(np.arctan)),
            _fn("exp", (1, 1), "exp(x)", "exponential of a plain number", _rule_plain,
                _np_call("np.exp"), _unary(np.exp)),
            _fn("log", (1, 1), "log(x)", "natural logarithm of a plain number", _rule_plain,
                _np_call("np.log"), _unary(np.log)),
            _fn("min", (2, None), "min(a, b, ...)", "smallest argument", _rule_compatible,
                _nest("np.minimum"), _reduce(np.minimum)),
            _fn("max", (2, None), "max(a, b, ...)", "largest argument", _rule_compatible,
                _nest("np.maximum"), _reduce(np.maximum)),
            _fn("clip", (3, 3), "clip(x, lo, hi)", "x limited to [lo, hi]", _rule_compatible,
                _np_call("np.clip"), lambda a: np.clip(a[0], a[1], a[2])),
            _fn("sign", (1, 1), "sign(x)", "-1, 0 or 1", _rule_sign,
                _np_call("np.sign"), _unary(np.sign)),
            _fn("angle_diff", (2, 2), "angle_diff(a, b)", "a - b wrapped into [-pi, pi)",
                _rule_angles,
                lambda a: _emit_wrap(f"{a[0]} - {a[1]}"),
                lambda a: _wrap(a[0] - a[1])),
            _fn("wrap_angle", (1, 1), "wrap_angle(a)", "a wrapped into [-pi, pi)",
                _rule_angles,
                lambda a: _emit_wrap(a[0]),
                lambda a: _wrap(a[0])),
            _fn("min_travel_time", (4, 4), "min_travel_time(distance, v0, v_max, a_max)",
                "least time to cover distance from speed v0 with top speed v_max and"
                " acceleration limit a_max, not stopping at the end (a lower bound, in s)",
                _rule_travel_time, _emit_travel_time, _travel_time),
            _fn("initial", (1, 1), "initial(name)",
                "the value of a name at the start of the episode", _rule_same, None, None),
            _fn("final", (1, 1), "final(name)",
                "the value of a name at the end of the episode (in features, reflections and"
                " metrics)", _rule_same, None, None),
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


# --------------------------------------------------------------------------------------------
# Parsing

# A number as Python writes it; hexadecimal, octal, binary and imaginary numbers are matched
# only so that they are not mistaken for a decimal number followed by a unit.
_NUMBER_RE: Final = re.compile(
    r"0[xXoObB][0-9a-fA-F_]*"
    r"|(?P<dec>(?:[0-9][0-9_]*\.?[0-9_]*|\.[0-9][0-9_]*)(?:[eE][+-]?[0-9][0-9_]*)?)(?P<imag>[jJ])?"
)
_IDENT_RE: Final = re.compile(r"[^\W\d]\w*")
# A unit right after a number: names joined by * or /, each with an optional integer power,
# without spaces; ``2 m / s`` is therefore (2 m) / s, with ``s`` a name.
_UNIT_PART: Final = r"[A-Za-z_][A-Za-z0-9_]*(?:(?:\*\*|\^)-?[0-9]+)?"
_UNIT_RE: Final = re.compile(rf" *(?P<unit>{_UNIT_PART}(?:[*/](?!\*){_UNIT_PART})*)")
_KEYWORDS: Final = frozenset(keyword.kwlist)

# Whitespace that may split a long YAML string over lines; each becomes one space so the
# expression stays on one line and offsets do not move.
_SPACES: Final = str.maketrans({"\t": " ", "\n": " ", "\r": " ", "\f": " ", "\v": " "})

_BINOPS: Final[Mapping[type[ast.operator], str]] = {
    ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**",
}  # fmt: skip
_FORBIDDEN_BINOPS: Final[Mapping[type[ast.operator], str]] = {
    ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitAnd: "&", ast.BitOr: "|", ast.BitXor: "^",
}  # fmt: skip
_CMPOPS: Final[Mapping[type[ast.cmpop], str]] = {
    ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=",
}  # fmt: skip
_FORBIDDEN_CMPOPS: Final[Mapping[type[ast.cmpop], str]] = {
    ast.Is: r"is", ast.IsNot: r"is\s+not", ast.In: r"in", ast.NotIn: r"not\s+in",
}  # fmt: skip
_FORBIDDEN_NODES: Final[Mapping[type[ast.AST], str]] = {
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Lambda: "lambda is not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.JoinedStr: "strings are not allowed",
    ast.List: "list literals are not allowed",
    ast.Tuple: "tuples are not allowed",
    ast.Dict: "dict literals are not allowed",
    ast.Set: "set literals are not allowed",
    ast.Starred: "starred expressions are not allowed",
    ast.NamedExpr: "assignment expressions (:=) are not allowed",
    ast.Await: "await is not allowed",
    ast.Yield: "yield is not allowed",
    ast.YieldFrom: "yield is not allowed",
    ast.Slice: "slices are not allowed",
}
# Nodes that are not counted towards MAX_NODES: operator and context markers.
_MARKERS: Final = (ast.expr_context, ast.operator, ast.unaryop, ast.cmpop, ast.boolop)


@dataclass(frozen=True)
class _Literal:
    """A quantity literal found in the source, replaced by a placeholder of the same length."""

    offset: int
    length: int
    number: str
    unit: str
    unit_offset: int


def _find_literals(text: str) -> list[_Literal]:
    """Find ``<number> <unit>`` literals, skipping identifiers and keywords."""
    found: list[_Literal] = []
    pos = 0
    while pos < len(text):
        ident = _IDENT_RE.match(text, pos)
        if ident is not None:
            pos = ident.end()
            continue
        num = _NUMBER_RE.match(text, pos)
        if num is None:
            pos += 1
            continue
        pos = num.end()
        if num.group("dec") is None or num.group("imag") is not None:
            continue
        unit = _UNIT_RE.match(text, pos)
        if unit is None:
            continue
        first = re.match(r"[A-Za-z_0-9]*", unit.group("unit"))
        if first is not None and first.group() in _KEYWORDS:
            continue  # ``1 if c else 2``, ``x > 1 and y``
        end = unit.end()
        # Neither end may touch an identifier character, or the placeholder would merge
        # with it into one name (``x.5 s``, ``5 sé``); Python reports such text instead.
        start = num.start()
        if start > 0 and ("a" + text[start - 1]).isidentifier():
            continue
        if end < len(text) and ("a" + text[end]).isidentifier():
            continue
        found.append(
            _Literal(
                offset=num.start(),
                length=end - num.start(),
                number=num.group(),
                unit=unit.group("unit"),
                unit_offset=unit.start("unit"),
            )
        )
        pos = end
    return found


def _prescan(source: str) -> str:
    """Checks on the raw text that protect Python's parser; returns the one-line text."""
    if len(source) > MAX_EXPR_LENGTH:
        raise ExprError(
            "E101",
            f"expression is {len(source)} characters long, the limit is {MAX_EXPR_LENGTH}",
            MAX_EXPR_LENGTH,
            len(source) - MAX_EXPR_LENGTH,
        )
    try:
        source.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ExprError("E103", "expression is not valid text", exc.start, 1) from None
    text = source.translate(_SPACES)
    if not text.strip():
        raise ExprError("E103", "expression is empty", 0, max(1, len(source)))
    depth = 0
    for i, ch in enumerate(text):
        if ch < " " or ch == "\x7f":
            raise ExprError("E103", f"invalid character {ch!r} in expression", i, 1)
        if ch in "'\"":
            raise ExprError("E104", "strings are not allowed", i, 1)
        if ch == "#":
            raise ExprError("E104", "comments are not allowed", i, 1)
        if ch in "([{":
            depth += 1
            # Python's parser recurses on brackets; stop long before it could.
            if depth > MAX_DEPTH:
                raise ExprError("E102", f"brackets are nested more than {MAX_DEPTH} deep", i, 1)
        elif ch in ")]}" and depth > 0:
            depth -= 1
    return text


class _Converter:
    """Turns a Python ``ast`` tree into :data:`Expr`, mapping offsets to the original text."""

    def __init__(self, source: str, processed: str, literals: Sequence[_Literal]) -> None:
        self.source = source
        self.processed = processed
        self.literals = {lit.offset: lit for lit in literals}
        # ast column offsets count UTF-8 bytes; error offsets count characters.
        self.byte_starts: list[int] | None = None
        if not processed.isascii():
            starts = [0]
            for ch in processed:
                starts.append(starts[-1] + len(ch.encode("utf-8")))
            self.byte_starts = starts

    def char(self, byte_offset: int | None) -> int:
        if byte_offset is None:
            return 0
        if self.byte_starts is None:
            return byte_offset
        return bisect.bisect_left(self.byte_starts, byte_offset)

    def span(self, node: ast.AST) -> tuple[int, int]:
        start = self.char(getattr(node, "col_offset", 0))
        end = self.char(getattr(node, "end_col_offset", None) or 0)
        return start, max(1, end - start)

    def loc(self, node: ast.AST) -> dict[str, Any]:
        start, length = self.span(node)
        return {"offset": start, "length": length, "text": self.source[start : start + length]}

    def fail(self, code: str, message: str, node: ast.AST) -> ExprError:
        start, length = self.span(node)
        return ExprError(code, message, start, length)

    def between(self, left: ast.AST, right: ast.AST, pattern: str) -> tuple[int, int]:
        """Locate an operator token between two operands (the ast does not record it)."""
        start = self.span(left)[0] + self.span(left)[1]
        end = self.span(right)[0]
        match = re.search(pattern, self.processed[start:end])
        if match is None:  # pragma: no cover - the operator is always between its operands
            return start, max(1, end - start)
        return start + match.start(), max(1, match.end() - match.start())

    def limits(self, tree: ast.AST) -> None:
        """Enforce MAX_NODES and MAX_DEPTH without recursion (the tree may be deep)."""
        count = 0
        stack: list[tuple[ast.AST, int]] = [(tree, 0)]
        while stack:
            node, depth = stack.pop()
            if isinstance(node, _MARKERS):
                continue
            count += 1
            if count > MAX_NODES:
                raise ExprError(
                    "E102",
                    f"expression has more than {MAX_NODES} parts",
                    0,
                    max(1, len(self.source)),
                )
            if depth > MAX_DEPTH:
                raise self.fail(
                    "E102", f"expression is nested more than {MAX_DEPTH} levels deep", node
                )
            stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))

    def convert(self, node: ast.expr) -> Expr:
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not):
                return Not(self.convert(node.operand), **self.loc(node))
            if isinstance(node.op, ast.Invert):
                raise ExprError("E104", "operator '~' is not allowed", self.span(node)[0], 1)
            op = "-" if isinstance(node.op, ast.USub) else "+"
            return Unary(op, self.convert(node.operand), **self.loc(node))
        if isinstance(node, ast.BinOp):
            return self.binop(node)
        if isinstance(node, ast.BoolOp):
            op = "and" if isinstance(node.op, ast.And) else "or"
            values = tuple(self.convert(v) for v in node.values)
            return BoolOp(op, values, **self.loc(node))
        if isinstance(node, ast.Compare):
            return self.compare(node)
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, ast.IfExp):
            return IfExp(
                test=self.convert(node.test),
                body=self.convert(node.body),
                orelse=self.convert(node.orelse),
                **self.loc(node),
            )
        raise self.forbidden(node)

    def forbidden(self, node: ast.expr) -> ExprError:
        message = _FORBIDDEN_NODES.get(type(node), f"'{type(node).__name__}' is not allowed")
        if isinstance(node, ast.Attribute | ast.Subscript):
            # Point at ``.attr`` or ``[index]``, after the value.
            value_start, value_length = self.span(node.value)
            start, length = self.span(node)
            after = value_start + value_length
            return ExprError("E104", message, after, start + length - after)
        return self.fail("E104", message, node)

    def constant(self, node: ast.Constant) -> Num:
        value = node.value
        if isinstance(value, str | bytes):
            raise self.fail("E104", "strings are not allowed", node)
        if isinstance(value, complex):
            raise self.fail("E104", "complex numbers are not allowed", node)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail("E104", f"the constant {value!r} is not allowed", node)
        return self.number(value, None, node)

    def number(self, value: float | int, unit: str | None, node: ast.AST) -> Num:
        try:
            magnitude = float(value)
        except OverflowError:
            magnitude = math.inf
        if not math.isfinite(magnitude):
            raise self.fail("E111", "number is out of range", node)
        return Num(magnitude, unit, **self.loc(node))

    def name(self, node: ast.Name) -> Expr:
        start = self.span(node)[0]
        if node.id.startswith("_"):
            lit = self.literals.get(start)
            if lit is not None and node.id == "_" * lit.length:
                return self.literal(lit, node)
            raise self.fail("E104", f"names starting with '_' are not allowed: '{node.id}'", node)
        return Name(node.id, **self.loc(node))

    def literal(self, lit: _Literal, node: ast.Name) -> Num:
        try:
            unit = parse_unit(lit.unit)
        except ExprError as exc:
            raise ExprError("E109", exc.message, lit.unit_offset, len(lit.unit)) from None
        try:
            value = float(lit.number)
        except ValueError:
            raise ExprError(
                "E103", f"invalid number '{lit.number}'", lit.offset, len(lit.number)
            ) from None
        num = self.number(value, lit.unit, node)
        if not math.isfinite(num.value * si_factor(unit)):
            raise self.fail("E111", "quantity is out of range once converted to SI", node)
        return num

    def binop(self, node: ast.BinOp) -> Expr:
        op_type = type(node.op)
        if op_type in _FORBIDDEN_BINOPS:
            symbol = _FORBIDDEN_BINOPS[op_type]
            start, length = self.between(node.left, node.right, re.escape(symbol))
            raise ExprError("E104", f"operator '{symbol}' is not allowed", start, length)
        left = self.convert(node.left)
        right = self.convert(node.right)
        return Binary(_BINOPS[op_type], left, right, **self.loc(node))

    def compare(self, node: ast.Compare) -> Compare:
        operands = [node.left, *node.comparators]
        ops: list[str] = []
        for i, op in enumerate(node.ops):
            if type(op) in _FORBIDDEN_CMPOPS:
                pattern = _FORBIDDEN_CMPOPS[type(op)]
                start, length = self.between(operands[i], operands[i + 1], rf"\b{pattern}\b")
                word = re.sub(r"\\s\+", " ", pattern)
                raise ExprError("E104", f"operator '{word}' is not allowed", start, length)
            ops.append(_CMPOPS[type(op)])
        converted = tuple(self.convert(o) for o in operands)
        return Compare(tuple(ops), converted, **self.loc(node))

    def call(self, node: ast.Call) -> Call:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute | ast.Subscript):
                raise self.forbidden(node.func)
            raise self.fail("E104", "only functions from the function table can be called", node)
        name = node.func.id
        if name.startswith("_"):
            raise self.fail("E104", f"names starting with '_' are not allowed: '{name}'", node.func)
        fdef = FUNCTIONS.get(name)
        if fdef is None:
            close = difflib.get_close_matches(name, list(FUNCTIONS), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise self.fail("E105", f"unknown function '{name}'{hint}", node.func)
        if node.keywords:
            raise self.fail("E104", "keyword arguments are not allowed", node.keywords[0])
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise self.fail("E104", "starred arguments are not allowed", arg)
        _check_arity(fdef, self.span(node), [self.span(a) for a in node.args])
        if name in EPISODE_FUNCTIONS and not isinstance(node.args[0], ast.Name):
            raise self.fail(
                "E104", f"the argument of {name}() must be a name, e.g. {name}(x)", node.args[0]
            )
        args = tuple(self.convert(a) for a in node.args)
        return Call(name, args, **self.loc(node))


def _check_arity(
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


def parse_expr(source: str) -> Expr:
    """Parse an expression string into an :data:`Expr` tree, or raise :class:`ExprError`.

    Only syntax, allowed constructs, known functions and their arities, number ranges and the
    units of quantity literals are checked here; names and dimensions need an environment and
    are checked by :func:`check_expr`.
    """
    if not isinstance(source, str):
        raise ExprError("E103", f"an expression must be a string, not {type(source).__name__}")
    text = _prescan(source)
    literals = _find_literals(text)
    # Each literal becomes a name made of underscores, exactly as long as the literal. Users
    # cannot write names starting with '_', so the placeholder is unambiguous, and because no
    # character moves, every offset Python reports is already an offset into ``source``:
    # the offset map is the identity.
    processed = list(text)
    for lit in literals:
        processed[lit.offset : lit.offset + lit.length] = "_" * lit.length
    ptext = "".join(processed)
    try:
        with warnings.catch_warnings():
            # e.g. "'is' with a literal"; such constructs are rejected below anyway.
            warnings.simplefilter("ignore")
            tree = ast.parse(ptext, mode="eval")
    except SyntaxError as exc:
        raise _syntax_error(exc, source) from None
    except (RecursionError, MemoryError):
        raise ExprError("E102", "expression is too complex to parse", 0, len(source)) from None
    except ValueError as exc:
        raise ExprError("E103", f"invalid expression: {exc}", 0, len(source)) from None
    converter = _Converter(source, ptext, literals)
    converter.limits(tree.body)
    return converter.convert(tree.body)


def _syntax_error(exc: SyntaxError, source: str) -> ExprError:
    # SyntaxError offsets are 1-based characters; 0 or None mean "at the end of the input".
    offset = (exc.offset or 0) - 1
    if offset < 0 or (exc.lineno or 1) > 1:
        offset = len(source.rstrip())
    offset = min(offset, len(source))
    end = exc.end_offset or 0
    length = end - 1 - offset if (exc.end_lineno or 1) == (exc.lineno or 1) else 1
    message = exc.msg or "invalid syntax"
    return ExprError("E103", f"syntax error: {message}", offset, max(1, length))


# --------------------------------------------------------------------------------------------
# Dimension checking


def check_expr(expr: Expr, env: Mapping[str, pint.Unit]) -> ExprType:
    """Dimension-check ``expr``; ``env`` maps every visible name to its unit.

    Returns whether the expression is a condition or a quantity, and the quantity's unit.
    Raises :class:`ExprError` (E105-E111) at the offending node.
    """
    return _Checker(env).check(expr)


def check_condition(expr: Expr, env: Mapping[str, pint.Unit]) -> ExprType:
    """Like :func:`check_expr`, and the expression must be a condition (E110 otherwise)."""
    typ = check_expr(expr, env)
    if not typ.is_bool:
        unit = typ.unit if typ.unit is not None else dimensionless
        raise ExprError(
            "E110",
            f"expected a condition, got a quantity of unit {_describe(unit)}{_in(expr)}",
            expr.offset,
            expr.length,
        )
    return typ


def check_quantity(
    expr: Expr, env: Mapping[str, pint.Unit], expected: pint.Unit | None = None
) -> ExprType:
    """Like :func:`check_expr`; the expression must be a quantity compatible with ``expected``."""
    typ = check_expr(expr, env)
    if typ.is_bool or typ.unit is None:
        raise ExprError(
            "E110", f"expected a quantity, got a condition{_in(expr)}", expr.offset, expr.length
        )
    if expected is not None and not is_compatible(typ.unit, expected):
        raise ExprError(
            "E108",
            f"unit {_describe(typ.unit)} is not compatible with expected "
            f"{_describe(expected)}{_in(expr)}",
            expr.offset,
            expr.length,
        )
    return typ


class _Checker:
    def __init__(self, env: Mapping[str, pint.Unit]) -> None:
        self.env = env

    def quantity(self, expr: Expr, context: _Node) -> pint.Unit:
        typ = self.check(expr)
        if typ.is_bool or typ.unit is None:
            raise ExprError(
                "E110",
                f"a condition cannot be used as a quantity{_in(context)}",
                expr.offset,
                expr.length,
            )
        return typ.unit

    def condition(self, expr: Expr, context: _Node) -> None:
        typ = self.check(expr)
        if not typ.is_bool:
            unit = typ.unit if typ.unit is not None else dimensionless
            raise ExprError(
                "E110",
                f"expected a condition, got a quantity of unit {_describe(unit)}{_in(context)}",
                expr.offset,
                expr.length,
            )

    def compatible(self, left: pint.Unit, right: pint.Unit, node: Expr, context: _Node) -> None:
        if not is_compatible(left, right):
            raise ExprError(
                "E108",
                f"unit {_describe(right)} is not compatible with {_describe(left)}{_in(context)}",
                node.offset,
                node.length,
            )

    def check(self, expr: Expr) -> ExprType:
        if isinstance(expr, Num):
            if expr.unit is None:
                return ExprType(False, dimensionless)
            try:
                return ExprType(False, parse_unit(expr.unit))
            except ExprError as exc:
                raise ExprError("E109", exc.message, expr.offset, expr.length) from None
        if isinstance(expr, Name):
            return ExprType(False, self.name(expr))
        if isinstance(expr, Unary):
            return ExprType(False, self.quantity(expr.operand, expr))
        if isinstance(expr, Binary):
            return ExprType(False, self.binary(expr))
        if isinstance(expr, Compare):
            units = [self.quantity(o, expr) for o in expr.operands]
            for i in range(1, len(units)):
                self.compatible(units[i - 1], units[i], expr.operands[i], expr)
            return _BOOL
        if isinstance(expr, BoolOp):
            for value in expr.values:
                self.condition(value, expr)
            return _BOOL
        if isinstance(expr, Not):
            self.condition(expr.operand, expr)
            return _BOOL
        if isinstance(expr, Call):
            return ExprType(False, self.call(expr))
        if isinstance(expr, IfExp):
            self.condition(expr.test, expr)
            body = self.check(expr.body)
            orelse = self.check(expr.orelse)
            if body.is_bool != orelse.is_bool:
                raise ExprError(
                    "E110",
                    f"both branches must be conditions or both quantities{_in(expr)}",
                    expr.orelse.offset,
                    expr.orelse.length,
                )
            if body.unit is not None and orelse.unit is not None:
                self.compatible(body.unit, orelse.unit, expr.orelse, expr)
            return body
        raise TypeError(f"not an expression node: {type(expr).__name__}")

    def name(self, expr: Name) -> pint.Unit:
        unit = self.env.get(expr.id)
        if unit is not None:
            return unit
        if expr.id in FUNCTIONS:
            hint = f"; {expr.id} is a function, call it as {FUNCTIONS[expr.id].signature}"
        else:
            close = difflib.get_close_matches(expr.id, sorted(self.env), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ExprError("E107", f"unknown name '{expr.id}'{hint}", expr.offset, expr.length)

    def binary(self, expr: Binary) -> pint.Unit:
        left = self.quantity(expr.left, expr)
        if expr.op == "**":
            exponent = _const_exponent(expr.right)
            return _as_unit(left**exponent)
        right = self.quantity(expr.right, expr)
        if expr.op in ("+", "-"):
            self.compatible(left, right, expr.right, expr)
            return left
        if expr.op == "*":
            return _as_unit(left * right)
        if expr.op == "/":
            return _as_unit(left / right)
        raise ExprError("E104", f"operator '{expr.op}' is not allowed", expr.offset, expr.length)

    def call(self, expr: Call) -> pint.Unit:
        fdef = FUNCTIONS.get(expr.func)
        if fdef is None:
            raise ExprError("E105", f"unknown function '{expr.func}'", expr.offset, expr.length)
        _check_arity(fdef, (expr.offset, expr.length), [(a.offset, a.length) for a in expr.args])
        if expr.func in EPISODE_FUNCTIONS and not isinstance(expr.args[0], Name):
            arg = expr.args[0]
            raise ExprError(
                "E104", f"the argument of {expr.func}() must be a name", arg.offset, arg.length
            )
        units = [self.quantity(a, expr) for a in expr.args]
        return fdef.unit_rule(expr, units)


def _const_exponent(expr: Expr) -> float:
    """The value of a constant exponent (``2``, ``-1``, ``1/2``), or E111."""

    def value(node: Expr) -> float:
        if isinstance(node, Num) and node.unit is None:
            return node.value
        if isinstance(node, Unary):
            inner = value(node.operand)
            return -inner if node.op == "-" else inner
        if isinstance(node, Binary) and node.op == "/":
            num, den = value(node.left), value(node.right)
            if den == 0.0:
                raise ExprError("E111", "division by zero in an exponent", node.offset, node.length)
            return num / den
        raise ExprError(
            "E111",
            f"the exponent of '**' must be a constant plain number such as 2 or 1/2{_in(node)}",
            node.offset,
            node.length,
        )

    exponent = value(expr)
    simple = math.isfinite(exponent) and abs(exponent) <= MAX_EXPONENT
    if simple:
        fraction = Fraction(exponent).limit_denominator(_MAX_EXPONENT_DENOMINATOR)
        simple = abs(float(fraction) - exponent) <= 1e-9
    if not simple:
        raise ExprError(
            "E111",
            f"exponent {exponent:g} is not allowed; use an integer or a simple fraction "
            f"with absolute value at most {MAX_EXPONENT}",
            expr.offset,
            expr.length,
        )
    return float(Fraction(exponent).limit_denominator(_MAX_EXPONENT_DENOMINATOR))


# --------------------------------------------------------------------------------------------
# Walking, lowering and interpreting


def _children(expr: Expr) -> tuple[Expr, ...]:
    """Children in source order."""
    if isinstance(expr, Num | Name):
        return ()
    if isinstance(expr, Unary | Not):
        return (expr.operand,)
    if isinstance(expr, Binary):
        return (expr.left, expr.right)
    if isinstance(expr, Compare):
        return expr.operands
    if isinstance(expr, BoolOp):
        return expr.values
    if isinstance(expr, Call):
        return expr.args
    if isinstance(expr, IfExp):
        return (expr.body, expr.test, expr.orelse)
    raise TypeError(f"not an expression node: {type(expr).__name__}")


def _walk(expr: Expr, around: str | None = None) -> Iterator[tuple[Name, str | None]]:
    """Every name with the episode function (initial, final) it is read through, if any."""
    if isinstance(expr, Name):
        yield expr, around
        return
    if around is None and isinstance(expr, Call) and expr.func in EPISODE_FUNCTIONS:
        around = expr.func
    for child in _children(expr):
        yield from _walk(child, around)


def name_uses(expr: Expr) -> Iterator[tuple[Name, str | None]]:
    """Every name node of ``expr`` in source order, with ``"initial"`` or ``"final"`` when it
    is read through that function (else None)."""
    return _walk(expr)


def names_used(expr: Expr) -> tuple[str, ...]:
    """Names read by ``expr`` in first-use order, not counting those inside ``initial()`` or
    ``final()``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around is None))


def initial_names_used(expr: Expr) -> tuple[str, ...]:
    """Names whose episode-start value ``expr`` reads through ``initial(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "initial"))


def final_names_used(expr: Expr) -> tuple[str, ...]:
    """Names whose episode-end value ``expr`` reads through ``final(name)``."""
    return tuple(dict.fromkeys(n.id for n, around in _walk(expr) if around == "final"))


def _si_value(num: Num) -> float:
    factor = 1.0 if num.unit is None else si_factor(parse_unit(num.unit))
    value = num.value * factor
    if not math.isfinite(value):
        raise ExprError("E111", "number is out of range", num.offset, num.length)
    return value


# What a generated name may look like: an identifier with attributes or constant subscripts.
_TARGET_RE: Final = re.compile(
    r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*|\[(?:[0-9]+|'[^'\\]*'|\"[^\"\\]*\")\])*"
)


def emit_numpy(expr: Expr, env_units: Mapping[str, pint.Unit], names: Mapping[str, str]) -> str:
    """Lower ``expr`` to a fully parenthesised Python/numpy source expression in SI units.

    ``env_units`` is the environment of :func:`check_expr` (the expression is checked again,
    so nothing unchecked is ever emitted). ``names`` maps each name, and ``initial(x)`` for
    each initial value, to the source text of an SI numpy array or float, such as ``"s.x"``;
    each must be an atom (identifier, attribute or constant subscript). Literals become their
    SI magnitude. The emitted text refers to numpy as ``np``; the same input always gives the
    same string.
    """
    check_expr(expr, env_units)
    for key, target in names.items():
        if _TARGET_RE.fullmatch(target) is None:
            raise ValueError(f"generated name for {key!r} is not an atom: {target!r}")
    return _Emitter(names).emit(expr)


class _Emitter:
    def __init__(self, names: Mapping[str, str]) -> None:
        self.names = names

    def target(self, key: str, node: _Node) -> str:
        target = self.names.get(key)
        if target is None:
            raise ExprError("E107", f"no generated name for '{key}'", node.offset, node.length)
        return target

    def emit(self, expr: Expr) -> str:
        if isinstance(expr, Num):
            text = repr(_si_value(expr))
            return f"({text})" if text.startswith("-") else text
        if isinstance(expr, Name):
            return self.target(expr.id, expr)
        if isinstance(expr, Unary):
            return f"({expr.op}{self.emit(expr.operand)})"
        if isinstance(expr, Binary):
            left = self.emit(expr.left)
            if expr.op == "**":
                return f"np.power({left}, {_const_exponent(expr.right)!r})"
            return f"({left} {expr.op} {self.emit(expr.right)})"
        if isinstance(expr, Compare):
            operands = [self.emit(o) for o in expr.operands]
            parts = [f"({operands[i]} {op} {operands[i + 1]})" for i, op in enumerate(expr.ops)]
            return parts[0] if len(parts) == 1 else "(" + " & ".join(parts) + ")"
        if isinstance(expr, BoolOp):
            func = "np.logical_and" if expr.op == "and" else "np.logical_or"
            return _nest(func)([self.emit(v) for v in expr.values])
        if isinstance(expr, Not):
            return f"np.logical_not({self.emit(expr.operand)})"
        if isinstance(expr, Call):
            if expr.func in EPISODE_FUNCTIONS:
                arg = expr.args[0]
                key = f"{expr.func}({arg.id})" if isinstance(arg, Name) else ""
                return self.target(key, expr)
            fdef = FUNCTIONS[expr.func]
            if fdef.emit is None:  # pragma: no cover - only initial() has no lowering
                raise TypeError(f"no numpy lowering for {expr.func}()")
            return fdef.emit([self.emit(a) for a in expr.args])
        if isinstance(expr, IfExp):
            test, body, orelse = (self.emit(e) for e in (expr.test, expr.body, expr.orelse))
            return f"np.where({test}, {body}, {orelse})"
        raise TypeError(f"not an expression node: {type(expr).__name__}")


_COMPARE: Final[Mapping[str, Callable[[_Array, _Array], _Array]]] = {
    "<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal,
    "==": np.equal, "!=": np.not_equal,
}  # fmt: skip
_ARITH: Final[Mapping[str, Callable[[_Array, _Array], _Array]]] = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide,
}  # fmt: skip


def evaluate(
    expr: Expr,
    values: Mapping[str, _Array | float],
    initial: Mapping[str, _Array | float] | None = None,
    final: Mapping[str, _Array | float] | None = None,
) -> _Array:
    """Interpret ``expr`` over SI values (a reference for :func:`emit_numpy`, used in tests).

    ``values`` maps names to SI arrays or floats, ``initial`` maps the names read through
    ``initial()`` to their episode-start values. Returns a float or bool array (0-d for scalar
    inputs). Floating-point warnings are suppressed: the result holds nan or inf instead.
    """
    with np.errstate(all="ignore"):
        return _Interpreter(values, initial or {}, final or {}).run(expr)


class _Interpreter:
    def __init__(
        self,
        values: Mapping[str, _Array | float],
        initial: Mapping[str, _Array | float],
        final: Mapping[str, _Array | float],
    ) -> None:
        self.values = values
        self.initial = initial
        self.final = final

    def lookup(self, table: Mapping[str, _Array | float], key: str, node: _Node) -> _Array:
        if key not in table:
            raise ExprError("E107", f"no value for '{key}'", node.offset, node.length)
        return np.asarray(table[key], dtype=np.float64)

    def run(self, expr: Expr) -> _Array:
        if isinstance(expr, Num):
            return np.asarray(_si_value(expr), dtype=np.float64)
        if isinstance(expr, Name):
            return self.lookup(self.values, expr.id, expr)
        if isinstance(expr, Unary):
            operand = self.run(expr.operand)
            return np.negative(operand) if expr.op == "-" else operand
        if isinstance(expr, Binary):
            left = self.run(expr.left)
            if expr.op == "**":
                return np.power(left, _const_exponent(expr.right))
            return _ARITH[expr.op](left, self.run(expr.right))
        if isinstance(expr, Compare):
            operands = [self.run(o) for o in expr.operands]
            result = np.asarray(True)
            for i, op in enumerate(expr.ops):
                result = np.logical_and(result, _COMPARE[op](operands[i], operands[i + 1]))
            return result
        if isinstance(expr, BoolOp):
            func = np.logical_and if expr.op == "and" else np.logical_or
            return _reduce(func)([self.run(v) for v in expr.values])
        if isinstance(expr, Not):
            return np.logical_not(self.run(expr.operand))
        if isinstance(expr, Call):
            if expr.func in EPISODE_FUNCTIONS:
                arg = expr.args[0]
                name = arg.id if isinstance(arg, Name) else ""
                table = self.initial if expr.func == "initial" else self.final
                return self.lookup(table, name, expr)
            apply = FUNCTIONS[expr.func].apply
            if apply is None:  # pragma: no cover - only initial() has no interpreter
                raise TypeError(f"no interpreter for {expr.func}()")
            return apply([self.run(a) for a in expr.args])
        if isinstance(expr, IfExp):
            return np.where(self.run(expr.test), self.run(expr.body), self.run(expr.orelse))
        raise TypeError(f"not an expression node: {type(expr).__name__}")
