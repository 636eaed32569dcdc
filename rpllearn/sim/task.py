"""What a Gymnasium environment's episodes are about, as the simulator sees a task.

The simulator knows nothing of specs: :class:`EpisodeTask` is the protocol a task
implements (:mod:`rpllearn.gym` does, for a control task of a spec project), and
:class:`Starts` is what it draws for each reset.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.arrays import BoolArray, FloatArray
from rpllearn.sim.percept import Percept

__all__ = ["EpisodeTask", "Starts"]


@dataclass(frozen=True)
class Starts:
    """How ``k`` episodes start, SI.

    ``initial`` maps simulator roles (``x``, ``y``, ``theta``, ``v``, ``omega``, ``ball_x``,
    ...) to a scalar or an array of shape ``(k,)``; a robot quantity left out starts at 0, a
    ball left out lies at rest at a random place. ``goal`` has shape ``(k, g)``: the goal
    components of :attr:`EpisodeTask.goal_roles`, in order.
    """

    initial: Mapping[str, ArrayLike]
    goal: FloatArray


class EpisodeTask(Protocol):
    """What the environments' episodes are about: their starts, goals and endings.

    The simulator knows nothing of specs; :mod:`rpllearn.gym` implements this for a
    control task of a spec project.
    """

    @property
    def goal_roles(self) -> Mapping[str, str]:
        """Each goal component's name and the simulator role it is a value of, in order."""
        ...

    @property
    def outcome_names(self) -> tuple[str, ...]:
        """The names of the conditions that end an episode; code ``c`` is ``[c - 1]``."""
        ...

    @property
    def commands(self) -> Mapping[str, tuple[float, float] | None]:
        """The simulator's commands (roles) the task gives, each with the range (SI) it
        declares for it or None: the action holds these, in the catalog's order, within
        the robot's limits and that range."""
        ...

    def draw(self, rng: np.random.Generator, k: int, options: Mapping[str, Any]) -> Starts:
        """The starts of ``k`` episodes, from ``rng`` (and the reset ``options``)."""
        ...

    def judge(
        self, percept: Percept, action: FloatArray, goal: FloatArray, t: FloatArray
    ) -> tuple[BoolArray, NDArray[np.int8]]:
        """Per lane: whether the task succeeded, and the code of the condition that ends
        the episode (0 while none holds), given the percept, the action in force ``(n, a)``,
        the goal ``(n, g)`` and the time since the reset ``(n,)``."""
        ...
