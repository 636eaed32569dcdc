"""Tests of the programmed pure-pursuit routine for navigate_without_orientation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpllearn.nav.pursuit import pure_pursuit, pure_pursuit_approach
from rpllearn.sim import PioneerParams, PioneerSim

QUIET = PioneerParams(
    actuation_noise=0.0,
    perception_noise_xy=0.0,
    perception_noise_theta=0.0,
    perception_noise_v=0.0,
    perception_noise_omega=0.0,
)

TARGETS = {
    "ahead": (3.0, 0.0),
    "left": (0.0, 2.0),
    "right": (0.0, -2.0),
    "behind": (-2.0, 0.0),
    "behind-left": (-1.5, 0.4),
    "far-diagonal": (3.0, -2.5),
}


def _time_to_reach(tx: float, ty: float, tol: float = 0.15, t_max: float = 30.0) -> float:
    sim = PioneerSim(1, QUIET, np.random.default_rng(0))
    approach = pure_pursuit_approach()
    target_x, target_y = np.array([tx]), np.array([ty])
    while sim.t[0] < t_max:
        p = sim.observe()
        if math.hypot(p.x[0] - tx, p.y[0] - ty) <= tol:
            return float(sim.t[0])
        sim.step(*approach(p, target_x, target_y))
    return math.inf


@pytest.mark.parametrize("name", list(TARGETS))
def test_reaches_point_from_origin(name: str) -> None:
    tx, ty = TARGETS[name]
    assert _time_to_reach(tx, ty) < 30.0


def test_all_lanes_at_once_reach_their_points() -> None:
    n = len(TARGETS)
    sim = PioneerSim(n, QUIET, np.random.default_rng(0))
    tx = np.array([t[0] for t in TARGETS.values()])
    ty = np.array([t[1] for t in TARGETS.values()])
    reached = np.zeros(n, bool)
    for _ in range(300):
        p = sim.observe()
        reached |= np.hypot(p.x - tx, p.y - ty) <= 0.15
        c_trans, c_rot = pure_pursuit(p.x, p.y, p.theta, tx, ty)
        sim.step(np.where(reached, 0.0, c_trans), np.where(reached, 0.0, c_rot))
    assert reached.all()


def test_mirror_symmetry() -> None:
    rng = np.random.default_rng(1)
    tx = rng.uniform(-3, 3, 50)
    ty = rng.uniform(-3, 3, 50)
    v1, w1 = pure_pursuit(np.zeros(50), np.zeros(50), np.zeros(50), tx, ty)
    v2, w2 = pure_pursuit(np.zeros(50), np.zeros(50), np.zeros(50), tx, -ty)
    np.testing.assert_allclose(v1, v2, atol=1e-12)
    np.testing.assert_allclose(w1, -w2, atol=1e-12)


def test_commands_bounded_and_slow_for_large_bearing() -> None:
    rng = np.random.default_rng(2)
    n = 200
    x, y = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    th = rng.uniform(-math.pi, math.pi, n)
    tx, ty = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    v, w = pure_pursuit(x, y, th, tx, ty, v_max=0.8, omega_max=1.5)
    assert v.shape == w.shape == (n,)
    assert (v >= 0).all() and (v <= 0.8 + 1e-12).all()
    assert (np.abs(w) <= 1.5 + 1e-12).all()
    # A target straight ahead at the lookahead: full speed, no turn.
    v, w = pure_pursuit(0.0, 0.0, 0.0, 0.5, 0.0)
    assert v == pytest.approx(1.0) and w == pytest.approx(0.0)
    # A target to the side: turn on the spot towards it (left = positive).
    v, w = pure_pursuit(0.0, 0.0, 0.0, 0.0, 1.0)
    assert v == 0.0 and w > 0.5
    # Close to the target: slower.
    v_near, _ = pure_pursuit(0.0, 0.0, 0.0, 0.1, 0.0)
    assert v_near < 0.5


def test_pure_pursuit_curvature_law() -> None:
    # At a moderate bearing at the usual lookahead the turn rate is v * 2 sin(alpha) / L.
    alpha, dist = math.radians(20), 0.5
    v, w = pure_pursuit(0.0, 0.0, 0.0, dist * math.cos(alpha), dist * math.sin(alpha))
    assert w == pytest.approx(float(v) * 2.0 * math.sin(alpha) / dist)


def test_approach_rejects_unknown_parameter() -> None:
    with pytest.raises(TypeError):
        pure_pursuit_approach(speed=1.0)
