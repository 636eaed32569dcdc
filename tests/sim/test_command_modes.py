"""Command modes: translational and rotational commands as velocities or accelerations."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rpllearn.errors import SimError
from rpllearn.sim import COMMAND_MODES, PioneerParams, PioneerReference, PioneerSim
from tests.sim.helpers import QUIET

ACCEL = dataclasses.replace(QUIET, trans_command="acceleration", rot_command="acceleration")
DT = QUIET.control_cycle  # 0.1 s; max_trans_accel 1.5 m/s^2, max_rot_accel 6 rad/s^2


def _pair(params: PioneerParams, **reset: float) -> tuple[PioneerSim, PioneerReference]:
    sim = PioneerSim(1, params, np.random.default_rng(0))
    ref = PioneerReference(params, np.random.default_rng(0))
    sim.reset(np.ones(1, bool), 0.0, 0.0, 0.0, **reset)
    ref.reset(0.0, 0.0, 0.0, **reset)
    return sim, ref


def _run(
    sim: PioneerSim, ref: PioneerReference, cmds: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    # Speeds after each step; the scalar reference must agree exactly.
    out = []
    for c_trans, c_rot in cmds:
        sim.step(c_trans, c_rot)
        ref.step(c_trans, c_rot)
        assert (sim.v[0], sim.omega[0]) == pytest.approx((ref.v, ref.omega), abs=1e-15, rel=0)
        out.append((float(sim.v[0]), float(sim.omega[0])))
    return out


def _close(got: list[tuple[float, float]], want: list[tuple[float, float]]) -> None:
    np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=1e-12)


def test_acceleration_commands_integrate_with_clipping_and_latency() -> None:
    # Latency 1: the first cycle applies the reset's buffer (no acceleration); the command
    # 3.0 m/s^2 is clipped to 1.5, 10 rad/s^2 to 6, -20 to -6.
    sim, ref = _pair(ACCEL)
    cmds = [(1.0, 2.0), (1.0, 10.0), (3.0, -1.0), (-0.5, -20.0), (0.0, 0.0), (0.0, 0.0)]
    want = [
        (0.0, 0.0),  # the buffered reset command
        (0.1, 0.2),  # + 1.0 m/s^2, + 2 rad/s^2 for 0.1 s
        (0.2, 0.8),  # + 1.0, + 6 (10 clipped)
        (0.35, 0.7),  # + 1.5 (3.0 clipped), - 1
        (0.30, 0.1),  # - 0.5, - 6 (-20 clipped)
        (0.30, 0.1),  # no acceleration: the speeds are kept
    ]
    _close(_run(sim, ref, cmds), want)


@pytest.mark.parametrize("latency", [0, 2, 3])
def test_acceleration_commands_pass_the_latency_buffer(latency: int) -> None:
    params = dataclasses.replace(ACCEL, latency_cycles=latency)
    sim, ref = _pair(params, v=0.5, omega=-1.0)
    # A reset in acceleration mode buffers "no acceleration": the robot cruises.
    assert sim.cmd_trans.tolist() == [[0.0]] * latency
    assert sim.cmd_rot.tolist() == [[0.0]] * latency
    speeds = _run(sim, ref, [(1.0, 3.0)] * (latency + 3))
    want = [(0.5, -1.0)] * latency + [(0.5 + 0.1 * k, -1.0 + 0.3 * k) for k in (1, 2, 3)]
    _close(speeds, want)


def test_acceleration_mode_target_is_saturated_at_the_wheels() -> None:
    # v = 1.1, +1.5 m/s^2 aims at 1.25 m/s; the wheels allow 1.2 (no rotation).
    params = dataclasses.replace(ACCEL, latency_cycles=0)
    sim, ref = _pair(params, v=1.1)
    _close(_run(sim, ref, [(1.5, 0.0), (1.5, 0.0)]), [(1.2, 0.0)] * 2)
    # Rotating too: the wheel budget |v| + |omega| b / 2 <= 1.2 is shared with one factor.
    sim, ref = _pair(params, v=1.0, omega=1.0)
    (v, w), *_ = _run(sim, ref, [(1.5, 6.0)])
    vt, wt = 1.0 + 0.15, 1.0 + 0.6
    scale = 1.2 / (vt + wt * 0.33 / 2)
    assert (v, w) == pytest.approx((vt * scale, wt * scale), abs=1e-12)


def test_acceleration_mode_position_follows_the_speeds() -> None:
    # Straight ahead from rest, +1.0 m/s^2 with latency 0: x is the sum of v_k dt.
    params = dataclasses.replace(ACCEL, latency_cycles=0)
    sim, ref = _pair(params)
    speeds = _run(sim, ref, [(1.0, 0.0)] * 5)
    assert [v for v, _ in speeds] == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5], abs=1e-12)
    assert sim.x[0] == pytest.approx(DT * (0.1 + 0.2 + 0.3 + 0.4 + 0.5), abs=1e-12)
    assert sim.y[0] == 0.0 and sim.theta[0] == 0.0


def test_mixed_modes_velocity_translation_acceleration_rotation() -> None:
    params = dataclasses.replace(QUIET, rot_command="acceleration", latency_cycles=1)
    sim, ref = _pair(params, v=0.4, omega=0.5)
    # Velocity mode buffers the start speed, acceleration mode no acceleration.
    assert sim.cmd_trans.tolist() == [[0.4]] and sim.cmd_rot.tolist() == [[0.0]]
    speeds = _run(sim, ref, [(0.7, -2.0), (0.7, -2.0), (0.7, -2.0)])
    # v approaches the set-point 0.7 at <= 0.15 per cycle; omega loses 0.2 a cycle.
    _close(speeds, [(0.4, 0.5), (0.55, 0.3), (0.7, 0.1)])


def test_nonfinite_acceleration_command_fails_the_lane() -> None:
    sim = PioneerSim(2, ACCEL, np.random.default_rng(0))
    sim.step(np.array([1.0, math.inf]), 0.0)
    sim.step(1.0, 0.0)
    assert sim.failure_names() == ["none", "non-finite command"]
    assert np.isfinite(sim.cmd_trans).all()
    assert sim.v.tolist() == pytest.approx([0.1, 0.0])


@pytest.mark.parametrize(
    "change",
    [
        {"trans_command": "speed"},
        {"rot_command": "Acceleration"},
        {"rot_command": 1},
        {"trans_command": None},
    ],
)
def test_unknown_command_mode_raises(change: dict[str, object]) -> None:
    params = dataclasses.replace(PioneerParams(), **change)  # type: ignore[arg-type]
    with pytest.raises(SimError, match="velocity, acceleration"):
        params.validate()
    with pytest.raises(SimError):
        PioneerSim(1, params, np.random.default_rng(0))


def test_command_modes_listed() -> None:
    assert COMMAND_MODES == ("velocity", "acceleration")
    for mode in COMMAND_MODES:
        dataclasses.replace(PioneerParams(), trans_command=mode, rot_command=mode).validate()
