"""What the tests of generated packages against hand-written numpy share: the angle wrap
the generated code lowers to, state drawn per lane in declared units, and tolerances."""

from __future__ import annotations

from collections.abc import Mapping
from types import ModuleType
from typing import Any

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

Arr = NDArray[np.float64]
SETTINGS = settings(max_examples=60, deadline=None)
TOL = {"rtol": 1e-12, "atol": 1e-9}


def wrap(a: Arr) -> Arr:
    """An angle in rad wrapped into [-pi, pi) with the arithmetic `angle_diff` lowers to,
    rounding at the interval ends included (5 pi - eps wraps to -pi, not to pi)."""
    w = a - 2.0 * np.pi * np.floor((a + np.pi) * (1.0 / (2.0 * np.pi)))
    w = np.where(w < -np.pi, w + 2.0 * np.pi, w)
    return np.where(w >= np.pi, w - 2.0 * np.pi, w)


def lanes_of(
    declared: Mapping[str, tuple[float, float]], n: int | None = None
) -> st.SearchStrategy[dict[str, Arr]]:
    """Arrays of every variable in `declared` (its (low, high) in its declared unit), one
    value per lane: `n` lanes, or 1 to 6."""

    @st.composite
    def draw_lanes(draw: st.DrawFn) -> dict[str, Arr]:
        size = n if n is not None else draw(st.integers(1, 6))
        return {
            name: draw(hnp.arrays(np.float64, size, elements=st.floats(lo, hi)))
            for name, (lo, hi) in declared.items()
        }

    return draw_lanes()


def si_state(state: ModuleType, declared: dict[str, Arr]) -> Any:
    """The generated state of declared-unit arrays, converted to SI by the package."""
    return state.state_from_mapping({n: state.to_si(n, v) for n, v in declared.items()})
