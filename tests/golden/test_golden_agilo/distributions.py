# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
"""Distributions of parameterizations: each enumerates its parameter arrays (SI).

Values are enumerated in the declared unit of each parameter, then converted to SI. A
distribution's function gives its parameterizations `start` to `stop - 1` (all by
default), computed from their indices, so memory follows the range (a shard's), not the
distribution's size.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .state import FloatArray

__all__ = [
    "DISTRIBUTIONS",
    "SIZES",
    "medium_curves",
    "medium_curves_fast",
]


class _Values:
    """One parameter's values, computed for the index ranges asked, not all at once."""

    def __init__(self, count: int, at: Callable[[int, int], FloatArray]) -> None:
        self.count = count
        self._at = at  # (i, j) -> values i..j-1, unscaled
        self._factor: float | None = None

    def __mul__(self, factor: float) -> _Values:
        scaled = _Values(self.count, self._at)
        scaled._factor = factor
        return scaled

    def cycle(self, first: int, last: int) -> FloatArray:
        """values[k % count] for k = first..last."""
        count = self.count
        if last - first + 1 >= count:
            values = self._at(0, count)[np.arange(first, last + 1) % count]
        elif first % count <= last % count:
            values = self._at(first % count, last % count + 1)
        else:
            head, tail = self._at(first % count, count), self._at(0, last % count + 1)
            values = np.concatenate([head, tail])
        return values if self._factor is None else values * self._factor


def _systematic(lo: float, step: float, count: int) -> _Values:
    return _Values(count, lambda i, j: lo + step * np.arange(i, j, dtype=np.float64))


def _random(lo: float, hi: float, n: int, seed: int) -> _Values:
    def at(i: int, j: int) -> FloatArray:
        bits = np.random.PCG64(seed)  # as default_rng(seed)
        bits.advance(i)  # one 64-bit draw a value: as if values 0..i-1 had been drawn
        return np.random.Generator(bits).uniform(lo, hi, j - i)

    return _Values(n, at)


def _listed(values: list[float]) -> _Values:
    array = np.array(values, dtype=np.float64)
    return _Values(len(array), lambda i, j: array[i:j])


def _cross(
    groups: list[dict[str, _Values]], start: int, stop: int
) -> dict[str, FloatArray]:
    """Parameterizations start..stop-1 of the cross product of groups (the first varies
    slowest; a group varies together), computed from their indices alone."""
    sizes = [next(iter(g.values())).count for g in groups]
    index = np.arange(start, stop, dtype=np.int64)
    out: dict[str, FloatArray] = {}
    repeat = int(np.prod(sizes))
    for group, size in zip(groups, sizes, strict=True):
        repeat //= size
        k = index // repeat  # the group's value index, before wrapping around
        first, last = (int(k[0]), int(k[-1])) if len(k) else (0, -1)
        for name, values in group.items():
            out[name] = values.cycle(first, last)[k - first] if len(k) else np.empty(0)
    return out


def medium_curves(start: int = 0, stop: int = 861) -> dict[str, FloatArray]:
    """`medium_curves` of `nav_distribution`: 861 parameterizations."""
    # 20 to 180 deg/s, step 4
    rotation = _systematic(20.0, 4.0, 41) * 0.017453292519943295
    # 0.2 to 1.2 m/s, step 0.05
    translation = _systematic(0.2, 0.05, 21)
    cols = _cross(
        [
            {"rotation": rotation},
            {"translation": translation},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "x_s": np.full(n, -5.0),
        "y_s": np.full(n, -2.5),
        "theta_s": np.full(n, 0.0),
        "theta_end": np.full(n, 2.9670597283903604),
        "rotation": cols["rotation"],
        "translation": cols["translation"],
    }


def medium_curves_fast(start: int = 0, stop: int = 533) -> dict[str, FloatArray]:
    """`medium_curves_fast` of `nav_distribution`: 533 parameterizations."""
    # 20 to 180 deg/s, step 4
    rotation = _systematic(20.0, 4.0, 41) * 0.017453292519943295
    # 0.6 to 1.2 m/s, step 0.05
    translation = _systematic(0.6, 0.05, 13)
    cols = _cross(
        [
            {"rotation": rotation},
            {"translation": translation},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "x_s": np.full(n, -5.0),
        "y_s": np.full(n, -2.5),
        "theta_s": np.full(n, 0.0),
        "theta_end": np.full(n, 2.9670597283903604),
        "rotation": cols["rotation"],
        "translation": cols["translation"],
    }


DISTRIBUTIONS: dict[str, Callable[[int, int], dict[str, FloatArray]]] = {
    "medium_curves": medium_curves,
    "medium_curves_fast": medium_curves_fast,
}
SIZES: dict[str, int] = {"medium_curves": 861, "medium_curves_fast": 533}
