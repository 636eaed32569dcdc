# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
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
    "paired_spins",
    "spins",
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


def spins() -> dict[str, FloatArray]:
    """`spins` of `spin_parameters`: 90 parameterizations."""
    # uniform in [-2.5, 2.5) rad/s, seed 11
    spin = _random(-2.5, 2.5, 30, 11)
    # 1 to 2 s, step 0.5
    run_time = _systematic(1.0, 0.5, 3)
    cols = _cross(
        [
            {"spin": spin},
            {"run_time": run_time},
        ]
    )
    n = 90
    return {
        "home_x": np.full(n, 0.0),
        "home_y": np.full(n, 0.0),
        "home_heading": np.full(n, 0.5),
        "spin": cols["spin"],
        "run_time": cols["run_time"],
    }


def paired_spins() -> dict[str, FloatArray]:
    """`paired_spins` of `spin_parameters`: 5 parameterizations."""
    # in rad/s
    spin = np.array([-2.0, -1.0, 0.5, 1.5, 2.5], dtype=np.float64)
    # in s
    run_time = np.array([2.0, 2.5, 1.5, 1.0, 0.8], dtype=np.float64)
    cols = _cross(
        [
            {"spin": spin, "run_time": run_time},
        ]
    )
    n = 5
    return {
        "home_x": np.full(n, 0.0),
        "home_y": np.full(n, 0.0),
        "home_heading": np.full(n, 0.5),
        "spin": cols["spin"],
        "run_time": cols["run_time"],
    }


DISTRIBUTIONS: dict[str, Callable[[], dict[str, FloatArray]]] = {
    "spins": spins,
    "paired_spins": paired_spins,
}
SIZES: dict[str, int] = {"spins": 90, "paired_spins": 5}
