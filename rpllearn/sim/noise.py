"""Standard normal draws of the simulator's noise, by the Box-Muller transform.

numpy's ``Generator.standard_normal`` (a ziggurat) costs about 10 ns a number on the
machines we measured, five times a uniform draw, and perception draws five or nine of them
per robot and cycle. The Box-Muller transform turns two independent uniforms ``u`` and
``w`` into two independent standard normals

    r = sqrt(-2 log(1 - u)),   z0 = r cos(2 pi w),   z1 = r sin(2 pi w),

in whole-array operations at about 5 ns a number. ``u`` is a ``float64`` in ``[0, 1)``,
so ``1 - u`` is exact and at least ``2^-53``: the radius is at most 8.57, which a normal
pair exceeds with probability ``2^-53`` (1e-16); the angle is computed in
``float32`` (``w`` with 24 random bits, ``cos`` and ``sin`` accurate to about 1e-7 of
the value) because that halves the cost of the trigonometry, and a relative error of 1e-7
in a noise sample is eleven orders of magnitude below the noise itself. The samples are
independent N(0, 1) draws, as ``standard_normal``'s are; only their bits differ.

One call draws, in this order, ``ceil(m / 2)`` ``float64`` uniforms (the radii) and as
many ``float32`` uniforms (the angles) for ``m`` normals: the first ``ceil(m / 2)``
values are the cosine halves of the pairs, the rest the sine halves of the first pairs.
Below :data:`SMALL` numbers a numpy call costs more than the arithmetic, so the same
transform is evaluated in Python floats, the angles drawn and computed in ``float64``:
the scalar reference's draws, and a simulator of one or two lanes. The simulator and its
scalar reference draw through the same :class:`NormalDraws`, so a one-lane simulator and
the reference given equally seeded generators see the same noise, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["SMALL", "NormalDraws"]

#: Draws of fewer numbers than this are computed in Python floats.
SMALL = 16
_TWO_PI = np.float32(2.0 * np.pi)


class NormalDraws:
    """Fills arrays of ``count`` numbers with independent standard normal draws.

    The scratch arrays are allocated once, so that a draw allocates nothing.
    """

    def __init__(self, count: int) -> None:
        """Scratch for ``count`` normals (``count >= 1``)."""
        self.count = int(count)
        pairs = (self.count + 1) // 2
        self._radius: NDArray[np.float64] = np.empty(pairs, np.float64)  # (pairs,)
        self._angle: NDArray[np.float32] = np.empty(pairs, np.float32)  # (pairs,) rad
        self._trig: NDArray[np.float32] = np.empty(pairs, np.float32)  # (pairs,)

    def fill(self, rng: np.random.Generator, out: NDArray[np.float64]) -> None:
        """Overwrite the C-contiguous ``float64`` array ``out`` of ``count`` elements."""
        flat = out.reshape(-1)  # a view: `out` is contiguous
        if self.count < SMALL:
            flat[:] = self.values(rng)
            return
        pairs = len(self._radius)
        rest = self.count - pairs  # sine halves used
        r, a, trig = self._radius, self._angle, self._trig
        rng.random(out=r)
        np.subtract(1.0, r, out=r)  # (0, 1]: log is finite
        np.log(r, out=r)
        np.multiply(r, -2.0, out=r)
        np.sqrt(r, out=r)
        rng.random(out=a, dtype=np.float32)
        np.multiply(a, _TWO_PI, out=a)
        np.cos(a, out=trig)
        np.multiply(trig, r, out=flat[:pairs])
        np.sin(a[:rest], out=trig[:rest])
        np.multiply(trig[:rest], r[:rest], out=flat[pairs:])

    def values(self, rng: np.random.Generator) -> list[float]:
        """``count`` standard normal draws as Python floats (fewer than :data:`SMALL`)."""
        if self.count >= SMALL:
            return self.draw(rng).tolist()  # type: ignore[no-any-return]
        count = self.count
        pairs = (count + 1) // 2
        uniforms = rng.random(2 * pairs).tolist()  # the radii's, then the angles'
        out = [0.0] * count
        for i in range(pairs):
            r = math.sqrt(-2.0 * math.log(1.0 - uniforms[i]))
            a = math.tau * uniforms[pairs + i]
            out[i] = r * math.cos(a)
            if pairs + i < count:
                out[pairs + i] = r * math.sin(a)
        return out

    def draw(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A fresh ``float64`` array of ``count`` standard normal draws."""
        out: NDArray[np.float64] = np.empty(self.count, np.float64)
        self.fill(rng, out)
        return out
