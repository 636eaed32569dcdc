"""The learning element: train a net on experiences, store it, export it as a routine.

`TrainedNet`, the learned model as plain numpy arrays, lives here so that everything after
training stays torch-free: `rpllearn.learn.train` needs torch, while `rpllearn.learn.artifact`
(model files) and `rpllearn.learn.export` (routine code generation) import only numpy.  Import
the submodules directly; this package does not import them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.catalog import ACTIVATIONS

__all__ = ["ACTIVATIONS", "TrainedNet", "apply_activation"]


def _frozen_copy(a: Any, name: str, ndim: int) -> NDArray[np.float64]:
    arr = np.array(a, dtype=np.float64, copy=True, order="C")
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


def apply_activation(name: str, z: NDArray[np.float64]) -> NDArray[np.float64]:
    """Apply a hidden-layer activation by name (numpy; overflow-free logistic)."""
    if name == "logistic":
        # Equal to 1 / (1 + exp(-z)) but never overflows.
        return np.asarray(0.5 * (1.0 + np.tanh(0.5 * z)), dtype=np.float64)
    if name == "tanh":
        return np.asarray(np.tanh(z), dtype=np.float64)
    if name == "relu":
        return np.asarray(np.maximum(z, 0.0), dtype=np.float64)
    raise ValueError(f"unknown activation {name!r}; expected one of {', '.join(ACTIVATIONS)}")


@dataclass(frozen=True, eq=False)
class TrainedNet:
    """A trained feed-forward net as plain numpy arrays (no torch objects).

    ``weights[i]`` has shape (out, in) and ``biases[i]`` shape (out,).  Hidden layers use
    ``activation``; the output layer is linear.  Inputs are normalised with
    ``(x - x_mean) / x_std`` and outputs de-normalised with ``y * y_std + y_mean``.
    ``history`` holds ``(train_mse, val_mse)`` per cycle in normalised units (``val_mse`` is
    NaN when no validation set was held out).  All arrays are read-only copies.
    """

    weights: tuple[NDArray[np.float64], ...]
    biases: tuple[NDArray[np.float64], ...]
    activation: str
    x_mean: NDArray[np.float64]
    x_std: NDArray[np.float64]
    y_mean: NDArray[np.float64]
    y_std: NDArray[np.float64]
    history: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.activation not in ACTIVATIONS:
            raise ValueError(
                f"unknown activation {self.activation!r}; expected one of {', '.join(ACTIVATIONS)}"
            )
        weights = tuple(_frozen_copy(w, f"weights[{i}]", 2) for i, w in enumerate(self.weights))
        biases = tuple(_frozen_copy(b, f"biases[{i}]", 1) for i, b in enumerate(self.biases))
        if not weights:
            raise ValueError("a net needs at least one layer")
        if len(weights) != len(biases):
            raise ValueError(f"{len(weights)} weight matrices but {len(biases)} bias vectors")
        for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
            if b.shape != (w.shape[0],):
                raise ValueError(f"biases[{i}] has shape {b.shape}, expected ({w.shape[0]},)")
            if i > 0 and w.shape[1] != weights[i - 1].shape[0]:
                raise ValueError(
                    f"weights[{i}] takes {w.shape[1]} inputs but layer {i - 1} "
                    f"has {weights[i - 1].shape[0]} units"
                )
        n_in, n_out = weights[0].shape[1], weights[-1].shape[0]
        norm = {
            "x_mean": (self.x_mean, n_in),
            "x_std": (self.x_std, n_in),
            "y_mean": (self.y_mean, n_out),
            "y_std": (self.y_std, n_out),
        }
        for name, (value, size) in norm.items():
            arr = _frozen_copy(value, name, 1)
            if arr.shape != (size,):
                raise ValueError(f"{name} has shape {arr.shape}, expected ({size},)")
            if name.endswith("std") and not np.all(arr > 0.0):
                raise ValueError(f"{name} must be positive")
            object.__setattr__(self, name, arr)
        history = tuple((float(t), float(v)) for t, v in self.history)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "biases", biases)
        object.__setattr__(self, "history", history)

    @property
    def n_inputs(self) -> int:
        """Number of input features k."""
        return int(self.weights[0].shape[1])

    @property
    def n_outputs(self) -> int:
        """Number of outputs m."""
        return int(self.weights[-1].shape[0])

    def predict(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Forward pass: inputs of shape (n, k) -> de-normalised outputs of shape (n, m)."""
        xs = np.asarray(x, dtype=np.float64)
        if xs.ndim != 2 or xs.shape[1] != self.n_inputs:
            raise ValueError(f"expected inputs of shape (n, {self.n_inputs}), got {xs.shape}")
        h = (xs - self.x_mean) / self.x_std  # (n, k)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w.T + b  # (n, out_i)
            if i < last:
                h = apply_activation(self.activation, h)
        return np.asarray(h * self.y_std + self.y_mean, dtype=np.float64)  # (n, m)
