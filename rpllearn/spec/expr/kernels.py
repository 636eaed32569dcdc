"""How each callable function is computed: numpy source for the generated code, and the same
arithmetic over arrays for the interpreter, so that the two agree bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeAlias

from numpy.typing import NDArray

from rpllearn import planlib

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
    """``a`` wrapped into [-pi, pi): :func:`rpllearn.planlib.wrap_angle`."""
    return planlib.wrap_angle(a)


def emit_wrap(arg: str) -> str:
    """Source wrapping ``arg`` into [-pi, pi) (see :func:`wrap`)."""
    return f"planlib.wrap_angle({arg})"


def travel_time(args: Sequence[Array]) -> Array:
    """``min_travel_time(distance, v0, v_max, a_max)``: :func:`rpllearn.planlib.min_travel_time`."""
    return planlib.min_travel_time(*args)


def emit_travel_time(args: Sequence[str]) -> str:
    """Source of :func:`travel_time`."""
    return f"planlib.min_travel_time({', '.join(args)})"


def unary(func: Callable[[Array], Array]) -> Callable[[Sequence[Array]], Array]:
    """A one-argument numpy function as an interpreter of an argument list."""
    return lambda args: func(args[0])
