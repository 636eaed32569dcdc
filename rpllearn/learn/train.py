"""The learning element: a small multilayer perceptron trained on abstract experiences.

RPL LEARN used SNNS as its learning element: a feed-forward net (5 hidden units) trained for
50 cycles with Rprop.  This module reproduces that with torch on CPU in float64, then hands the
trained weights back as a numpy-only `TrainedNet`, so nothing downstream (artifact files,
generated routines, the CLI) needs torch.

The training loss is the mean squared error over samples and outputs in z-normalised units;
`history` reports it (and the validation error) after every cycle.  Weights and biases are
initialised uniformly in [-1, 1], as SNNS's ``Randomize_Weights`` does by default.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.catalog import LEARNING_FUNCTIONS, Activation, LearningFunctionName
from rpllearn.errors import TrainError
from rpllearn.learn import ACTIVATIONS, TrainedNet

try:
    import torch
except ImportError as exc:  # the core install has no torch: say which extra adds it
    raise TrainError("learning needs torch: pip install 'rpllearn[learn]'") from exc

__all__ = [
    "RpropParams",
    "SnnsRprop",
    "TrainConfig",
    "TrainedNet",  # re-exported: it is defined torch-free in rpllearn.learn
    "train",
    "validation_rows",
]

# A column whose standard deviation is below this is treated as constant and scaled by 1.
_STD_FLOOR = 1e-12


@dataclass(frozen=True)
class RpropParams:
    """SNNS Rprop parameters (``delta0``, ``deltamax``, ``alpha`` plus the two etas).

    ``alpha`` is SNNS's weight-decay exponent: the term ``10**(-alpha) * w`` is added to the
    gradient of every weight.  ``alpha <= 0`` switches the decay off.
    """

    delta0: float = 0.1
    delta_max: float = 50.0
    delta_min: float = 1e-6
    eta_minus: float = 0.5
    eta_plus: float = 1.2
    alpha: float = 0.0

    @property
    def decay(self) -> float:
        """The weight-decay coefficient ``10**(-alpha)``, or 0.0 when decay is off."""
        return 10.0 ** (-self.alpha) if self.alpha > 0.0 else 0.0


@dataclass(frozen=True)
class TrainConfig:
    """How to train the learning element (defaults: the paper's SNNS set-up)."""

    hidden_units: tuple[int, ...] = (5,)
    cycles: int = 50
    activation: Activation = "logistic"
    learning_function: LearningFunctionName = "rprop"
    rprop: RpropParams = field(default_factory=RpropParams)
    learning_rate: float = 0.01
    validation_fraction: float = 0.2
    seed: int = 0


class SnnsRprop(torch.optim.Optimizer):
    """SNNS Rprop: Rprop without weight backtracking plus SNNS's weight-decay term.

    The update is exactly that of ``torch.optim.Rprop`` (single-tensor path): step sizes start
    at ``delta0``, grow by ``eta_plus`` while the gradient keeps its sign, shrink by
    ``eta_minus`` when it flips (and that gradient is then treated as zero), and are clamped to
    ``[delta_min, delta_max]``.  When ``alpha > 0`` the term ``10**(-alpha) * w`` is added to
    each gradient first; with ``alpha <= 0`` the trajectory equals ``torch.optim.Rprop``'s.
    """

    def __init__(self, params: Iterable[torch.Tensor], rprop: RpropParams) -> None:
        if not rprop.delta0 > 0.0:
            raise ValueError(f"delta0 must be positive, got {rprop.delta0}")
        if not 0.0 < rprop.eta_minus < 1.0 < rprop.eta_plus:
            raise ValueError(
                f"need 0 < eta_minus < 1 < eta_plus, got {rprop.eta_minus}, {rprop.eta_plus}"
            )
        if not 0.0 <= rprop.delta_min <= rprop.delta_max:
            raise ValueError(
                f"need 0 <= delta_min <= delta_max, got {rprop.delta_min}, {rprop.delta_max}"
            )
        defaults: dict[str, Any] = {
            "lr": rprop.delta0,
            "etas": (rprop.eta_minus, rprop.eta_plus),
            "step_sizes": (rprop.delta_min, rprop.delta_max),
            "decay": rprop.decay,
        }
        super().__init__(params, defaults)

    @torch.no_grad()
    def step(self, closure: Callable[[], float] | None = None) -> float | None:  # type: ignore[override]
        """Perform one Rprop update of every parameter that has a gradient."""
        loss = None
        if closure is not None:
            with torch.enable_grad():
                loss = closure()
        for group in self.param_groups:
            etaminus, etaplus = group["etas"]
            step_min, step_max = group["step_sizes"]
            decay = group["decay"]
            for p in group["params"]:
                if p.grad is None:
                    continue
                if p.grad.is_sparse:
                    raise RuntimeError("SnnsRprop does not support sparse gradients")
                grad = p.grad
                if decay > 0.0:
                    grad = grad.add(p, alpha=decay)
                state = self.state[p]
                if len(state) == 0:
                    state["step"] = 0
                    state["prev"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                    state["step_size"] = torch.full_like(grad, group["lr"])
                state["step"] += 1
                prev: torch.Tensor = state["prev"]
                step_size: torch.Tensor = state["step_size"]
                # The same operations in the same order as torch's _single_tensor_rprop, so
                # the result is bit-identical when decay is off.
                sign = grad.mul(prev).sign()
                sign[sign.gt(0)] = etaplus
                sign[sign.lt(0)] = etaminus
                sign[sign.eq(0)] = 1
                step_size.mul_(sign).clamp_(step_min, step_max)
                grad = grad.clone(memory_format=torch.preserve_format)
                grad[sign.eq(etaminus)] = 0
                p.addcmul_(grad.sign(), step_size, value=-1)
                prev.copy_(grad)
        return loss


def _check_config(config: TrainConfig) -> None:
    if config.activation not in ACTIVATIONS:
        raise TrainError(
            f"unknown activation {config.activation!r}; expected one of {', '.join(ACTIVATIONS)}"
        )
    if config.learning_function not in LEARNING_FUNCTIONS:
        raise TrainError(
            f"unknown learning function {config.learning_function!r}; expected one of "
            f"{', '.join(LEARNING_FUNCTIONS)}"
        )
    if any(int(h) < 1 for h in config.hidden_units):
        raise TrainError(f"hidden_units must all be >= 1, got {config.hidden_units}")
    if config.cycles < 0:
        raise TrainError(f"cycles must be >= 0, got {config.cycles}")
    if not 0.0 <= config.validation_fraction < 1.0:
        raise TrainError(f"validation_fraction must be in [0, 1), got {config.validation_fraction}")
    if config.learning_function != "rprop" and not config.learning_rate > 0.0:
        raise TrainError(f"learning_rate must be positive, got {config.learning_rate}")


def _check_data(x: Any, y: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    try:
        xs = np.asarray(x, dtype=np.float64)
        ys = np.asarray(y, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TrainError(f"experiences are not numeric arrays: {exc}") from exc
    if xs.size == 0 or ys.size == 0:
        raise TrainError(f"no experiences to train on (inputs {xs.shape}, outputs {ys.shape})")
    if xs.ndim != 2 or ys.ndim != 2:
        raise TrainError(
            f"inputs and outputs must be 2-dimensional (n, k) and (n, m), "
            f"got {xs.shape} and {ys.shape}"
        )
    if xs.shape[0] != ys.shape[0]:
        raise TrainError(f"{xs.shape[0]} input rows but {ys.shape[0]} output rows")
    if xs.shape[0] < 2:
        raise TrainError(f"need at least 2 experiences to train, got {xs.shape[0]}")
    for name, arr in (("inputs", xs), ("outputs", ys)):
        bad = ~np.isfinite(arr)
        if bad.any():
            rows = np.unique(np.nonzero(bad)[0])
            shown = ", ".join(str(int(r)) for r in rows[:5])
            more = f" (+{len(rows) - 5} more)" if len(rows) > 5 else ""
            raise TrainError(f"{name} contain non-finite values in rows {shown}{more}")
    return xs, ys


def _normaliser(a: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    mean = a.mean(axis=0)
    std = a.std(axis=0)
    std = np.where(std < _STD_FLOOR, 1.0, std)
    return mean, std


def validation_rows(n: int, config: TrainConfig) -> NDArray[np.intp]:
    """The rows of ``n`` that :func:`train` holds out for validation under ``config``."""
    return _split(n, config.validation_fraction, config.seed)[1]


def _split(n: int, fraction: float, seed: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    order = np.random.default_rng(seed).permutation(n)
    n_val = 0 if fraction <= 0.0 else min(n - 1, max(1, round(n * fraction)))
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def _activation_fn(name: str) -> Callable[[torch.Tensor], torch.Tensor]:
    if name == "logistic":
        return torch.sigmoid
    if name == "tanh":
        return torch.tanh
    return torch.relu


def _forward(
    params: list[torch.Tensor], h: torch.Tensor, act: Callable[[torch.Tensor], torch.Tensor]
) -> torch.Tensor:
    n_layers = len(params) // 2
    for i in range(n_layers):
        h = torch.nn.functional.linear(h, params[2 * i], params[2 * i + 1])
        if i < n_layers - 1:
            h = act(h)
    return h


def train(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    config: TrainConfig,
    *,
    progress: Callable[[int, float, float], None] | None = None,
) -> TrainedNet:
    """Train the learning element on experiences ``x`` (n, k) -> ``y`` (n, m).

    A ``validation_fraction`` of the rows (at least one, if the fraction is positive) is held
    out, chosen by a numpy generator seeded with ``config.seed``; the normalisation statistics
    come from the training rows.  Every cycle is one full-batch update; ``progress(cycle,
    train_mse, val_mse)`` is called after each (cycles counted from 1).  The same data and
    config give bit-identical weights.  Raises `TrainError` for unusable data or config.
    """
    _check_config(config)
    xs, ys = _check_data(x, y)
    train_idx, val_idx = _split(xs.shape[0], config.validation_fraction, config.seed)
    x_mean, x_std = _normaliser(xs[train_idx])
    y_mean, y_std = _normaliser(ys[train_idx])
    xn = torch.from_numpy((xs - x_mean) / x_std)
    yn = torch.from_numpy((ys - y_mean) / y_std)
    x_train, y_train = xn[train_idx], yn[train_idx]
    x_val, y_val = xn[val_idx], yn[val_idx]

    gen = torch.Generator(device="cpu").manual_seed(config.seed)
    sizes = [xs.shape[1], *(int(h) for h in config.hidden_units), ys.shape[1]]
    params: list[torch.Tensor] = []
    for n_in, n_out in itertools.pairwise(sizes):
        for shape in ((n_out, n_in), (n_out,)):
            t = torch.rand(shape, generator=gen, dtype=torch.float64) * 2.0 - 1.0
            params.append(t.requires_grad_(True))

    optimizer: torch.optim.Optimizer
    if config.learning_function == "rprop":
        optimizer = SnnsRprop(params, config.rprop)
    elif config.learning_function == "adam":
        optimizer = torch.optim.Adam(params, lr=config.learning_rate)
    else:
        optimizer = torch.optim.SGD(params, lr=config.learning_rate)

    act = _activation_fn(config.activation)
    history: list[tuple[float, float]] = []
    for cycle in range(1, config.cycles + 1):
        optimizer.zero_grad(set_to_none=True)
        loss = torch.mean((_forward(params, x_train, act) - y_train) ** 2)
        loss.backward()  # type: ignore[no-untyped-call]
        optimizer.step()
        with torch.no_grad():
            train_mse = float(torch.mean((_forward(params, x_train, act) - y_train) ** 2))
            val_mse = (
                float(torch.mean((_forward(params, x_val, act) - y_val) ** 2))
                if len(val_idx)
                else float("nan")
            )
        if not np.isfinite(train_mse):
            raise TrainError(
                f"training diverged in cycle {cycle} (train error {train_mse}); "
                "try a smaller learning rate or another learning function"
            )
        history.append((train_mse, val_mse))
        if progress is not None:
            progress(cycle, train_mse, val_mse)

    arrays = [p.detach().numpy().copy() for p in params]
    return TrainedNet(
        weights=tuple(arrays[0::2]),
        biases=tuple(arrays[1::2]),
        activation=config.activation,
        x_mean=x_mean,
        x_std=x_std,
        y_mean=y_mean,
        y_std=y_std,
        history=tuple(history),
    )
