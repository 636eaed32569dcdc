"""A programmed routine for ``navigate_without_orientation``: pure pursuit towards a point.

This is the hand-written baseline the learned routines are compared with: the classical
pure-pursuit law drives the circular arc through the target that is tangent to the robot's
heading, whose curvature is ``2 sin(alpha) / L`` for a target at distance ``L`` and bearing
``alpha``. A few practical additions make it drive a real (simulated) Pioneer well:

- the speed drops with the bearing (a target far to the side is not driven to at full
  speed), and for targets beyond ``turn_in_place`` the robot turns on the spot;
- a proportional heading term ``heading_gain * alpha`` keeps turning when the speed is low,
  where the pure-pursuit rate ``v * curvature`` would vanish;
- the speed is limited to ``sqrt(2 decel L)``, so that the robot can stop at a final goal;
  with the default ``decel`` this leaves full speed for targets at the usual lookahead.

Everything is vectorized over lanes and SI (m, rad, s).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.nav.drive import Approach
from rpllearn.sim.pioneer import Percept, wrap_angle

__all__ = ["pure_pursuit", "pure_pursuit_approach"]


def pure_pursuit(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    target_x: ArrayLike,
    target_y: ArrayLike,
    *,
    v_max: float = 1.0,
    omega_max: float = math.radians(120.0),
    decel: float = 1.0,
    turn_in_place: float = math.radians(75.0),
    heading_gain: float = 2.5,
    min_distance: float = 0.05,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Commands ``(c_trans, c_rot)`` (m/s, rad/s) that drive each robot towards its target.

    ``x, y, theta`` is the robot pose, ``target_x, target_y`` the point to approach (all
    broadcast to a common shape). ``v_max`` and ``omega_max`` bound the commands, ``decel``
    (m/s^2) sets the braking profile ``v <= sqrt(2 decel L)`` towards the target,
    ``turn_in_place`` (rad) is the bearing beyond which the robot rotates on the spot,
    ``heading_gain`` (1/s) the minimum turn rate per radian of bearing, and ``min_distance``
    (m) guards the curvature against a target on top of the robot.

    The law is mirror-symmetric: mirroring the target in the robot's heading line negates
    ``c_rot`` and leaves ``c_trans`` unchanged.
    """
    px, py, pth, tx, ty = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (x, y, theta, target_x, target_y))
    )
    dx = tx - px
    dy = ty - py
    dist = np.hypot(dx, dy)
    alpha = np.atleast_1d(np.arctan2(dy, dx) - pth).astype(np.float64)
    wrap_angle(alpha)
    alpha = alpha.reshape(dist.shape)
    abs_alpha = np.abs(alpha)

    # Speed: linear fall-off with the bearing down to zero at `turn_in_place`, and the
    # braking profile for the distance to the target.
    bearing_factor = np.clip(1.0 - abs_alpha / turn_in_place, 0.0, 1.0)
    v = np.minimum(v_max * bearing_factor, np.sqrt(2.0 * decel * dist))

    # Turn rate: pure pursuit, v * 2 sin(alpha) / L, but at least the proportional heading
    # term so that slow (or turning-on-the-spot) robots still turn towards the target.
    curvature = 2.0 * np.sin(alpha) / np.maximum(dist, min_distance)
    omega_pp = v * curvature
    omega_p = heading_gain * alpha
    omega = np.where(np.abs(omega_pp) >= np.abs(omega_p), omega_pp, omega_p)
    omega = np.clip(omega, -omega_max, omega_max)
    c_trans: NDArray[np.float64] = np.asarray(v, dtype=np.float64)
    c_rot: NDArray[np.float64] = np.asarray(omega, dtype=np.float64)
    return c_trans, c_rot


def pure_pursuit_approach(**params: float) -> Approach:
    """The pure-pursuit routine as an ``Approach`` for :func:`rpllearn.nav.drive.run_navigation`.

    ``params`` are the keyword parameters of :func:`pure_pursuit` (``v_max``, ...).
    """
    # Fail on a misspelt parameter now rather than in the first control cycle.
    pure_pursuit(0.0, 0.0, 0.0, 1.0, 0.0, **params)

    def approach(
        percept: Percept, target_x: NDArray[np.float64], target_y: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return pure_pursuit(percept.x, percept.y, percept.theta, target_x, target_y, **params)

    return approach
