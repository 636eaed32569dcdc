"""Normal draws of the simulator's noise, by the Box-Muller transform of raw generator words.

numpy's ``Generator.standard_normal`` (a ziggurat) costs 10 to 13 ns a number on the machines
we measured, and a robot's cycle draws seven of them (two for the wheels, five for its
perception). The Box-Muller transform turns two independent uniforms into two independent
standard normals

    r = sqrt(-2 log u),   z0 = r cos(phi),   z1 = r sin(phi),

``u`` uniform on ``(0, 1]``, ``phi`` uniform on ``[0, 2 pi)``, in whole-array operations.
Both uniforms of a pair come from one 64-bit word of the generator (``random_raw``, the
cheapest thing a numpy generator makes: about 4 ns a word here, as much as one ``random()``
double): its top 40 bits give ``u = 1 - k / 2^40`` (``k`` the 40-bit integer, so ``u`` is
at least ``2^-40`` and the radius at most 7.45, which a normal pair exceeds with probability
``2^-40``, 9e-13), its low 23 bits give ``phi = 2 pi j / 2^23``. The logarithm, the square
root and the trigonometry are computed in ``float32`` (``u`` rounded to ``float32``
first), which costs half of ``float64`` and leaves each sample within about ``1e-7`` of its
value; only the smallest radii, below ``3.5e-4`` (one pair in ``1.6e7``), come out up to
``2.5e-4`` off, where ``u`` rounds to the nearest ``float32`` below 1. Those differences are
seven orders of magnitude below the noise itself. The samples are independent N(0, 1) draws
scaled by their standard deviation, as ``standard_normal``'s are; only their bits differ.

A :class:`NormalDraws` of ``count`` numbers takes ``ceil(count / 2)`` words a call: the
first ``ceil(count / 2)`` values are the cosine halves of the pairs, the rest the sine halves
of the first pairs. Its ``scale`` multiplies the draws: one standard deviation for all, or one
for each row of ``count / rows`` numbers (applied in ``float32``, within ``6e-8`` of it). Below
:data:`SMALL` numbers a numpy call costs more than the arithmetic, so the same transform is
evaluated in Python floats (``float64`` throughout, the scale applied last): the scalar
reference's draws, and a simulator of one or two lanes. The simulator and its scalar reference
draw through the same :class:`NormalDraws`, so a one-lane simulator and the reference given
equally seeded generators see the same noise, bit for bit.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rpllearn.arrays import constant

__all__ = ["SMALL", "NormalDraws"]

#: Draws of fewer numbers than this are computed in Python floats.
SMALL = 16

# The constants as read-only 0-d arrays (ufuncs take them more cheaply than scalars).
#: The radius's bits: the word's top 40, as the mantissa of a double in [1, 2).
_SHIFT = constant(12, np.uint64)
_RADIUS_BITS = constant(0x000FFFFFFFFFF000, np.uint64)
_ONE_BITS = constant(0x3FF0000000000000, np.uint64)
_TWO = constant(2.0, np.float64)
_MINUS_TWO = constant(-2.0, np.float32)
#: The angle's bits: the word's low 23, as the mantissa of a float in [1, 2).
_ANGLE_BITS = constant(0x7FFFFF, np.uint32)
_ONE_BITS32 = constant(0x3F800000, np.uint32)
_ONE32 = constant(1.0, np.float32)
_TWO_PI = constant(2.0 * math.pi, np.float32)
#: The low 32-bit half of each word in a view of the words as uint32.
_LOW = 0 if sys.byteorder == "little" else 1


class NormalDraws:
    """Fills arrays of ``count`` numbers with independent normal draws of mean 0.

    ``scale`` is their standard deviation (default 1): a number, or a sequence of one
    number for each of ``len(scale)`` rows of ``count / len(scale)`` numbers. The scratch
    arrays are allocated once, so that a draw allocates only the generator's words.
    """

    def __init__(self, count: int, scale: float | Sequence[float] = 1.0) -> None:
        """Scratch for ``count`` normals (``count >= 1``) of standard deviation ``scale``."""
        self.count = int(count)
        rows = [float(scale)] if isinstance(scale, int | float) else [float(s) for s in scale]
        if not rows or self.count % len(rows):
            raise ValueError(f"{len(rows)} scales for {self.count} numbers")
        per_row = self.count // len(rows)
        self._scale: list[float] = [s for s in rows for _ in range(per_row)]
        pairs = (self.count + 1) // 2
        self._bits: NDArray[np.uint64] = np.empty(pairs, np.uint64)  # (pairs,)
        self._radius: NDArray[np.float32] = np.empty(pairs, np.float32)  # (pairs,)
        self._angle: NDArray[np.uint32] = np.empty(pairs, np.uint32)  # (pairs,) as float32
        self._trig: NDArray[np.float32] = np.empty(pairs, np.float32)  # (pairs,)
        # One scale for all is folded into the radius, one a row into the trigonometry.
        self._uniform = constant(rows[0], np.float32) if len(rows) == 1 else None
        self._rows: NDArray[np.float32] | None = (
            None if len(rows) == 1 else np.array(self._scale, np.float32)
        )

    def fill(self, rng: np.random.Generator, out: NDArray[np.float64]) -> None:
        """Overwrite the C-contiguous ``float64`` array ``out`` of ``count`` elements."""
        flat = out.reshape(-1)  # a view: `out` is contiguous
        if self.count < SMALL:
            flat[:] = self.values(rng)
            return
        self.transform(rng.bit_generator.random_raw(len(self._radius)), out)

    def transform(self, words: NDArray[np.uint64], out: NDArray[np.float64]) -> None:
        """The draws of the ``ceil(count / 2)`` generator words ``words`` into ``out`` (C-contiguous
        ``float64``, ``count`` elements), by numpy's path whatever ``count``."""
        flat = out.reshape(-1)
        pairs = len(self._radius)
        rest = self.count - pairs  # sine halves used
        bits, r, trig = self._bits, self._radius, self._trig
        # u = 2 - (1 + k 2^-40) in (0, 1], exactly; the radius in float32.
        np.right_shift(words, _SHIFT, bits)
        np.bitwise_and(bits, _RADIUS_BITS, bits)
        np.bitwise_or(bits, _ONE_BITS, bits)
        u = bits.view(np.float64)
        np.subtract(_TWO, u, u)
        np.copyto(r, u, casting="same_kind")
        np.log(r, r)
        np.multiply(r, _MINUS_TWO, r)
        np.sqrt(r, r)
        if self._uniform is not None:
            np.multiply(r, self._uniform, r)
        # phi = 2 pi (f - 1), f in [1, 2) of the low 23 bits.
        angle = self._angle
        np.bitwise_and(words.view(np.uint32)[_LOW::2], _ANGLE_BITS, angle)
        np.bitwise_or(angle, _ONE_BITS32, angle)
        phi = angle.view(np.float32)
        np.subtract(phi, _ONE32, phi)
        np.multiply(phi, _TWO_PI, phi)
        np.cos(phi, trig)
        if self._rows is not None:
            np.multiply(trig, self._rows[:pairs], trig)
        np.multiply(trig, r, flat[:pairs])
        np.sin(phi[:rest], trig[:rest])
        if self._rows is not None:
            np.multiply(trig[:rest], self._rows[pairs:], trig[:rest])
        np.multiply(trig[:rest], r[:rest], flat[pairs:])

    def values(self, rng: np.random.Generator) -> list[float]:
        """``count`` draws as Python floats (fewer than :data:`SMALL`)."""
        if self.count >= SMALL:
            return self.draw(rng).tolist()  # type: ignore[no-any-return]
        count = self.count
        pairs = (count + 1) // 2
        words = rng.bit_generator.random_raw(pairs).tolist()
        out = [0.0] * count
        for i, word in enumerate(words):
            u = (2**40 - (word >> 24)) * 2.0**-40
            phi = math.tau * ((word & 0x7FFFFF) * 2.0**-23)
            r = math.sqrt(-2.0 * math.log(u))
            out[i] = r * math.cos(phi)
            if pairs + i < count:
                out[pairs + i] = r * math.sin(phi)
        return [z * s for z, s in zip(out, self._scale, strict=True)]

    def draw(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A fresh ``float64`` array of ``count`` draws."""
        out: NDArray[np.float64] = np.empty(self.count, np.float64)
        self.fill(rng, out)
        return out
