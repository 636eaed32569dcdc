"""Tests of the steering laws: pure pursuit, the turn on the spot, and go_to's drive to a pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rpllearn import catalog
from rpllearn.runtime.steering import (
    AT_REST,
    HEADING_TOLERANCE,
    drive_to_pose,
    pure_pursuit,
    turn_rate,
)
from rpllearn.sim import Percept, PioneerSim
from tests.sim.helpers import QUIET

PP = catalog.PROGRAMMED_ROUTINES["pure_pursuit"].defaults()
TURN = catalog.PROGRAMMED_ROUTINES["turn"].defaults()


TARGETS = {
    "ahead": (3.0, 0.0),
    "left": (0.0, 2.0),
    "right": (0.0, -2.0),
    "behind": (-2.0, 0.0),
    "behind-left": (-1.5, 0.4),
    "far-diagonal": (3.0, -2.5),
}


# -- pure pursuit ---------------------------------------------------------------------------


def _time_to_reach(tx: float, ty: float, tol: float = 0.15, t_max: float = 30.0) -> float:
    sim = PioneerSim(1, QUIET, np.random.default_rng(0))
    target_x, target_y = np.array([tx]), np.array([ty])
    while sim.t[0] < t_max:
        p = sim.observe()
        if math.hypot(p.x[0] - tx, p.y[0] - ty) <= tol:
            return float(sim.t[0])
        sim.step(*pure_pursuit(p.x, p.y, p.theta, target_x, target_y, **PP))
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
        c_trans, c_rot = pure_pursuit(p.x, p.y, p.theta, tx, ty, **PP)
        sim.step(np.where(reached, 0.0, c_trans), np.where(reached, 0.0, c_rot))
    assert reached.all()


def test_mirror_symmetry() -> None:
    rng = np.random.default_rng(1)
    tx = rng.uniform(-3, 3, 50)
    ty = rng.uniform(-3, 3, 50)
    zero = np.zeros(50)
    v1, w1 = pure_pursuit(zero, zero, zero, tx, ty, **PP)
    v2, w2 = pure_pursuit(zero, zero, zero, tx, -ty, **PP)
    np.testing.assert_allclose(v1, v2, atol=1e-12)
    np.testing.assert_allclose(w1, -w2, atol=1e-12)


def test_commands_bounded_and_slow_for_large_bearing() -> None:
    rng = np.random.default_rng(2)
    n = 200
    x, y = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    th = rng.uniform(-math.pi, math.pi, n)
    tx, ty = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    v, w = pure_pursuit(x, y, th, tx, ty, **{**PP, "v_max": 0.8, "omega_max": 1.5})
    assert v.shape == w.shape == (n,)
    assert (v >= 0).all() and (v <= 0.8 + 1e-12).all()
    assert (np.abs(w) <= 1.5 + 1e-12).all()
    # A target straight ahead at the lookahead: full speed, no turn.
    v, w = pure_pursuit(0.0, 0.0, 0.0, 0.5, 0.0, **PP)
    assert v == pytest.approx(PP["v_max"]) and w == pytest.approx(0.0)
    # A target to the side (beyond turn_in_place): turn on the spot towards it (left > 0).
    v, w = pure_pursuit(0.0, 0.0, 0.0, 0.0, 1.0, **PP)
    assert v == 0.0 and w > 0.5
    v, w = pure_pursuit(0.0, 0.0, 0.0, 0.0, -1.0, **PP)
    assert v == 0.0 and w < -0.5
    # Close to the target: slower (the braking profile sqrt(2 decel L)).
    v_near, _ = pure_pursuit(0.0, 0.0, 0.0, 0.1, 0.0, **PP)
    assert v_near < 0.5
    assert float(v_near) == pytest.approx(math.sqrt(2.0 * PP["decel"] * 0.1))


def test_pure_pursuit_curvature_law() -> None:
    # At a moderate bearing at the usual lookahead the turn rate is v * 2 sin(alpha) / L.
    alpha, dist = math.radians(20), 0.5
    v, w = pure_pursuit(0.0, 0.0, 0.0, dist * math.cos(alpha), dist * math.sin(alpha), **PP)
    assert float(v) == pytest.approx(PP["v_max"] * (1.0 - alpha / PP["turn_in_place"]))
    assert w == pytest.approx(float(v) * 2.0 * math.sin(alpha) / dist)


def test_pure_pursuit_heading_term_at_low_speed() -> None:
    # A target at a bearing near turn_in_place: the speed is low, and the proportional
    # heading term turns the robot.
    alpha = PP["turn_in_place"] * 0.95
    _, w = pure_pursuit(0.0, 0.0, 0.0, 0.5 * math.cos(alpha), 0.5 * math.sin(alpha), **PP)
    expected = min(PP["heading_gain"] * alpha, PP["omega_max"])
    assert float(w) == pytest.approx(expected)


def test_pure_pursuit_parameters_have_no_defaults_and_unknown_ones_are_rejected() -> None:
    with pytest.raises(TypeError):
        pure_pursuit(0.0, 0.0, 0.0, 1.0, 0.0)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        pure_pursuit(0.0, 0.0, 0.0, 1.0, 0.0, **PP, speed=1.0)  # type: ignore[call-arg]


# -- turn_rate ------------------------------------------------------------------------------


def test_turn_rate_sign_and_proportional_law() -> None:
    theta = np.array([0.0, 0.0, 1.0, -1.0])
    target = np.array([0.3, -0.3, 1.2, -1.4])
    w = turn_rate(theta, target, gain=2.5, max_rate=2.0)
    np.testing.assert_allclose(w, 2.5 * (target - theta))
    assert w[0] > 0 > w[1]
    np.testing.assert_array_equal(turn_rate(0.7, 0.7, gain=2.5, max_rate=2.0), [0.0])


def test_turn_rate_wraps_across_pi() -> None:
    # From just below +pi to just above -pi is a short turn to the left, not 2 pi - 0.2 right.
    near_pi = np.array([math.pi - 0.1, -math.pi + 0.1])
    w = turn_rate(near_pi, -near_pi, gain=1.0, max_rate=5.0)
    np.testing.assert_allclose(w, [0.2, -0.2], atol=1e-12)
    # Targets given unwrapped turn the same way as their wrapped equivalents.
    np.testing.assert_allclose(
        turn_rate(0.0, 0.3 + 4 * math.pi, gain=1.0, max_rate=5.0), [0.3], atol=1e-9
    )
    # Three quarters of a turn to the left is a quarter turn to the right.
    assert turn_rate(0.0, 1.5 * math.pi, gain=1.0, max_rate=5.0)[0] == pytest.approx(-math.pi / 2)


def test_turn_rate_is_clipped() -> None:
    w = turn_rate(np.zeros(4), np.array([1.5, -1.5, 3.0, 0.1]), gain=2.5, max_rate=2.0)
    np.testing.assert_allclose(w, [2.0, -2.0, 2.0, 0.25])


# -- drive_to_pose --------------------------------------------------------------------------


def _drive(
    x: float, y: float, theta: float, v: float, omega: float, tx: float, ty: float, tth: float
) -> tuple[float, float, bool]:
    robot = Percept(*(np.array([a]) for a in (x, y, theta, v, omega)))
    c_v, c_w, still = drive_to_pose(robot, *(np.array([a]) for a in (tx, ty, tth)), tolerance=0.05)
    assert c_v.shape == c_w.shape == still.shape == (1,)
    return float(c_v[0]), float(c_w[0]), bool(still[0])


def test_drive_to_pose_far_pursues_the_position() -> None:
    rng = np.random.default_rng(3)
    n = 20
    x, y = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
    th, tth = rng.uniform(-math.pi, math.pi, (2, n))
    tx, ty = x + rng.uniform(0.5, 2.0, n), y - rng.uniform(0.5, 2.0, n)
    v, w = rng.uniform(-0.5, 0.5, (2, n))
    c_v, c_w, still = drive_to_pose(Percept(x, y, th, v, w), tx, ty, tth, tolerance=0.05)
    p_v, p_w = pure_pursuit(x, y, th, tx, ty, **PP)
    np.testing.assert_array_equal(c_v, p_v)
    np.testing.assert_array_equal(c_w, p_w)
    assert not still.any()


def test_drive_to_pose_near_with_wrong_heading_turns_on_the_spot() -> None:
    # Within the tolerance of the position, heading 1 rad off: turn left, no translation.
    c_v, c_w, still = _drive(1.0, 1.0, 0.0, 0.0, 0.0, 1.03, 1.0, 1.0)
    assert c_v == 0.0
    assert c_w == pytest.approx(min(TURN["gain"] * 1.0, TURN["max_rate"]))
    assert not still
    # The short way round, across +-pi: from 3.0 to -3.0 is a left turn.
    c_v, c_w, still = _drive(0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, -3.0)
    assert c_v == 0.0
    assert c_w == pytest.approx(TURN["gain"] * (2 * math.pi - 6.0))
    assert not still
    # To the right.
    c_v, c_w, _ = _drive(0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0, -0.2)
    assert c_v == 0.0 and c_w < 0.0


def test_drive_to_pose_at_pose_and_at_rest_is_still() -> None:
    small = 0.5 * HEADING_TOLERANCE
    c_v, c_w, still = _drive(1.0, 2.0, 0.5, 0.0, 0.0, 1.02, 2.01, 0.5 + small)
    assert (c_v, c_w, still) == (0.0, 0.0, True)
    # At rest within the "at rest" threshold counts as at rest.
    _, _, still = _drive(1.0, 2.0, 0.5, 0.5 * AT_REST, -0.5 * AT_REST, 1.0, 2.0, 0.5)
    assert still
    # Across +-pi the heading is reached as well.
    _, _, still = _drive(0.0, 0.0, math.pi - small / 2, 0.0, 0.0, 0.0, 0.0, -math.pi + small / 2)
    assert still


@pytest.mark.parametrize(("v", "omega"), [(0.1, 0.0), (-0.1, 0.0), (0.0, 0.2), (0.0, -0.2)])
def test_drive_to_pose_at_pose_but_moving_is_not_still(v: float, omega: float) -> None:
    c_v, c_w, still = _drive(1.0, 2.0, 0.5, v, omega, 1.0, 2.0, 0.5)
    assert not still
    # Nothing is commanded: the robot brakes to rest there.
    assert (c_v, c_w) == (0.0, 0.0)


def test_drive_to_pose_lanes_are_independent() -> None:
    x = np.array([0.0, 1.0, 1.0, 1.0])
    th = np.array([0.0, 0.0, 0.5, 0.5])
    v = np.array([0.0, 0.0, 0.0, 0.3])
    tx = np.array([2.0, 1.0, 1.0, 1.0])
    tth = np.array([0.0, 1.0, 0.5, 0.5])
    zero = np.zeros(4)
    c_v, c_w, still = drive_to_pose(Percept(x, zero, th, v, zero), tx, zero, tth, tolerance=0.05)
    np.testing.assert_array_equal(still, [False, False, True, False])
    assert c_v[0] > 0.0
    np.testing.assert_array_equal(c_v[1:], 0.0)
    assert c_w[1] > 0.0
    np.testing.assert_array_equal(c_w[2:], 0.0)
