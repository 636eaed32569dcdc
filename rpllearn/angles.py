"""Angles wrapped into ``[-pi, pi)``: the one arithmetic every part of rpllearn uses.

``theta - 2 pi floor((theta + pi) / (2 pi))``, in place over arrays (:func:`wrap_angle`), into
a new array (:func:`wrapped`, what the expression language's ``wrap_angle`` and ``angle_diff``
compute) and for one float (:func:`wrap_angle_scalar`), bit for bit the same, with fix-ups
at the interval ends so that the result always lies in ``[-pi, pi)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["wrap_angle", "wrap_angle_scalar", "wrapped"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


def wrap_angle(theta: NDArray[np.float64], scratch: NDArray[np.float64] | None = None) -> None:
    """Wrap angles in place into ``[-pi, pi)``; the arithmetic of :func:`wrap_angle_scalar`.

    ``theta - 2 pi floor((theta + pi) / (2 pi))`` leaves angles already in range
    bit-identical (the common case in a step) and is much cheaper than ``np.remainder``;
    the two masked fix-ups absorb rounding at the interval ends, in this order so that the
    result always lies in ``[-pi, pi)``. ``scratch`` (same shape) avoids an allocation.
    """
    k = np.empty_like(theta) if scratch is None else scratch
    np.add(theta, _PI, out=k)
    np.multiply(k, _INV_TWO_PI, out=k)
    np.floor(k, out=k)
    np.multiply(k, _TWO_PI, out=k)
    np.subtract(theta, k, out=theta)
    mask = np.less(theta, -_PI)
    np.add(theta, _TWO_PI, out=theta, where=mask)
    np.greater_equal(theta, _PI, out=mask)
    np.subtract(theta, _TWO_PI, out=theta, where=mask)


def wrap_angle_scalar(theta: float) -> float:
    """Wrap one angle into ``[-pi, pi)`` with the arithmetic of :func:`wrap_angle`."""
    if not math.isfinite(theta):
        return theta  # left for the finiteness check of the caller
    th = theta - float(math.floor((theta + _PI) * _INV_TWO_PI)) * _TWO_PI
    if th < -_PI:
        th += _TWO_PI
    if th >= _PI:
        th -= _TWO_PI
    return th


def wrapped(theta: ArrayLike) -> NDArray[np.float64]:
    """A new float array of ``theta`` wrapped into ``[-pi, pi)`` (see :func:`wrap_angle`)."""
    out = np.array(theta, dtype=np.float64)
    wrap_angle(out)
    return out
