"""The ball: rolling friction, kicks, pushes, walls, perception, and the scalar reference."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from rpllearn.errors import SimError
from rpllearn.sim import BallParams, Percept, PioneerParams, PioneerReference, PioneerSim
from rpllearn.sim.noise import NormalDraws
from tests.sim import helpers
from tests.sim.helpers import state_arrays

QUIET = dataclasses.replace(helpers.QUIET, latency_cycles=0)
BALL = BallParams()  # radius 0.11, friction 0.4, restitution 0.5, reach 0.12, 30 deg, 3 m/s
BQ = dataclasses.replace(QUIET, ball=BALL)
DT = 0.1
A = BALL.rolling_friction
TOUCH = 0.25 + 0.11  # robot_radius + radius: the centres' distance in contact
REACH = TOUCH + 0.12  # the farthest centre distance a kick reaches
ONE = np.ones(1, bool)


def _sim(params: PioneerParams = BQ, n: int = 1) -> PioneerSim:
    return PioneerSim(n, params, np.random.default_rng(0))


def _ball(sim: PioneerSim, lane: int = 0) -> tuple[float, float, float, float]:
    return (
        float(sim.ball_x[lane]),
        float(sim.ball_y[lane]),
        float(sim.ball_vx[lane]),
        float(sim.ball_vy[lane]),
    )


# -- rolling ----------------------------------------------------------------------------


@pytest.mark.parametrize("v0", [1.03, 0.55, 0.02])
def test_rolling_ball_follows_uniform_deceleration(v0: float) -> None:
    # The robot stands far away; the ball rolls from (-1, 0.5) along the direction 0.6 rad.
    sim = _sim()
    ux, uy = math.cos(0.6), math.sin(0.6)
    sim.reset(ONE, -5.0, -3.0, 0.0, ball_x=-1.0, ball_y=0.5, ball_vx=v0 * ux, ball_vy=v0 * uy)
    stop_time = v0 / A
    stopped_at = None
    for k in range(1, 40):
        sim.step(0.0, 0.0)
        t = k * DT
        bx, by, vx, vy = _ball(sim)
        travelled = math.hypot(bx + 1.0, by - 0.5)
        speed = math.hypot(vx, vy)
        if t < stop_time:  # still rolling: s = v0 - a t, distance v0 t - a t^2 / 2
            assert speed == pytest.approx(v0 - A * t, abs=1e-12)
            assert travelled == pytest.approx(v0 * t - A * t * t / 2.0, abs=1e-12)
        else:  # stopped within the cycle, at v0^2 / (2 a), and stays there
            assert speed == 0.0
            assert travelled == pytest.approx(v0 * v0 / (2.0 * A), abs=1e-12)
            stopped_at = t if stopped_at is None else stopped_at
        # always along the initial direction
        assert (bx + 1.0) * uy - (by - 0.5) * ux == pytest.approx(0.0, abs=1e-12)
    assert stopped_at is not None
    assert stop_time <= stopped_at < stop_time + DT  # the stop lies within that cycle


def test_frictionless_ball_rolls_on_and_a_resting_one_stays() -> None:
    params = dataclasses.replace(BQ, ball=dataclasses.replace(BALL, rolling_friction=0.0))
    sim = _sim(params, n=2)
    sim.reset(np.ones(2, bool), -5.0, -3.0, 0.0, ball_x=0.0, ball_y=0.0, ball_vx=[0.7, 0.0])
    for _ in range(10):
        sim.step(0.0, 0.0)
    assert sim.ball_x.tolist() == pytest.approx([0.7, 0.0], abs=1e-12)
    assert sim.ball_vx.tolist() == [0.7, 0.0]
    assert np.isfinite(sim.ball_y).all() and not sim.failed.any()


# -- kick -------------------------------------------------------------------------------


def _kick_setup(theta: float, bearing: float, dist: float) -> PioneerSim:
    # Robot at (1, -1) at rest, heading theta; the ball at rest `dist` away at `bearing`.
    sim = _sim()
    bx = 1.0 + dist * math.cos(theta + bearing)
    by = -1.0 + dist * math.sin(theta + bearing)
    sim.reset(ONE, 1.0, -1.0, theta, ball_x=bx, ball_y=by)
    return sim


@pytest.mark.parametrize(
    ("theta", "bearing", "dist", "kick", "speed"),
    [
        (0.0, 0.0, 0.4, 2.0, 2.0),
        (0.7, math.radians(25), 0.47, 1.0, 1.0),  # to the side, near the reach
        (-2.5, math.radians(-29), 0.45, 1.5, 1.5),
        (3.0, 0.0, 0.4, 10.0, 3.0),  # capped at max_kick_speed
        (0.0, 0.0, REACH - 1e-9, 0.5, 0.5),
    ],
)
def test_kick_in_front_within_reach(
    theta: float, bearing: float, dist: float, kick: float, speed: float
) -> None:
    sim = _kick_setup(theta, bearing, dist)
    bx0, by0 = float(sim.ball_x[0]), float(sim.ball_y[0])
    sim.step(0.0, 0.0, kick)
    # The kick sets the velocity along the heading (not towards the ball); rolling then
    # takes a dt off the speed and moves the ball (s + s') / 2 dt.
    hx, hy = math.cos(theta), math.sin(theta)
    s1 = speed - A * DT
    moved = (speed + s1) / 2.0 * DT
    assert _ball(sim) == pytest.approx(
        (bx0 + moved * hx, by0 + moved * hy, s1 * hx, s1 * hy), abs=1e-12, rel=0
    )


@pytest.mark.parametrize(
    ("bearing", "dist", "kick"),
    [
        (math.pi, 0.4, 2.0),  # behind
        (math.radians(35), 0.4, 2.0),  # beside, beyond kick_angle
        (math.radians(-35), 0.4, 2.0),
        (math.radians(90), 0.4, 2.0),
        (0.0, REACH + 0.01, 2.0),  # out of reach
        (0.0, 0.4, 0.0),  # no kick
        (0.0, 0.4, -1.0),  # a negative kick is none
    ],
)
def test_no_kick_behind_beside_out_of_reach_or_zero(
    bearing: float, dist: float, kick: float
) -> None:
    sim = _kick_setup(0.4, bearing, dist)
    before = _ball(sim)
    sim.step(0.0, 0.0, kick)
    assert _ball(sim) == before
    assert before[2:] == (0.0, 0.0)


def test_kick_adds_to_a_moving_ball() -> None:
    sim = _sim()
    sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=0.4, ball_y=0.0, ball_vy=0.5)
    sim.step(0.0, 0.0, 1.0)
    vx, vy = 1.0, 0.5  # the kick adds (1, 0) before rolling
    s = math.hypot(vx, vy)
    s1 = s - A * DT
    k = (s + s1) / 2.0 * DT / s
    assert _ball(sim) == pytest.approx(
        (0.4 + vx * k, vy * k, vx * s1 / s, vy * s1 / s), abs=1e-12, rel=0
    )


def test_a_kick_tops_up_the_speed_along_the_heading_it_does_not_add_to_it() -> None:
    # a ball rolling ahead at 1.5 m/s within reach: a kick of 1.0 leaves it as it is,
    # one of 2.0 brings it to 2.0 (before rolling takes a dt off the speed)
    for kick, speed in ((1.0, 1.5), (2.0, 2.0)):
        sim = _sim()
        sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=0.4, ball_y=0.0, ball_vx=1.5)
        sim.step(0.0, 0.0, kick)
        s1 = speed - A * DT
        assert _ball(sim)[2:] == pytest.approx((s1, 0.0), abs=1e-12, rel=0)


def test_a_kick_held_for_several_cycles_kicks_once() -> None:
    # a slow kick leaves the ball within reach for a few cycles: it is not kicked again
    sim = _sim()
    sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=0.38, ball_y=0.0)
    for _ in range(4):
        sim.step(0.0, 0.0, 0.3)
    ref = PioneerReference(BQ, np.random.default_rng(0))
    ref.reset(0.0, 0.0, 0.0, ball_x=0.38, ball_y=0.0)
    for _ in range(4):
        ref.step(0.0, 0.0, 0.3)
    # never faster than the kick, and the reference agrees
    assert 0.0 < float(sim.ball_vx[0]) <= 0.3
    assert float(sim.ball_vx[0]) == pytest.approx(ref.ball_vx, abs=1e-12)


def test_kick_is_judged_after_the_robot_moved() -> None:
    # Out of reach before the cycle (0.5 > 0.48), within reach after driving 0.08 m.
    sim = _sim()
    sim.reset(ONE, 0.0, 0.0, 0.0, v=0.8, ball_x=0.5, ball_y=0.0)
    sim.step(0.8, 0.0, 2.0)
    assert sim.x[0] == pytest.approx(0.08, abs=1e-12)
    assert _ball(sim) == pytest.approx((0.5 + 0.198, 0.0, 1.96, 0.0), abs=1e-12, rel=0)


@pytest.mark.parametrize("latency", [1, 2, 3])
def test_kick_passes_the_latency_buffer(latency: int) -> None:
    sim = _sim(dataclasses.replace(BQ, latency_cycles=latency))
    sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=0.4, ball_y=0.0)
    sim.step(0.0, 0.0, 2.0)
    assert sorted(sim.cmd_kick[:, 0].tolist()) == [0.0] * (latency - 1) + [2.0]
    for _ in range(latency - 1):
        assert _ball(sim) == (0.4, 0.0, 0.0, 0.0)
        sim.step(0.0, 0.0)  # kick=None is no kick
    assert _ball(sim) == (0.4, 0.0, 0.0, 0.0)
    sim.step(0.0, 0.0)
    assert _ball(sim) == pytest.approx((0.598, 0.0, 1.96, 0.0), abs=1e-12, rel=0)
    assert not sim.cmd_kick.any()


def test_reset_drops_pending_kicks() -> None:
    sim = _sim(dataclasses.replace(BQ, latency_cycles=2))
    sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=0.4, ball_y=0.0)
    sim.step(0.0, 0.0, 2.0)
    sim.teleport(ONE, 0.0, 0.0, 0.0)
    assert not sim.cmd_kick.any()
    for _ in range(3):
        sim.step(0.0, 0.0)
    assert _ball(sim) == (0.4, 0.0, 0.0, 0.0)


def test_nonfinite_kick_fails_the_lane_and_freezes_its_ball() -> None:
    sim = _sim(n=3)
    sim.reset(np.ones(3, bool), -5.0, -3.0, 0.0, ball_x=0.0, ball_y=0.0, ball_vx=1.0)
    sim.step(0.0, 0.0, np.array([0.0, math.nan, 0.0]))
    assert sim.failure_names() == ["none", "non-finite command", "none"]
    assert np.isfinite(sim.cmd_kick).all()
    for _ in range(3):
        sim.step(0.0, 0.0, 0.0)
    assert sim.ball_x[1] == 0.0 and sim.ball_vx[1] == 1.0  # frozen where it was
    assert sim.ball_x[0] == sim.ball_x[2] == pytest.approx(0.4 - A * 0.4**2 / 2, abs=1e-12)


def test_nonfinite_ball_state_fails_the_lane() -> None:
    sim = _sim(n=2)
    sim.reset(np.ones(2, bool), -5.0, -3.0, 0.0, ball_x=0.0, ball_y=0.0)
    sim.ball_vy[1] = math.inf  # corrupted from outside
    sim.step(0.0, 0.0)
    assert sim.failure_names() == ["none", "non-finite state"]
    assert sim.ball_y[1] == 0.0 and sim.x[1] == -5.0


# -- push -------------------------------------------------------------------------------


def _driving(ball_x: float, ball_y: float, **ball: float) -> PioneerSim:
    # A robot at the origin, heading 0, cruising at 0.8 m/s towards the ball.
    sim = _sim()
    sim.reset(ONE, 0.0, 0.0, 0.0, v=0.8, ball_x=ball_x, ball_y=ball_y, **ball)
    return sim


def test_robot_driving_into_a_resting_ball_pushes_it_at_its_own_speed() -> None:
    sim = _driving(1.01, 0.0)
    for k in range(1, 25):
        sim.step(0.8, 0.0)
        x = 0.08 * k
        assert sim.x[0] == pytest.approx(x, abs=1e-12)
        bx, by, vx, vy = _ball(sim)
        if x < 1.01 - TOUCH:  # not yet touched
            assert (bx, by, vx, vy) == (1.01, 0.0, 0.0, 0.0)
            continue
        # In contact, not inside, moving with the robot.
        assert bx - sim.x[0] == pytest.approx(TOUCH, abs=1e-12)
        assert math.hypot(bx - sim.x[0], by - sim.y[0]) >= TOUCH - 1e-12
        assert (by, vy) == (0.0, 0.0)
        assert vx == pytest.approx(0.8, abs=1e-12)
    assert sim.ball_x[0] == pytest.approx(24 * 0.08 + TOUCH, abs=1e-12)


def test_off_centre_push_moves_the_ball_out_along_the_line_of_centres() -> None:
    sim = _driving(1.01, 0.2)
    k = 0
    while True:
        k += 1
        sim.step(0.8, 0.0)
        x = 0.08 * k
        if math.hypot(1.01 - x, 0.2) < TOUCH:
            break
        assert _ball(sim) == (1.01, 0.2, 0.0, 0.0)
    d = math.hypot(1.01 - x, 0.2)
    ux, uy = (1.01 - x) / d, 0.2 / d
    along = 0.8 * ux  # the robot's velocity (0.8, 0) along the line of centres
    assert _ball(sim) == pytest.approx(
        (x + TOUCH * ux, TOUCH * uy, along * ux, along * uy), abs=1e-12, rel=0
    )


def test_push_keeps_a_faster_ball_velocity() -> None:
    # Deep overlap, the ball rolling away faster than the robot follows: moved out, its own
    # velocity (0.96 after rolling) kept.
    sim = _driving(0.2, 0.0, ball_vx=1.0)
    sim.step(0.8, 0.0)
    assert _ball(sim) == pytest.approx((0.08 + TOUCH, 0.0, 0.96, 0.0), abs=1e-12, rel=0)


def test_push_does_not_pull_a_ball_behind_a_reversing_robot() -> None:
    sim = _sim()
    sim.reset(ONE, 0.0, 0.0, 0.0, v=-0.5, ball_x=TOUCH - 0.05, ball_y=0.0)
    sim.step(-0.5, 0.0)
    assert _ball(sim) == pytest.approx((-0.05 + TOUCH, 0.0, 0.0, 0.0), abs=1e-12, rel=0)
    sim.step(-0.5, 0.0)
    assert _ball(sim) == pytest.approx((-0.05 + TOUCH, 0.0, 0.0, 0.0), abs=1e-12, rel=0)


def test_ball_on_the_robot_centre_is_pushed_out_along_the_heading() -> None:
    sim = _sim()
    sim.reset(ONE, 1.0, 1.0, 0.5, ball_x=1.0, ball_y=1.0)
    sim.step(0.0, 0.0)
    want = (1.0 + TOUCH * math.cos(0.5), 1.0 + TOUCH * math.sin(0.5), 0.0, 0.0)
    assert _ball(sim) == pytest.approx(want, abs=1e-12, rel=0)


# -- walls ------------------------------------------------------------------------------


@pytest.mark.parametrize("restitution", [0.5, 1.0, 0.0])
@pytest.mark.parametrize("corner", [(1, -1), (-1, 1)])
def test_wall_mirrors_the_ball_and_scales_its_velocity(
    restitution: float, corner: tuple[int, int]
) -> None:
    params = dataclasses.replace(BQ, ball=dataclasses.replace(BALL, wall_restitution=restitution))
    sx, sy = corner  # which corner of the field (6 x 4 m half-sizes) the ball rolls into
    sim = _sim(params)
    sim.reset(
        ONE, 0.0, 0.0, 0.0, ball_x=5.85 * sx, ball_y=3.85 * sy, ball_vx=0.6 * sx, ball_vy=0.8 * sy
    )
    sim.step(0.0, 0.0)
    # Rolling: speed 1.0 -> 0.96, 0.098 m along (0.6, 0.8): to (5.9088, 3.9284) beyond the
    # bounds 6 - 0.11 = 5.89 and 4 - 0.11 = 3.89; mirrored to 2 * 5.89 - 5.9088 = 5.8712
    # and 2 * 3.89 - 3.9284 = 3.8516, the velocity (0.576, 0.768) reversed and scaled.
    want = (
        5.8712 * sx,
        3.8516 * sy,
        -restitution * 0.576 * sx,
        -restitution * 0.768 * sy,
    )
    assert _ball(sim) == pytest.approx(want, abs=1e-12, rel=0)


def test_ball_stays_on_the_field_unless_a_robot_pushes_it_out() -> None:
    # The push comes after the walls, so a robot may hold the ball beyond a wall (until the
    # next cycle's walls); a ball off the field is always in contact with its robot.
    params = dataclasses.replace(
        PioneerParams(), field_x=(-1.0, 1.0), field_y=(-0.8, 0.8), ball=BALL
    )
    n = 64
    sim = PioneerSim(n, params, np.random.default_rng(1))
    rng = np.random.default_rng(2)
    sim.reset(np.ones(n, bool), *rng.uniform(-0.5, 0.5, (3, n)), ball_x=0.0, ball_y=0.0)
    held = 0
    for _ in range(200):
        sim.step(rng.uniform(-1.2, 1.2, n), rng.uniform(-6, 6, n), rng.uniform(0, 3, n))
        off = (np.abs(sim.ball_x) > 1.0 - 0.11) | (np.abs(sim.ball_y) > 0.8 - 0.11)
        gap = np.hypot(sim.ball_x - sim.x, sim.ball_y - sim.y)
        np.testing.assert_allclose(gap[off], TOUCH, rtol=0, atol=1e-12)
        held += int(off.sum())
    assert not sim.failed.any() and held > 0


# -- against the scalar reference -------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize(
    "modes", [("velocity", "velocity"), ("acceleration", "velocity"), ("velocity", "acceleration")]
)
@pytest.mark.parametrize("latency", [0, 1, 3])
def test_one_lane_equals_scalar_reference_with_a_ball(
    latency: int, modes: tuple[str, str], seed: int
) -> None:
    # A small field with full noise, so that kicks, pushes and bounces all happen.
    params = dataclasses.replace(
        PioneerParams(),
        latency_cycles=latency,
        trans_command=modes[0],
        rot_command=modes[1],
        field_x=(-1.5, 1.5),
        field_y=(-1.0, 1.0),
        ball=BALL,
    )
    sim = PioneerSim(1, params, np.random.default_rng(seed))
    ref = PioneerReference(params, np.random.default_rng(seed))
    sim.reset(ONE, 0.0, 0.0, 0.3, ball_x=0.5, ball_y=0.1, ball_vx=0.2)
    ref.reset(0.0, 0.0, 0.3, ball_x=0.5, ball_y=0.1, ball_vx=0.2)
    cmd = np.random.default_rng(seed + 10)
    faster = bounced = 0
    for _ in range(100):
        # Chase the ball, with random perturbations and random kicks.
        truth = ref.truth()
        assert truth.ball_bearing is not None
        v_want = 0.9 * math.cos(truth.ball_bearing) + cmd.uniform(-0.3, 0.3)
        w_want = 2.0 * truth.ball_bearing + cmd.uniform(-1.0, 1.0)
        c_trans = (v_want - ref.v) / 0.1 if modes[0] == "acceleration" else v_want
        c_rot = (w_want - ref.omega) / 0.1 if modes[1] == "acceleration" else w_want
        kick = cmd.uniform(0.0, 4.0) if cmd.uniform() < 0.4 else 0.0
        before = (ref.ball_vx, ref.ball_vy)
        sim.step(np.array([c_trans]), np.array([c_rot]), np.array([kick]))
        ref.step(c_trans, c_rot, kick)
        faster += math.hypot(ref.ball_vx, ref.ball_vy) > math.hypot(*before)
        bounced += ref.ball_vx * before[0] < 0 or ref.ball_vy * before[1] < 0
        got = [a[0] for a in state_arrays(sim, ball=True)[:6] + state_arrays(sim, ball=True)[-4:]]
        want = [ref.x, ref.y, ref.theta, ref.v, ref.omega, ref.t]
        want += [ref.ball_x, ref.ball_y, ref.ball_vx, ref.ball_vy]
        assert got == pytest.approx(want, abs=1e-12, rel=0)
        p, q = sim.observe(), ref.observe()
        assert [a[0] for a in p] == pytest.approx(list(q), abs=1e-12, rel=0)
        assert len(list(q)) == 11
    assert not sim.failed[0] and not ref.failed
    assert faster >= 2 and bounced >= 1  # the ball was kicked or pushed, and bounced


def test_reference_kick_without_a_ball_is_checked_and_ignored() -> None:
    ref = PioneerReference(PioneerParams(), np.random.default_rng(0))
    ref.step(0.5, 0.0, 2.0)
    assert not ref.failed
    ref.step(0.5, 0.0, math.nan)
    assert ref.failure_reason == "non-finite command"


# -- set-up -----------------------------------------------------------------------------


def test_select_keeps_balls() -> None:
    # Without actuation noise each lane's path does not depend on the others.
    params = dataclasses.replace(BQ, latency_cycles=2)
    whole, part = _sim(params, 6), _sim(params, 6)
    rng = np.random.default_rng(3)
    start = rng.uniform(-1, 1, (4, 6))
    cmds = [(rng.uniform(-1, 1, 6), rng.uniform(-3, 3, 6), rng.uniform(0, 3, 6)) for _ in range(30)]
    for sim in (whole, part):
        sim.reset(np.ones(6, bool), 0.0, 0.0, 0.0, ball_x=start[0], ball_y=start[1])
        sim.teleport(np.ones(6, bool), start[2], start[3], 0.0, ball_vx=0.3)
        for ct, cr, kc in cmds[:10]:
            sim.step(ct, cr, kc)
    keep = np.array([5, 1, 2])
    part.select(keep)
    for a, b in zip(state_arrays(whole, ball=True), state_arrays(part, ball=True), strict=True):
        np.testing.assert_array_equal(a[..., keep], b)
    for ct, cr, kc in cmds[10:]:
        whole.step(ct, cr, kc)
        part.step(ct[keep], cr[keep], kc[keep])
    for a, b in zip(state_arrays(whole, ball=True), state_arrays(part, ball=True), strict=True):
        np.testing.assert_array_equal(a[..., keep], b)
    for a, b in zip(whole.observe(), part.observe(), strict=True):
        assert a.shape == (6,) and b.shape == (3,)


def test_reset_and_teleport_place_the_ball_by_mask_or_leave_it() -> None:
    sim = _sim(n=3)
    mask = np.array([True, False, True])
    sim.reset(mask, 0.0, 0.0, 0.0, ball_x=np.array([1.0, 9.0, 2.0]), ball_vy=0.5)
    assert sim.ball_x.tolist() == [1.0, 0.0, 2.0]
    assert sim.ball_vy.tolist() == [0.5, 0.0, 0.5]
    assert sim.ball_y.tolist() == [0.0, 0.0, 0.0] and not sim.ball_vx.any()
    sim.teleport(np.ones(3, bool), 0.0, 0.0, 0.0, ball_y=-1.0)  # the rest is kept
    assert sim.ball_x.tolist() == [1.0, 0.0, 2.0]
    assert sim.ball_y.tolist() == [-1.0] * 3 and sim.ball_vy.tolist() == [0.5, 0.0, 0.5]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"ball_x": math.nan}, "non-finite ball_x"),
        ({"ball_vy": np.array([0.0, math.inf])}, "non-finite ball_vy"),
        ({"ball_y": np.zeros(3)}, "ball_y must be a scalar or shape"),
    ],
)
def test_bad_ball_placement_raises_and_changes_nothing(kwargs: dict[str, Any], match: str) -> None:
    sim = _sim(n=2)
    sim.reset(np.ones(2, bool), 0.0, 0.0, 0.0, ball_x=1.0)
    before = [a.copy() for a in state_arrays(sim, ball=True)]
    for method in (sim.reset, sim.teleport):
        with pytest.raises(SimError, match=match):
            method(np.ones(2, bool), 2.0, 2.0, 2.0, **{"ball_x": 3.0, **kwargs})
    for a, b in zip(before, state_arrays(sim, ball=True), strict=True):
        np.testing.assert_array_equal(a, b)
    sim.reset(np.array([True, False]), 0.0, 0.0, 0.0, ball_x=np.array([0.5, math.nan]))
    assert sim.ball_x.tolist() == [0.5, 1.0]  # unmasked entries are not looked at


def test_ball_arguments_without_a_ball_raise() -> None:
    sim = _sim(QUIET)
    with pytest.raises(SimError, match=r"ball_x, ball_vy given, but PioneerParams\.ball is None"):
        sim.reset(ONE, 0.0, 0.0, 0.0, ball_x=1.0, ball_vy=0.0)
    ref = PioneerReference(QUIET, np.random.default_rng(0))
    with pytest.raises(SimError, match=r"PioneerParams\.ball is None"):
        ref.teleport(0.0, 0.0, 0.0, ball_y=1.0)
    assert not sim.ball_x.any() and not sim.ball_vy.any()


# -- perception -------------------------------------------------------------------------


def test_observe_with_a_ball_draws_four_more_rows_after_the_robot() -> None:
    n = 5
    sim = PioneerSim(n, dataclasses.replace(PioneerParams(), ball=BALL), np.random.default_rng(7))
    rng = np.random.default_rng(8)
    bx, by, bvx, bvy = rng.uniform(-2, 2, (4, n))
    sim.reset(np.ones(n, bool), *rng.uniform(-2, 2, (3, n)), ball_x=bx, ball_y=by)
    sim.teleport(np.ones(n, bool), sim.x, sim.y, sim.theta, ball_vx=bvx, ball_vy=bvy)
    p = sim.observe()
    twin = np.random.default_rng(7)
    q = PioneerParams()
    xy, th = q.perception_noise_xy, q.perception_noise_theta
    scales = [xy, xy, th, q.perception_noise_v, q.perception_noise_omega]
    robot = NormalDraws(5 * n, scales).draw(twin).reshape(5, n)
    ball = NormalDraws(4 * n, BALL.perception_noise).draw(twin).reshape(4, n)
    np.testing.assert_array_equal(p.x, robot[0] + sim.x)
    for got, row, true in zip(
        (p.ball_x, p.ball_y, p.ball_vx, p.ball_vy), ball, (bx, by, bvx, bvy), strict=True
    ):
        np.testing.assert_array_equal(got, row + true)
    assert p.ball_x is not None and p.ball_y is not None
    dx, dy = p.ball_x - p.x, p.ball_y - p.y
    np.testing.assert_allclose(p.ball_distance, np.hypot(dx, dy), rtol=0, atol=1e-15)
    # The bearing is relative to the perceived heading, wrapped.
    assert p.ball_bearing is not None
    assert ((p.ball_bearing >= -math.pi) & (p.ball_bearing < math.pi)).all()
    np.testing.assert_allclose(np.cos(p.ball_bearing + p.theta), dx / p.ball_distance, atol=1e-12)
    np.testing.assert_allclose(np.sin(p.ball_bearing + p.theta), dy / p.ball_distance, atol=1e-12)
    # The generator advanced by exactly the draws of the 9 n normals.
    assert sim.rng.bit_generator.state == twin.bit_generator.state


def test_ball_perception_noise_statistics() -> None:
    n = 20_000
    sim = PioneerSim(n, dataclasses.replace(QUIET, ball=BALL), np.random.default_rng(0))
    sim.reset(np.ones(n, bool), 0.0, 0.0, 0.0, ball_x=1.0, ball_y=-1.0, ball_vx=0.5)
    p = sim.observe()
    assert p.ball_x is not None and p.ball_vx is not None
    assert abs(p.ball_x.mean() - 1.0) < 1e-3 and 0.019 < p.ball_x.std() < 0.021
    assert abs(p.ball_vx.mean() - 0.5) < 1e-3 and 0.019 < p.ball_vx.std() < 0.021
    assert (p.x == 0.0).all()  # no robot noise


@pytest.mark.parametrize(("theta", "bearing"), [(3.0, math.pi - 3.0), (-3.0, 3.0 - math.pi)])
def test_ball_distance_and_wrapped_bearing_without_noise(theta: float, bearing: float) -> None:
    # The ball 1 m due -x of the robot: bearing pi - theta, wrapped into [-pi, pi).
    ball = dataclasses.replace(BALL, perception_noise=0.0)
    sim = PioneerSim(1, dataclasses.replace(QUIET, ball=ball), np.random.default_rng(0))
    sim.reset(ONE, 1.0, 1.0, theta, ball_x=0.0, ball_y=1.0)
    for p in (sim.observe(), sim.truth()):
        assert p.ball_distance is not None and p.ball_bearing is not None
        assert p.ball_distance[0] == 1.0
        assert p.ball_bearing[0] == pytest.approx(bearing, abs=1e-12)


def test_truth_is_a_copy_of_the_true_state_and_draws_nothing() -> None:
    sim = PioneerSim(3, dataclasses.replace(PioneerParams(), ball=BALL), np.random.default_rng(0))
    sim.reset(np.ones(3, bool), 0.5, -0.5, 1.0, ball_x=[1.0, 2.0, 3.0], ball_vy=0.25)
    state = sim.rng.bit_generator.state
    t = sim.truth()
    assert sim.rng.bit_generator.state == state
    assert len(list(t)) == 11
    assert t.ball_x is not None and t.ball_vy is not None and t.ball_distance is not None
    assert t.ball_x.tolist() == [1.0, 2.0, 3.0] and t.ball_vy.tolist() == [0.25] * 3
    np.testing.assert_allclose(t.ball_distance, np.hypot(sim.ball_x - 0.5, 0.5), atol=1e-15)
    t.ball_x[0] = 99.0
    t.x[0] = 99.0
    assert sim.ball_x[0] == 1.0 and sim.x[0] == 0.5


def test_percept_with_a_ball_iterates_over_all_eleven_fields() -> None:
    sim = PioneerSim(4, dataclasses.replace(PioneerParams(), ball=BALL), np.random.default_rng(0))
    p = sim.observe()
    assert len(list(p)) == 11
    lanes = np.array([False, True, True, False])
    q = Percept(*(a[lanes] for a in p))
    assert q.ball_bearing is not None and p.ball_bearing is not None
    np.testing.assert_array_equal(q.ball_bearing, p.ball_bearing[lanes])


# -- parameters -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "change",
    [
        {"radius": 0.0},
        {"radius": math.nan},
        {"rolling_friction": -0.1},
        {"wall_restitution": 1.5},
        {"wall_restitution": -0.1},
        {"perception_noise": math.inf},
        {"kick_reach": -0.01},
        {"kick_angle": 4.0},
        {"kick_angle": -0.1},
        {"max_kick_speed": 0.0},
        {"max_kick_speed": True},
        {"radius": 5.0},  # the 8 m wide field has no room for it
    ],
)
def test_impossible_ball_params_raise(change: dict[str, object]) -> None:
    params = dataclasses.replace(PioneerParams(), ball=dataclasses.replace(BALL, **change))  # type: ignore[arg-type]
    with pytest.raises(SimError):
        params.validate()
    with pytest.raises(SimError):
        PioneerSim(1, params, np.random.default_rng(0))


@pytest.mark.parametrize("change", [{"robot_radius": 0.0}, {"robot_radius": -1.0}, {"ball": 0.5}])
def test_impossible_robot_radius_or_ball_raise(change: dict[str, object]) -> None:
    params = dataclasses.replace(PioneerParams(), **change)  # type: ignore[arg-type]
    with pytest.raises(SimError):
        params.validate()


def test_default_ball_params_are_the_documented_ones() -> None:
    b = BallParams()
    assert (b.radius, b.rolling_friction, b.wall_restitution, b.perception_noise) == (
        0.11,
        0.4,
        0.5,
        0.02,
    )
    assert (b.kick_reach, b.max_kick_speed) == (0.12, 3.0)
    assert b.kick_angle == pytest.approx(math.radians(30))
    assert PioneerParams().robot_radius == 0.25 and PioneerParams().ball is None
