"""How each callable function is computed: numpy source for the generated code, and the same
arithmetic over arrays for the interpreter, so that the two agree bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Array",
    "emit_travel_time",
    "emit_wrap",
    "fold",
    "nest",
    "np_call",
    "travel_time",
    "unary",
    "wrap",
]

# Values of the interpreter: float arrays for quantities, bool arrays for conditions.
Array: TypeAlias = NDArray[Any]


def nest(func: str) -> Callable[[Sequence[str]], str]:
    """Source of a binary numpy function applied left to right: ``f(f(a, b), c)``."""

    def emit(args: Sequence[str]) -> str:
        out = args[0]
        for arg in args[1:]:
            out = f"{func}({out}, {arg})"
        return out

    return emit


def np_call(func: str) -> Callable[[Sequence[str]], str]:
    """Source of a numpy function called with every argument: ``f(a, b)``."""

    def emit(args: Sequence[str]) -> str:
        return f"{func}({', '.join(args)})"

    return emit


def fold(func: Callable[[Array, Array], Array]) -> Callable[[Sequence[Array]], Array]:
    """The interpreter's :func:`nest`: a binary function applied left to right."""

    def apply(args: Sequence[Array]) -> Array:
        out = args[0]
        for arg in args[1:]:
            out = func(out, arg)
        return out

    return apply


def wrap(a: Array) -> Array:
    """``a`` wrapped into [-pi, pi), with the arithmetic of :func:`emit_wrap`."""
    out: Array = a - 6.283185307179586 * np.floor((a + 3.141592653589793) * 0.15915494309189535)
    return out


def emit_wrap(arg: str) -> str:
    """Numpy source wrapping ``arg`` into [-pi, pi): ``a - 2 pi floor((a + pi) / 2 pi)``.

    The interpreter's arithmetic, about three times cheaper than ``np.remainder``; the
    result may pass an end of the interval by a rounding error. ``arg`` is evaluated
    once: it is the argument of the lambda.
    """
    return (
        "(lambda _a: _a - 6.283185307179586 * np.floor((_a + 3.141592653589793)"
        f" * 0.15915494309189535))({arg})"
    )


def travel_time(args: Sequence[Array]) -> Array:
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
    an error. An infinite ``a_max`` or ``v_max`` means no such limit. :func:`emit_travel_time`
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
    out: Array = np.where((v_max > 0.0) & (a_max > 0.0), t, np.nan)
    return out


def emit_travel_time(args: Sequence[str]) -> str:
    """Numpy source of :func:`travel_time`; each argument is evaluated once.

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


def unary(func: Callable[[Array], Array]) -> Callable[[Sequence[Array]], Array]:
    """A one-argument numpy function as an interpreter of an argument list."""
    return lambda args: func(args[0])
