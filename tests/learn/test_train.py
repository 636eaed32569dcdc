"""Tests of the learning element: SNNS Rprop, training, determinism, errors."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from numpy.typing import NDArray

from rpllearn.errors import TrainError
from rpllearn.learn.train import RpropParams, SnnsRprop, TrainConfig, TrainedNet, train


def _problem(n: int = 200, seed: int = 1) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-2.0, 2.0, (n, 2))
    y = np.stack([np.sin(x[:, 0]), x[:, 0] * x[:, 1]], axis=1)
    return x, y


def _run_optimizer(
    make: type[torch.optim.Optimizer] | None, rprop: RpropParams, steps: int = 30
) -> list[torch.Tensor]:
    x, y = _problem(64)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    gen = torch.Generator().manual_seed(3)
    params = [
        (torch.rand((4, 2), generator=gen, dtype=torch.float64) * 2 - 1).requires_grad_(),
        (torch.rand((4,), generator=gen, dtype=torch.float64) * 2 - 1).requires_grad_(),
        (torch.rand((2, 4), generator=gen, dtype=torch.float64) * 2 - 1).requires_grad_(),
        (torch.rand((2,), generator=gen, dtype=torch.float64) * 2 - 1).requires_grad_(),
    ]
    opt: torch.optim.Optimizer
    if make is None:
        opt = SnnsRprop(params, rprop)
    else:
        opt = torch.optim.Rprop(
            params,
            lr=rprop.delta0,
            etas=(rprop.eta_minus, rprop.eta_plus),
            step_sizes=(rprop.delta_min, rprop.delta_max),
        )
    for _ in range(steps):
        opt.zero_grad()
        h = torch.sigmoid(torch.nn.functional.linear(xt, params[0], params[1]))
        out = torch.nn.functional.linear(h, params[2], params[3])
        loss = torch.mean((out - yt) ** 2)
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()
    return [p.detach().clone() for p in params]


@pytest.mark.parametrize(
    "rprop",
    [RpropParams(), RpropParams(delta0=0.05, eta_minus=0.4, eta_plus=1.3, delta_max=1.0)],
)
def test_snns_rprop_without_decay_equals_torch_rprop(rprop: RpropParams) -> None:
    ours = _run_optimizer(None, rprop)
    theirs = _run_optimizer(torch.optim.Rprop, rprop)
    for a, b in zip(ours, theirs, strict=True):
        assert torch.equal(a, b)


def test_negative_alpha_means_no_decay() -> None:
    ours = _run_optimizer(None, RpropParams(alpha=-1.0))
    theirs = _run_optimizer(torch.optim.Rprop, RpropParams())
    for a, b in zip(ours, theirs, strict=True):
        assert torch.equal(a, b)


def test_snns_weight_decay_differs_and_shrinks_weights() -> None:
    plain = _run_optimizer(None, RpropParams(), steps=100)
    decayed = _run_optimizer(None, RpropParams(alpha=0.5), steps=100)
    assert any(not torch.equal(a, b) for a, b in zip(plain, decayed, strict=True))
    norm_plain = sum(float(torch.sum(p**2)) for p in plain)
    norm_decayed = sum(float(torch.sum(p**2)) for p in decayed)
    assert norm_decayed < norm_plain


def test_decay_coefficient() -> None:
    assert RpropParams().decay == 0.0
    assert RpropParams(alpha=4.0).decay == pytest.approx(1e-4)


@pytest.mark.parametrize("learning_function", ["rprop", "adam", "sgd"])
def test_training_reduces_loss(learning_function: str) -> None:
    x, y = _problem()
    config = TrainConfig(
        learning_function=learning_function,  # type: ignore[arg-type]
        cycles=100,
        learning_rate=0.05,
    )
    calls: list[tuple[int, float, float]] = []
    net = train(x, y, config, progress=lambda c, t, v: calls.append((c, t, v)))
    assert len(net.history) == 100
    assert [c for c, _, _ in calls] == list(range(1, 101))
    assert [(t, v) for _, t, v in calls] == list(net.history)
    first, last = net.history[0], net.history[-1]
    assert last[0] < first[0]
    assert last[1] < first[1]


def test_paper_setup_learns_the_function() -> None:
    x, y = _problem(400)
    net = train(x, y, TrainConfig(cycles=300))
    train_mse, val_mse = net.history[-1]
    assert train_mse < 0.05
    assert val_mse < 0.05
    x_test, y_test = _problem(100, seed=7)
    residual = (net.predict(x_test) - y_test) / y.std(axis=0)
    assert float(np.mean(residual**2)) < 0.1


@pytest.mark.parametrize("activation", ["logistic", "tanh", "relu"])
def test_same_seed_same_weights_different_seed_different(activation: str) -> None:
    x, y = _problem()
    config = TrainConfig(activation=activation, hidden_units=(4, 3))  # type: ignore[arg-type]
    a = train(x, y, config)
    b = train(x, y, config)
    c = train(x, y, TrainConfig(activation=activation, hidden_units=(4, 3), seed=1))  # type: ignore[arg-type]
    for wa, wb in zip(a.weights + a.biases, b.weights + b.biases, strict=True):
        assert np.array_equal(wa, wb)
    assert a.history == b.history
    assert any(not np.array_equal(wa, wc) for wa, wc in zip(a.weights, c.weights, strict=True))


def _torch_forward(net: TrainedNet, x: NDArray[np.float64]) -> NDArray[np.float64]:
    """An independent torch re-implementation of the net's forward pass."""
    act = {"logistic": torch.sigmoid, "tanh": torch.tanh, "relu": torch.relu}[net.activation]
    layers = []
    for w, b in zip(net.weights, net.biases, strict=True):
        lin = torch.nn.Linear(w.shape[1], w.shape[0], dtype=torch.float64)
        with torch.no_grad():
            lin.weight.copy_(torch.tensor(w))
            lin.bias.copy_(torch.tensor(b))
        layers.append(lin)
    h = torch.from_numpy((x - net.x_mean) / net.x_std)
    with torch.no_grad():
        for i, lin in enumerate(layers):
            h = lin(h)
            if i < len(layers) - 1:
                h = act(h)
    return np.asarray(h.numpy() * net.y_std + net.y_mean, dtype=np.float64)


@pytest.mark.parametrize("activation", ["logistic", "tanh", "relu"])
def test_predict_matches_torch_forward(activation: str) -> None:
    x, y = _problem()
    net = train(x, y, TrainConfig(activation=activation, hidden_units=(5, 3)))  # type: ignore[arg-type]
    x_new = np.random.default_rng(5).normal(0.0, 3.0, (50, 2))
    np.testing.assert_allclose(net.predict(x_new), _torch_forward(net, x_new), rtol=0, atol=1e-12)


def test_history_matches_predict_on_training_data_without_validation() -> None:
    x, y = _problem(50)
    net = train(x, y, TrainConfig(validation_fraction=0.0, cycles=5))
    assert all(np.isnan(v) for _, v in net.history)
    residual = (net.predict(x) - net.y_mean) / net.y_std - (y - net.y_mean) / net.y_std
    assert float(np.mean(residual**2)) == pytest.approx(net.history[-1][0], rel=1e-9)


def test_constant_columns_are_allowed() -> None:
    x, y = _problem(50)
    x = np.concatenate([x, np.full((50, 1), 3.0)], axis=1)
    y = np.concatenate([y, np.full((50, 1), -1.0)], axis=1)
    net = train(x, y, TrainConfig(cycles=10))
    assert net.x_std[2] == 1.0
    assert net.y_std[2] == 1.0
    assert np.all(np.isfinite(net.predict(x)))


def test_trained_net_is_numpy_only_and_read_only() -> None:
    x, y = _problem(30)
    net = train(x, y, TrainConfig(cycles=2))
    for arr in (*net.weights, *net.biases, net.x_mean, net.x_std, net.y_mean, net.y_std):
        assert type(arr) is np.ndarray
        assert arr.dtype == np.float64
        assert not arr.flags.writeable
    assert net.weights[0].shape == (5, 2)
    assert net.weights[1].shape == (2, 5)


def test_two_samples_are_enough() -> None:
    net = train(np.array([[0.0], [1.0]]), np.array([[1.0], [2.0]]), TrainConfig(cycles=3))
    assert len(net.history) == 3


@pytest.mark.parametrize(
    ("x", "y", "message"),
    [
        (np.zeros((0, 2)), np.zeros((0, 1)), "no experiences"),
        (np.zeros((5, 2)), np.zeros((4, 1)), "5 input rows but 4 output rows"),
        (np.zeros(5), np.zeros((5, 1)), "2-dimensional"),
        (np.zeros((1, 2)), np.zeros((1, 1)), "at least 2"),
        (np.array([[0.0, np.nan], [1.0, 2.0]]), np.zeros((2, 1)), "inputs contain non-finite"),
        (np.zeros((3, 1)), np.array([[0.0], [np.inf], [1.0]]), "outputs contain non-finite"),
    ],
)
def test_bad_data_raises_train_error(
    x: NDArray[np.float64], y: NDArray[np.float64], message: str
) -> None:
    with pytest.raises(TrainError, match=message):
        train(x, y, TrainConfig())


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (TrainConfig(validation_fraction=1.0), "validation_fraction"),
        (TrainConfig(cycles=-1), "cycles"),
        (TrainConfig(hidden_units=(5, 0)), "hidden_units"),
        (TrainConfig(activation="softsign"), "unknown activation"),  # type: ignore[arg-type]
        (TrainConfig(learning_function="qprop"), "unknown learning function"),  # type: ignore[arg-type]
        (TrainConfig(learning_function="adam", learning_rate=0.0), "learning_rate"),
    ],
)
def test_bad_config_raises_train_error(config: TrainConfig, message: str) -> None:
    x, y = _problem(10)
    with pytest.raises(TrainError, match=message):
        train(x, y, config)


def test_divergence_raises_train_error() -> None:
    x, y = _problem(50)
    config = TrainConfig(learning_function="sgd", learning_rate=1e6, cycles=50)
    with pytest.raises(TrainError, match="diverged"):
        train(x, y, config)
