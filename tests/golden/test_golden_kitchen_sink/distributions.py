# generated (sha256:149d3d018d050edc9579b1166bb9333b828b5978321a734f1188d99734b8398e). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""Distributions of parameterizations: each enumerates its parameter arrays (SI).

Values are enumerated in the declared unit of each parameter, then converted to SI.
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


def _systematic(lo: float, step: float, count: int) -> FloatArray:
    return lo + step * np.arange(count, dtype=np.float64)


def _random(lo: float, hi: float, n: int, seed: int) -> FloatArray:
    return np.random.default_rng(seed).uniform(lo, hi, n)


def _cross(groups: list[dict[str, FloatArray]]) -> dict[str, FloatArray]:
    """Cross product of groups (the first varies slowest); a group varies together."""
    sizes = [len(next(iter(g.values()))) for g in groups]
    total = int(np.prod(sizes))
    out: dict[str, FloatArray] = {}
    repeat = total
    for group, size in zip(groups, sizes, strict=True):
        repeat //= size
        tile = total // (size * repeat)
        for name, values in group.items():
            out[name] = np.tile(np.repeat(values, repeat), tile)
    return out


def grid() -> dict[str, FloatArray]:
    """`grid` of `sink_parameters`: 24 parameterizations."""
    # in m/s
    speed = np.array([0.2, 0.4], dtype=np.float64)
    # uniform in [-45, 45) deg/s, seed 3
    turn = _random(-45.0, 45.0, 4, 3) * 0.017453292519943295
    # 100 to 2000 ms, step 950
    hold = _systematic(100.0, 950.0, 3) * 0.001
    cols = _cross(
        [
            {"speed": speed},
            {"turn": turn},
            {"hold": hold},
        ]
    )
    n = 24
    return {
        "x0": np.full(n, 0.1),
        "y0": np.full(n, -0.5),
        "yaw0": np.full(n, 0.7853981633974483),
        "speed": cols["speed"],
        "turn": cols["turn"],
        "hold": cols["hold"],
    }


def zipped() -> dict[str, FloatArray]:
    """`zipped` of `sink_parameters`: 9 parameterizations."""
    # in m/s
    speed = np.array([0.3, 0.6, 0.9], dtype=np.float64)
    # in deg/s
    turn = np.array([-30.0, 0.0, 30.0], dtype=np.float64) * 0.017453292519943295
    # in ms
    hold = np.array([500.0, 1000.0, 1500.0], dtype=np.float64) * 0.001
    cols = _cross(
        [
            {"speed": speed, "hold": hold},
            {"turn": turn},
        ]
    )
    n = 9
    return {
        "x0": np.full(n, 0.1),
        "y0": np.full(n, -0.5),
        "yaw0": np.full(n, 0.7853981633974483),
        "speed": cols["speed"],
        "turn": cols["turn"],
        "hold": cols["hold"],
    }


DISTRIBUTIONS: dict[str, Callable[[], dict[str, FloatArray]]] = {
    "grid": grid,
    "zipped": zipped,
}
SIZES: dict[str, int] = {"grid": 24, "zipped": 9}
