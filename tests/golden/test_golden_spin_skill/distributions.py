# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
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
    "paired_spins",
    "spins",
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


def spins(start: int = 0, stop: int = 90) -> dict[str, FloatArray]:
    """`spins` of `spin_parameters`: 90 parameterizations."""
    # uniform in [-2.5, 2.5) rad/s, seed 11
    spin = _random(-2.5, 2.5, 30, 11)
    # 1 to 2 s, step 0.5
    run_time = _systematic(1.0, 0.5, 3)
    cols = _cross(
        [
            {"spin": spin},
            {"run_time": run_time},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "home_x": np.full(n, 0.0),
        "home_y": np.full(n, 0.0),
        "home_heading": np.full(n, 0.5),
        "spin": cols["spin"],
        "run_time": cols["run_time"],
    }


def paired_spins(start: int = 0, stop: int = 5) -> dict[str, FloatArray]:
    """`paired_spins` of `spin_parameters`: 5 parameterizations."""
    # in rad/s
    spin = _listed([-2.0, -1.0, 0.5, 1.5, 2.5])
    # in s
    run_time = _listed([2.0, 2.5, 1.5, 1.0, 0.8])
    cols = _cross(
        [
            {"spin": spin, "run_time": run_time},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "home_x": np.full(n, 0.0),
        "home_y": np.full(n, 0.0),
        "home_heading": np.full(n, 0.5),
        "spin": cols["spin"],
        "run_time": cols["run_time"],
    }


DISTRIBUTIONS: dict[str, Callable[[int, int], dict[str, FloatArray]]] = {
    "spins": spins,
    "paired_spins": paired_spins,
}
SIZES: dict[str, int] = {"spins": 90, "paired_spins": 5}
