# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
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
    "grid",
    "zipped",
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


def grid(start: int = 0, stop: int = 24) -> dict[str, FloatArray]:
    """`grid` of `sink_parameters`: 24 parameterizations."""
    # in m/s
    speed = _listed([0.2, 0.4])
    # uniform in [-45, 45) deg/s, seed 3
    turn = _random(-45.0, 45.0, 4, 3) * 0.017453292519943295
    # 100 to 2000 ms, step 950
    hold = _systematic(100.0, 950.0, 3) * 0.001
    cols = _cross(
        [
            {"speed": speed},
            {"turn": turn},
            {"hold": hold},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "x0": np.full(n, 0.1),
        "y0": np.full(n, -0.5),
        "yaw0": np.full(n, 0.7853981633974483),
        "speed": cols["speed"],
        "turn": cols["turn"],
        "hold": cols["hold"],
    }


def zipped(start: int = 0, stop: int = 9) -> dict[str, FloatArray]:
    """`zipped` of `sink_parameters`: 9 parameterizations."""
    # in m/s
    speed = _listed([0.3, 0.6, 0.9])
    # in deg/s
    turn = _listed([-30.0, 0.0, 30.0]) * 0.017453292519943295
    # in ms
    hold = _listed([500.0, 1000.0, 1500.0]) * 0.001
    cols = _cross(
        [
            {"speed": speed, "hold": hold},
            {"turn": turn},
        ],
        start,
        stop,
    )
    n = stop - start
    return {
        "x0": np.full(n, 0.1),
        "y0": np.full(n, -0.5),
        "yaw0": np.full(n, 0.7853981633974483),
        "speed": cols["speed"],
        "turn": cols["turn"],
        "hold": cols["hold"],
    }


DISTRIBUTIONS: dict[str, Callable[[int, int], dict[str, FloatArray]]] = {
    "grid": grid,
    "zipped": zipped,
}
SIZES: dict[str, int] = {"grid": 24, "zipped": 9}
