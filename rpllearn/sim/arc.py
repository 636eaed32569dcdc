"""The exact arc of one control cycle, with sine and cosine from polynomials: the pose update.

A robot moving at constant ``(v, omega)`` for ``dt`` from ``(x, y, theta)`` ends at

    h = omega dt / 2,   d = v dt sin(h) / h,   a = theta + h,
    x' = x + d cos(a),  y' = y + d sin(a),     theta' = theta + 2 h

(a straight chord of length ``d`` along the mid-arc heading ``a``; ``sin(h)/h -> 1`` as
``h -> 0``). These are the simulator's three transcendental functions a step, and libm's
``sin`` and ``cos`` cost about 14 ns a number. Here they are fdlibm's kernels (``k_sin.c``,
``k_cos.c``: polynomials on ``[-pi/4, pi/4]``, accurate to within one unit in the last
place) in whole-array additions and multiplications:

* ``sin(h)/h = 1 + z (S1 + z (S2 + ... + z S6)))``, ``z = h^2``, for ``|h| <= pi/4``;
* ``a = y + n pi/2`` with ``n = rint(a 2/pi)`` and ``y = (a - n P1) - n P1t`` (``P1`` the
  first 33 bits of ``pi/2``, so ``n P1`` and the first difference are exact; ``P1t`` the
  rest), ``sin(y)`` and ``cos(y)`` by the kernels, and ``(cos a, sin a)`` the rotation of
  ``(cos y, sin y)`` by ``n`` quarter turns, ``alpha = cos(n pi/2) = 1 - |n|`` and
  ``beta = sin(n pi/2) = n (2 - |n|)`` for ``|n| <= 2``, exact.

Every step of it is one IEEE-754 double operation (numpy's ``add``, ``multiply``,
``subtract``, ``divide``, ``rint``, ``abs``; no fused multiply-add), so it gives the same
bits on every machine, and :func:`arc_scalar` (the scalar reference's) gives the same bits
as :func:`arc` for one lane. A lane with ``|h| > pi/4`` (``omega > 15.7 rad/s`` at the
default 0.1 s cycle) or a non-finite ``h`` takes libm's ``sin`` and ``cos`` instead; then
``theta`` in ``[-pi, pi)`` keeps ``|a| <= 5 pi / 4`` on the polynomial path, ``|n| <= 2``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rpllearn.arrays import constant

__all__ = ["PIO4", "SCALAR_LANES", "ArcScratch", "arc", "arc_scalar"]

# fdlibm, k_sin.c: sin(x) = x + x^3 (S1 + x^2 (S2 + ... + x^2 S6)) on [-pi/4, pi/4].
S1 = -1.66666666666666324348e-01
S2 = 8.33333333332248946124e-03
S3 = -1.98412698298579493134e-04
S4 = 2.75573137070700676789e-06
S5 = -2.50507602534068634195e-08
S6 = 1.58969099521155010221e-10
# fdlibm, k_cos.c: cos(x) = 1 - x^2/2 + x^4 (C1 + x^2 (C2 + ... + x^2 C6)) on [-pi/4, pi/4].
C1 = 4.16666666666666019037e-02
C2 = -1.38888888888741095749e-03
C3 = 2.48015872894767294178e-05
C4 = -2.75573143513906633035e-07
C5 = 2.08757232129817482790e-09
C6 = -1.13596475577881948265e-11
# fdlibm, e_rem_pio2.c: 2/pi, pi/2 to 33 bits (n P1 is exact for |n| < 2^20) and the rest.
INVPIO2 = 6.36619772367581382433e-01
P1 = 1.57079632673412561417e00
P1T = 6.07710050650619224932e-11
#: The largest ``|h|`` of the polynomial path.
PIO4 = math.pi / 4
#: Below this many lanes :func:`arc` computes lane by lane with :func:`arc_scalar` (the same
#: bits): its eighty ufunc calls cost more than the arithmetic there.
SCALAR_LANES = 8


_S = [constant(c) for c in (S1, S2, S3, S4, S5, S6)]
_C = [constant(c) for c in (C1, C2, C3, C4, C5, C6)]
_INVPIO2, _P1, _P1T = constant(INVPIO2), constant(P1), constant(P1T)
_ZERO, _HALF, _ONE, _TWO = constant(0.0), constant(0.5), constant(1.0), constant(2.0)


class ArcScratch:
    """Nine ``float64`` scratch arrays of one shape, so that :func:`arc` allocates nothing."""

    def __init__(self, n: int) -> None:
        """Scratch for ``n`` lanes."""
        self.t: list[NDArray[np.float64]] = [np.empty(n, np.float64) for _ in range(9)]
        self.big: NDArray[np.bool_] = np.empty(n, np.bool_)


def arc(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    v: NDArray[np.float64],
    h: NDArray[np.float64],
    dt: NDArray[np.float64],
    nx: NDArray[np.float64],
    ny: NDArray[np.float64],
    nth: NDArray[np.float64],
    scratch: ArcScratch,
) -> None:
    """The arc's end ``(nx, ny, nth)`` (``nth`` unwrapped) of every lane; ``h = omega dt / 2``.

    ``dt`` is the cycle as a 0-d array, ``theta`` wrapped into ``[-pi, pi)`` (a ValueError
    otherwise). The outputs must be other arrays than the inputs.
    Every ufunc is given its output positionally and its constants as 0-d arrays: at a
    hundred lanes a call's overhead costs more than its arithmetic.
    """
    if len(h) < SCALAR_LANES:  # the same bits lane by lane, without the calls' overhead
        step = float(dt)
        lanes = zip(x.tolist(), y.tolist(), theta.tolist(), v.tolist(), h.tolist(), strict=True)
        for i, (xi, yi, ti, vi, hi) in enumerate(lanes):
            nx[i], ny[i], nth[i] = arc_scalar(xi, yi, ti, vi, hi, step)
        return
    mul, add, sub = np.multiply, np.add, np.subtract
    s1, s2, s3, s4, s5, s6 = _S
    c1, c2, c3, c4, c5, c6 = _C
    one = _ONE
    z, p, a, n, w, s, c, da, db = scratch.t
    # The polynomial path for every lane, then libm for the lanes beyond it (rare).
    np.abs(h, z)
    beyond = not bool(z.max() <= PIO4)  # a nan fails the comparison: beyond
    # sin(h)/h (p), and the chord d (kept in p).
    mul(h, h, z)
    mul(z, s6, p)
    for coef in (s5, s4, s3, s2, s1):
        add(p, coef, p)
        mul(p, z, p)
    add(p, one, p)
    big = scratch.big
    if beyond:
        np.abs(h, z)
        np.greater(z, PIO4, big)
        np.logical_or(big, np.isnan(h), big)
        np.sin(h, out=z, where=big)
        np.divide(z, h, out=p, where=big)
    mul(v, dt, z)
    mul(z, p, p)  # d
    # a = y + n pi/2 (y kept in w).
    add(theta, h, a)
    mul(a, _INVPIO2, n)
    np.rint(n, n)
    mul(n, _P1, z)
    sub(a, z, w)
    mul(n, _P1T, z)
    sub(w, z, w)
    # sin(y) = y + y z (S1 + z r), r = S2 + z (S3 + z (S4 + z (S5 + z S6))).
    mul(w, w, z)
    mul(z, s6, s)
    for coef in (s5, s4, s3):
        add(s, coef, s)
        mul(s, z, s)
    add(s, s2, s)
    mul(s, z, s)
    add(s, s1, s)
    mul(z, w, c)
    mul(s, c, s)
    add(w, s, s)
    # cos(y) = wc + (((1 - wc) - hz) + z r), hz = z/2, wc = 1 - hz,
    # r = z (C1 + z (C2 + z C3)) + z^4 (C4 + z (C5 + z C6)).
    mul(z, c6, c)
    add(c, c5, c)
    mul(c, z, c)
    add(c, c4, c)
    mul(z, z, da)
    mul(da, da, da)
    mul(c, da, c)  # z^4 (C4 + ...)
    mul(z, c3, da)
    add(da, c2, da)
    mul(da, z, da)
    add(da, c1, da)
    mul(da, z, da)
    add(da, c, c)  # r
    mul(c, z, c)  # z r
    mul(z, _HALF, z)  # hz
    sub(one, z, w)  # wc (y no longer needed)
    sub(one, w, da)
    sub(da, z, da)
    add(da, c, da)
    add(w, da, c)
    # alpha = 1 - |n|, beta = n (2 - |n|), times d.
    np.abs(n, z)
    widest = np.where(big, 0.0, z).max() if beyond else z.max()
    if not bool(widest <= 2.0):  # a heading outside [-pi, pi) on the polynomial path
        raise ValueError("arc: theta must be wrapped into [-pi, pi)")
    sub(_TWO, z, w)
    mul(w, n, db)
    sub(one, z, da)
    if beyond:
        np.cos(a, out=c, where=big)
        np.sin(a, out=s, where=big)
        np.copyto(da, one, where=big)
        np.copyto(db, _ZERO, where=big)
    mul(da, p, da)
    mul(db, p, db)
    # x' = x + (d alpha cos y - d beta sin y), y' = y + (d alpha sin y + d beta cos y).
    mul(da, c, z)
    mul(db, s, w)
    sub(z, w, z)
    add(x, z, nx)
    mul(da, s, z)
    mul(db, c, w)
    add(z, w, z)
    add(y, z, ny)
    mul(h, _TWO, nth)
    add(theta, nth, nth)


def arc_scalar(
    x: float, y: float, theta: float, v: float, h: float, dt: float
) -> tuple[float, float, float]:
    """The arithmetic of :func:`arc` for one robot, in Python floats: ``(x', y', theta')``."""
    z = h * h
    p = ((((((((z * S6 + S5) * z + S4) * z + S3) * z) + S2) * z) + S1) * z) + 1.0
    if abs(h) <= PIO4:
        d = (v * dt) * p
        a = theta + h
        n = float(round(a * INVPIO2))
        if abs(n) > 2.0:
            raise ValueError("arc: theta must be wrapped into [-pi, pi)")
        w = (a - n * P1) - n * P1T
        z = w * w
        s = w + ((((((z * S6 + S5) * z + S4) * z + S3) * z + S2) * z + S1) * (z * w))
        c4 = ((z * C6 + C5) * z + C4) * ((z * z) * (z * z))
        r = (((z * C3 + C2) * z + C1) * z + c4) * z
        hz = z * 0.5
        wc = 1.0 - hz
        c = wc + (((1.0 - wc) - hz) + r)
        m = abs(n)
        da = (1.0 - m) * d
        db = ((2.0 - m) * n) * d
    else:  # libm's, as the lanes beyond the polynomials take it
        finite = math.isfinite(h)
        d = (v * dt) * (math.sin(h) / h if finite else math.nan)
        a = theta + h
        c, s = (math.cos(a), math.sin(a)) if finite else (math.nan, math.nan)
        da, db = 1.0 * d, 0.0 * d
    nx = x + ((da * c) - (db * s))
    ny = y + ((da * s) + (db * c))
    return nx, ny, theta + h * 2.0
