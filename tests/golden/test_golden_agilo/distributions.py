# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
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
    "medium_curves",
    "medium_curves_fast",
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


def medium_curves() -> dict[str, FloatArray]:
    """`medium_curves` of `nav_distribution`: 861 parameterizations."""
    # 20 to 180 deg/s, step 4
    rotation = _systematic(20.0, 4.0, 41) * 0.017453292519943295
    # 0.2 to 1.2 m/s, step 0.05
    translation = _systematic(0.2, 0.05, 21)
    cols = _cross(
        [
            {"rotation": rotation},
            {"translation": translation},
        ]
    )
    n = 861
    return {
        "x_s": np.full(n, -5.0),
        "y_s": np.full(n, -2.5),
        "theta_s": np.full(n, 0.0),
        "theta_end": np.full(n, 2.9670597283903604),
        "rotation": cols["rotation"],
        "translation": cols["translation"],
    }


def medium_curves_fast() -> dict[str, FloatArray]:
    """`medium_curves_fast` of `nav_distribution`: 533 parameterizations."""
    # 20 to 180 deg/s, step 4
    rotation = _systematic(20.0, 4.0, 41) * 0.017453292519943295
    # 0.6 to 1.2 m/s, step 0.05
    translation = _systematic(0.6, 0.05, 13)
    cols = _cross(
        [
            {"rotation": rotation},
            {"translation": translation},
        ]
    )
    n = 533
    return {
        "x_s": np.full(n, -5.0),
        "y_s": np.full(n, -2.5),
        "theta_s": np.full(n, 0.0),
        "theta_end": np.full(n, 2.9670597283903604),
        "rotation": cols["rotation"],
        "translation": cols["translation"],
    }


DISTRIBUTIONS: dict[str, Callable[[], dict[str, FloatArray]]] = {
    "medium_curves": medium_curves,
    "medium_curves_fast": medium_curves_fast,
}
SIZES: dict[str, int] = {"medium_curves": 861, "medium_curves_fast": 533}
