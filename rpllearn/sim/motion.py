"""The keywords that place a robot and its ball, shared by the simulator and its reference."""

from __future__ import annotations

from typing import Generic, Literal, TypeAlias, TypedDict, TypeVar

from numpy.typing import ArrayLike

__all__ = ["LaneMotion", "Motion", "PerLane", "given_ball"]

V = TypeVar("V")


class Motion(TypedDict, Generic[V], total=False):
    """The keywords of ``reset`` and ``teleport`` after the pose, each one optional: the
    velocities ``v`` (m/s) and ``omega`` (rad/s), 0.0 (at rest) when omitted, and the
    ball's place ``ball_x``, ``ball_y`` (m) and speed ``ball_vx``, ``ball_vy`` (m/s), each
    left as it is when omitted or None. ``V`` is a value's type: a float for the reference,
    a scalar or one value a lane for :class:`~rpllearn.sim.PioneerSim`."""

    v: V
    omega: V
    ball_x: V | None
    ball_y: V | None
    ball_vx: V | None
    ball_vy: V | None


#: A scalar, or an array of shape ``(n,)``: one value for every lane of a simulator.
PerLane: TypeAlias = ArrayLike
#: The keywords of :meth:`PioneerSim.reset` and :meth:`PioneerSim.teleport`.
LaneMotion: TypeAlias = Motion[PerLane]

_BallKey = Literal["ball_x", "ball_y", "ball_vx", "ball_vy"]
_BALL_KEYS: tuple[_BallKey, ...] = ("ball_x", "ball_y", "ball_vx", "ball_vy")


def given_ball(motion: Motion[V]) -> dict[str, V]:
    """The ball's keywords given (and not None) in ``motion``, in the order of the ball's
    state (x, y, vx, vy)."""
    return {name: value for name in _BALL_KEYS if (value := motion.get(name)) is not None}
