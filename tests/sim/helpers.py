"""What the simulator tests share: a robot without noise and the arrays of a simulator's state."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rpllearn.sim import PioneerParams

#: The default robot without actuation or perception noise (latency as by default).
QUIET = PioneerParams(
    actuation_noise=0.0,
    perception_noise_xy=0.0,
    perception_noise_theta=0.0,
    perception_noise_v=0.0,
    perception_noise_omega=0.0,
)


def state_arrays(sim: Any, ball: bool = False) -> list[np.ndarray]:
    """Every array of a simulator's state (of a frozen copy's too), the ball's with `ball`."""
    robot = [sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.t, sim.failed, sim.failure]
    robot += [sim.cmd_trans, sim.cmd_rot]
    if ball:
        robot += [sim.cmd_kick, sim.ball_x, sim.ball_y, sim.ball_vx, sim.ball_vy]
    return robot


def step_alike(sim: Any, ref: Any, c_trans: float, c_rot: float) -> None:
    """Step lane 0 of `sim` and the scalar reference `ref` by one command: their states and
    then their percepts must agree to 1e-12."""
    sim.step(np.array([c_trans]), np.array([c_rot]))
    ref.step(c_trans, c_rot)
    got = (sim.x[0], sim.y[0], sim.theta[0], sim.v[0], sim.omega[0], sim.t[0])
    want = (ref.x, ref.y, ref.theta, ref.v, ref.omega, ref.t)
    assert got == pytest.approx(want, abs=1e-12, rel=0)
    p, q = sim.observe(), ref.observe()
    assert [a[0] for a in p] == pytest.approx(list(q), abs=1e-12, rel=0)
