"""What the simulator tests share: a robot without noise and the arrays of a simulator's state."""

from __future__ import annotations

from typing import Any

import numpy as np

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
