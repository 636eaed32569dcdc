"""The numpy array types rpllearn annotates with: one alias per element type, written once."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BoolArray", "FloatArray", "IntArray", "constant"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


def constant(value: float, dtype: type[np.generic] = np.float64) -> NDArray[Any]:
    """``value`` as a read-only 0-d array of ``dtype``. A ufunc takes one at about half a
    Python float's per-call cost (no scalar conversion), which counts where arrays are small."""
    arr = np.array(value, dtype)
    arr.setflags(write=False)
    return arr
