"""What the simulated robots perceive: the :class:`Percept` of every lane."""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from rpllearn.angles import wrap_angle

__all__ = ["Percept", "locate"]


class Percept(NamedTuple):
    """What the robots perceive of their state: true state plus perception noise.

    Every field is a fresh ``float64`` array of shape ``(n,)``. The ball's fields are
    ``None`` without a ball. ``ball_distance`` and ``ball_bearing`` (wrapped into
    ``[-pi, pi)``, relative to the heading) locate the ball's centre from the robot's, both
    as perceived.

    Iterating a percept yields the fields that are not ``None`` (the five of the robot, then
    the six of the ball, if any), so ``Percept(*(a[lanes] for a in p))`` and
    ``zip(p, q)`` work whether or not there is a ball; ``len`` and indexing see all eleven.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]  # wrapped into [-pi, pi)
    v: NDArray[np.float64]
    omega: NDArray[np.float64]
    ball_x: NDArray[np.float64] | None = None
    ball_y: NDArray[np.float64] | None = None
    ball_vx: NDArray[np.float64] | None = None
    ball_vy: NDArray[np.float64] | None = None
    ball_distance: NDArray[np.float64] | None = None
    ball_bearing: NDArray[np.float64] | None = None  # wrapped into [-pi, pi)

    def __iter__(self) -> Iterator[NDArray[np.float64]]:
        """The fields that are present, in order (the ball's only with a ball)."""
        for value in tuple.__iter__(self):
            if value is not None:
                yield value


def locate(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    bx: NDArray[np.float64],
    by: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Distance and bearing (relative to theta, wrapped) of (bx, by) from (x, y)."""
    dx = bx - x
    dy = by - y
    dist: NDArray[np.float64] = np.sqrt(dx * dx + dy * dy)
    bearing: NDArray[np.float64] = np.arctan2(dy, dx)
    bearing -= theta
    wrap_angle(bearing)
    return dist, bearing
