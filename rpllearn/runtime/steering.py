"""Steering laws of the programmed routines: pure pursuit towards a point, a turn on the spot.

Pure pursuit is the hand-written baseline the learned approach routines are compared with
(:mod:`rpllearn.control`), and the way a collect plan's ``go_to ... via: routine`` drives to
its start pose. The classical
pure-pursuit law drives the circular arc through the target that is tangent to the robot's
heading, whose curvature is ``2 sin(alpha) / L`` for a target at distance ``L`` and bearing
``alpha``. A few practical additions make it drive a real (simulated) Pioneer well:

- the speed drops with the bearing (a target far to the side is not driven to at full
  speed), and for targets beyond ``turn_in_place`` the robot turns on the spot;
- a proportional heading term ``heading_gain * alpha`` keeps turning when the speed is low,
  where the pure-pursuit rate ``v * curvature`` would vanish;
- the speed is limited to ``sqrt(2 decel L)``, so that the robot can stop at a final goal;
  with the default ``decel`` this leaves full speed for targets at the usual lookahead.

Everything is vectorized over lanes and SI (m, rad, s). The parameters' defaults are the
catalog's (:data:`rpllearn.catalog.PROGRAMMED_ROUTINES`), in one place.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn import catalog
from rpllearn.angles import wrap_angle
from rpllearn.sim import Percept

__all__ = ["drive_to_pose", "pure_pursuit", "turn_rate"]

_PURSUIT = catalog.PROGRAMMED_ROUTINES["pure_pursuit"].defaults()
_TURN = catalog.PROGRAMMED_ROUTINES["turn"].defaults()
#: go_to: a heading within this of the pose's counts as reached.
HEADING_TOLERANCE = float(np.radians(1.0))
#: go_to: a robot this slow (m/s and rad/s) counts as at rest.
AT_REST = 0.02


def pure_pursuit(
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    target_x: ArrayLike,
    target_y: ArrayLike,
    *,
    v_max: float,
    omega_max: float,
    decel: float,
    turn_in_place: float,
    heading_gain: float,
    min_distance: float,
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


def turn_rate(
    theta: ArrayLike, target: ArrayLike, *, gain: float, max_rate: float
) -> NDArray[np.float64]:
    """The turn rate (rad/s) that turns a robot on the spot from ``theta`` to ``target``:
    ``gain`` (1/s) times the wrapped heading error, limited to ``max_rate``."""
    err = np.atleast_1d(np.asarray(target, np.float64) - np.asarray(theta, np.float64))
    err = err.astype(np.float64)
    wrap_angle(err)
    out: NDArray[np.float64] = np.clip(gain * err, -max_rate, max_rate)
    return out


def drive_to_pose(
    robot: Percept,
    target_x: NDArray[np.float64],
    target_y: NDArray[np.float64],
    target_theta: NDArray[np.float64],
    *,
    tolerance: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """The go_to routine of collect plans: pure pursuit from the `robot`'s perceived pose to
    the target position (within `tolerance`), then a turn on the spot to the heading.
    Returns the commands and the lanes at the pose and at rest (an experience starts from
    rest)."""
    x, y, theta, v, omega = robot.x, robot.y, robot.theta, robot.v, robot.omega
    far = np.hypot(x - target_x, y - target_y) > tolerance
    c_v, c_w = pure_pursuit(x, y, theta, target_x, target_y, **_PURSUIT)
    err = np.array(target_theta - theta, np.float64)
    wrap_angle(err)
    turning = ~far & (np.abs(err) > HEADING_TOLERANCE)
    turn = turn_rate(theta, theta + err, gain=_TURN["gain"], max_rate=_TURN["max_rate"])
    moving = (np.abs(v) > AT_REST) | (np.abs(omega) > AT_REST)
    still: NDArray[np.bool_] = ~far & ~turning & ~moving
    out_v: NDArray[np.float64] = np.where(far, c_v, 0.0)
    out_w: NDArray[np.float64] = np.where(far, c_w, np.where(turning, turn, 0.0))
    return out_v, out_w, still
