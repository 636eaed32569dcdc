"""The Gymnasium environments' observation and action spaces, from what each quantity is.

Observation and action are the simulator's percepts and commands as
:data:`rpllearn.catalog.QUANTITIES` declares them, in its order (:func:`observed_roles`,
:func:`commanded_roles`), every one SI; each box follows from the quantity's meaning and
dimension and the robot's parameters (:func:`layout`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np

from rpllearn import catalog
from rpllearn.errors import SimError
from rpllearn.sim.params import PioneerParams
from rpllearn.sim.task import EpisodeTask

if TYPE_CHECKING:
    from gymnasium import spaces

__all__ = [
    "OBSERVATION_MARGIN",
    "SI_UNITS",
    "Layout",
    "commanded_roles",
    "layout",
    "observed_roles",
]

#: How far beyond the field the observation box reaches (m).
OBSERVATION_MARGIN = 1.0
#: The SI unit of every dimension of :data:`rpllearn.catalog.QUANTITIES`.
SI_UNITS: Final[Mapping[str, str]] = {
    "length": "m",
    "angle": "rad",
    "length/time": "m/s",
    "angle/time": "rad/s",
    "length/time**2": "m/s**2",
    "angle/time**2": "rad/s**2",
}


def observed_roles(params: PioneerParams) -> tuple[str, ...]:
    """The observation's quantities: every percept of the catalog, the ball's with a ball."""
    ball = params.ball is not None
    return tuple(
        q.role for q in catalog.QUANTITIES if not q.command and (q.entity != "ball" or ball)
    )


def commanded_roles(params: PioneerParams, task: EpisodeTask | None = None) -> tuple[str, ...]:
    """The action's quantities: every command of the catalog (the kick with a ball), or,
    with a task, those of them the task gives."""
    ball = params.ball is not None
    roles = [q.role for q in catalog.QUANTITIES if q.command and (q.role != "kick" or ball)]
    return tuple(r for r in roles if task is None or r in task.commands)


def _accelerated(role: str, params: PioneerParams) -> bool:
    """Whether the command ``role`` is an acceleration under ``params``."""
    mode = catalog.COMMAND_MODES.get(role)
    return mode is not None and getattr(params, mode) == "acceleration"


def _unit(role: str, params: PioneerParams) -> str:
    """The SI unit of one quantity (a command's depends on its mode)."""
    q = catalog.BY_ROLE[role]
    dimension = q.dimension
    if _accelerated(role, params) and q.accel_dimension is not None:
        dimension = q.accel_dimension
    return SI_UNITS[dimension]


def _bounds(role: str, params: PioneerParams) -> tuple[float, float]:
    """The box of one quantity, SI, from what it is (its meaning and dimension)."""
    q = catalog.BY_ROLE[role]
    vmax = params.max_wheel_speed
    wmax = 2.0 * vmax / params.wheel_base
    (x0, x1), (y0, y1) = params.field_x, params.field_y
    m = OBSERVATION_MARGIN
    if q.quantity == "position":
        return (x0 - m, x1 + m) if q.dims[0] == "x" else (y0 - m, y1 + m)
    if q.dimension == "angle":
        return -math.pi, math.pi
    if q.quantity == "distance":
        return 0.0, math.hypot(x1 - x0 + 2.0 * m, y1 - y0 + 2.0 * m)
    if role == "kick":
        assert params.ball is not None
        return 0.0, params.ball.max_kick_speed
    if q.command:
        if _accelerated(role, params):
            a = params.max_trans_accel if q.dims[0] == "translational" else params.max_rot_accel
            return -a, a
        top = vmax if q.dims[0] == "translational" else wmax
        return -top, top
    if q.entity == "ball":  # pushed or kicked, never faster than the kick or the robot
        fast = 2.0 * max(vmax, params.ball.max_kick_speed if params.ball else 0.0)
        return -fast, fast
    top = vmax if q.dimension == "length/time" else wmax
    return -2.0 * top, 2.0 * top


@dataclass(frozen=True)
class Layout:
    """The single-robot boxes, and each component's name and unit (in box order)."""

    observation: spaces.Box
    action: spaces.Box
    units: dict[str, dict[str, str]]


def _box(bounds: list[tuple[float, float]]) -> spaces.Box:
    from gymnasium import spaces  # imported by rpllearn.sim.gym, which says how to install it

    low = np.array([b[0] for b in bounds], dtype=np.float64)
    return spaces.Box(low, np.array([b[1] for b in bounds]), dtype=np.float64)


def layout(params: PioneerParams, task: EpisodeTask | None) -> Layout:
    """Observation (percepts, then the task's goal) and action, with their SI units."""
    obs = [(r, r) for r in observed_roles(params)]
    if task is not None:
        obs += list(task.goal_roles.items())
        if len({name for name, _ in obs}) < len(obs):
            raise SimError(f"a goal component is named like a percept: {[n for n, _ in obs]}")
    act = commanded_roles(params, task)
    if not act:
        raise SimError("the task gives none of the simulator's commands")
    units = {
        "observation": {name: _unit(role, params) for name, role in obs},
        "action": {role: _unit(role, params) for role in act},
    }
    declared = task.commands if task is not None else {}
    return Layout(
        _box([_bounds(role, params) for _, role in obs]),
        _box([_within(role, _bounds(role, params), declared.get(role)) for role in act]),
        units,
    )


def _within(
    role: str, limits: tuple[float, float], declared: tuple[float, float] | None
) -> tuple[float, float]:
    """A command's box: the robot's limits, narrowed to the range a task declares."""
    if declared is None:
        return limits
    low, high = max(limits[0], declared[0]), min(limits[1], declared[1])
    if low > high:
        raise SimError(
            f"the declared range {list(declared)} of {role} is outside the robot's {list(limits)}"
        )
    return low, high
