"""Gymnasium adapters of the Pioneer I simulator.

:class:`PioneerEnv` is a single-robot ``gymnasium.Env``; :class:`PioneerVectorEnv` is a
``gymnasium.vector.VectorEnv`` over one :class:`~rpllearn.sim.pioneer.PioneerSim` whose
lanes are the sub-environments, with next-step autoreset (like Gymnasium's
``CartPoleVectorEnv``). Nothing is registered with Gymnasium at import.

Observation and action are the simulator's percepts and commands as
:data:`rpllearn.catalog.QUANTITIES` declares them, in its order and SI units
(:func:`observed_roles`, :func:`commanded_roles`): the perceived ``(x, y, theta, v,
omega)`` as ``float64``, followed, when the params have a ball, by the perceived
``(ball_x, ball_y, ball_vx, ball_vy, ball_distance, ball_bearing)``. The perceived values
are clipped into the observation box, which extends the field by
:data:`OBSERVATION_MARGIN` metres and allows twice the reachable speeds; the clip only
matters for a robot stepped long after leaving the field. Action: ``(translational m/s,
rotational rad/s)`` within ``±max_wheel_speed`` and ``±2 max_wheel_speed / wheel_base``
(in ``"acceleration"`` mode: m/s^2 within ``±max_trans_accel``, rad/s^2 within
``±max_rot_accel``), followed, with a ball, by the kick (m/s) within
``[0, max_kick_speed]``. With a ball, a reset puts it at rest at ``options["ball"] =
(x, y)`` or at a uniformly random position on the field (drawn after the robot's pose).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from rpllearn import catalog
from rpllearn.errors import SimError
from rpllearn.sim.pioneer import FAILURE_REASONS, PioneerParams, PioneerSim

__all__ = [
    "GOAL_RADIUS",
    "OBSERVATION_MARGIN",
    "PioneerEnv",
    "PioneerVectorEnv",
    "commanded_roles",
    "observed_roles",
]

#: A goal counts as reached closer than this (m).
GOAL_RADIUS = 0.1
#: How far beyond the field the observation box reaches (m).
OBSERVATION_MARGIN = 1.0


def observed_roles(params: PioneerParams) -> tuple[str, ...]:
    """The observation's quantities: every percept of the catalog, the ball's with a ball."""
    ball = params.ball is not None
    return tuple(
        q.role for q in catalog.QUANTITIES if not q.command and (q.entity != "ball" or ball)
    )


def commanded_roles(params: PioneerParams) -> tuple[str, ...]:
    """The action's quantities: every command of the catalog, the kick with a ball."""
    ball = params.ball is not None
    return tuple(q.role for q in catalog.QUANTITIES if q.command and (q.role != "kick" or ball))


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
        mode = getattr(params, catalog.COMMAND_MODES[role])
        if mode == "acceleration":
            a = params.max_trans_accel if q.dims[0] == "translational" else params.max_rot_accel
            return -a, a
        top = vmax if q.dims[0] == "translational" else wmax
        return -top, top
    if q.entity == "ball":  # pushed or kicked, never faster than the kick or the robot
        fast = 2.0 * max(vmax, params.ball.max_kick_speed if params.ball else 0.0)
        return -fast, fast
    top = vmax if q.dimension == "length/time" else wmax
    return -2.0 * top, 2.0 * top


def _spaces(params: PioneerParams) -> tuple[spaces.Box, spaces.Box]:
    """The single-robot observation and action boxes for ``params``."""
    obs = [_bounds(r, params) for r in observed_roles(params)]
    act = [_bounds(r, params) for r in commanded_roles(params)]
    return (
        spaces.Box(np.array([b[0] for b in obs]), np.array([b[1] for b in obs]), dtype=np.float64),
        spaces.Box(np.array([b[0] for b in act]), np.array([b[1] for b in act]), dtype=np.float64),
    )


def _ball_field(params: PioneerParams) -> tuple[list[float], list[float]]:
    """Low and high corner of the region where a ball fits on the field."""
    assert params.ball is not None
    r = params.ball.radius
    (x0, x1), (y0, y1) = params.field_x, params.field_y
    return [x0 + r, y0 + r], [x1 - r, y1 - r]


def _check_ball(params: PioneerParams, ball: Any) -> tuple[float, float] | None:
    if ball is None:
        return None
    if params.ball is None:
        raise SimError("options['ball'] given, but the params have no ball")
    bx, by = (float(b) for b in ball)
    return bx, by


def _check_goal(goal: tuple[float, float] | None) -> tuple[float, float] | None:
    if goal is None:
        return None
    gx, gy = (float(g) for g in goal)
    if not (math.isfinite(gx) and math.isfinite(gy)):
        raise SimError(f"goal must be finite, got {goal!r}")
    return gx, gy


def _check_max_steps(max_episode_steps: int) -> int:
    if isinstance(max_episode_steps, bool) or int(max_episode_steps) < 1:
        raise SimError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
    return int(max_episode_steps)


class PioneerEnv(gymnasium.Env[NDArray[Any], NDArray[Any]]):
    """One Pioneer I robot as a Gymnasium environment.

    Reward is ``0.0``, or the negative true distance to ``goal`` when one is given;
    ``terminated`` once the goal is closer than :data:`GOAL_RADIUS`; ``truncated`` after
    ``max_episode_steps`` steps, on leaving the field, or when the simulated robot fails
    (``info["failure"]`` then names the reason).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - Gymnasium convention

    def __init__(
        self,
        params: PioneerParams | None = None,
        goal: tuple[float, float] | None = None,
        max_episode_steps: int = 600,
    ) -> None:
        """Create the environment; call :meth:`reset` before :meth:`step`."""
        self.params = params if params is not None else PioneerParams()
        self.params.validate()
        self.goal = _check_goal(goal)
        self.max_episode_steps = _check_max_steps(max_episode_steps)
        self._obs_box, self._act_box = _spaces(self.params)
        self.observation_space = self._obs_box
        self.action_space = self._act_box
        self._sim: PioneerSim | None = None
        self._steps = 0
        self._all = np.ones(1, dtype=np.bool_)
        self._ball = self.params.ball is not None
        self._roles = observed_roles(self.params)

    @property
    def sim(self) -> PioneerSim:
        """The 1-lane simulator behind the environment (after the first reset)."""
        if self._sim is None:
            raise SimError("call reset() before using the environment")
        return self._sim

    def _observation(self) -> NDArray[np.float64]:
        p = self.sim.observe()
        obs = np.array([getattr(p, role)[0] for role in self._roles], dtype=np.float64)
        np.clip(obs, self._obs_box.low, self._obs_box.high, out=obs)
        return obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """Start an episode at ``options["pose"] = (x, y, theta)`` or a random field pose.

        With a ball, it lies at rest at ``options["ball"] = (x, y)`` or a random position.
        """
        super().reset(seed=seed)
        rng = self.np_random
        if self._sim is None or self._sim.rng is not rng:
            self._sim = PioneerSim(1, self.params, rng)
        ball = _check_ball(self.params, (options or {}).get("ball"))
        pose = (options or {}).get("pose")
        if pose is None:
            (x0, x1), (y0, y1) = self.params.field_x, self.params.field_y
            pose = (
                rng.uniform(x0, x1),
                rng.uniform(y0, y1),
                rng.uniform(-math.pi, math.pi),
            )
        x, y, theta = pose
        if not self._ball:
            self._sim.reset(self._all, x, y, theta)
        else:
            if ball is None:
                low, high = _ball_field(self.params)
                ball = (rng.uniform(low[0], high[0]), rng.uniform(low[1], high[1]))
            self._sim.reset(
                self._all, x, y, theta, ball_x=ball[0], ball_y=ball[1], ball_vx=0.0, ball_vy=0.0
            )
        self._steps = 0
        return self._observation(), {}

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """Apply ``action = (translational, rotational[, kick])`` for one control cycle."""
        sim = self.sim
        if self._ball:
            a = np.asarray(action, dtype=np.float64).reshape(3)
            sim.step(a[0:1], a[1:2], a[2:3])
        else:
            a = np.asarray(action, dtype=np.float64).reshape(2)
            sim.step(a[0:1], a[1:2])
        self._steps += 1
        reward = 0.0
        terminated = False
        if self.goal is not None:
            dist = math.hypot(float(sim.x[0]) - self.goal[0], float(sim.y[0]) - self.goal[1])
            reward = -dist
            terminated = dist < GOAL_RADIUS
        info: dict[str, Any] = {}
        failed = bool(sim.failed[0])
        if failed:
            info["failure"] = FAILURE_REASONS[int(sim.failure[0])]
        truncated = self._steps >= self.max_episode_steps or bool(sim.outside_field()[0]) or failed
        return self._observation(), reward, terminated, truncated, info


class PioneerVectorEnv(VectorEnv[NDArray[np.float64], NDArray[np.float64], NDArray[Any]]):
    """``num_envs`` Pioneer I robots in one vectorized :class:`PioneerSim`.

    Same rewards, terminations and truncations per lane as :class:`PioneerEnv`. Autoreset
    is :attr:`AutoresetMode.NEXT_STEP`: the step after a lane terminates or truncates resets
    that lane to a random field pose (its action is ignored) and reports reward 0 and no
    termination or truncation for it.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium convention
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        params: PioneerParams | None = None,
        goal: tuple[float, float] | None = None,
        max_episode_steps: int = 600,
    ) -> None:
        """Create the vector environment; call :meth:`reset` before :meth:`step`."""
        if isinstance(num_envs, bool) or int(num_envs) < 1:
            raise SimError(f"num_envs must be >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.params = params if params is not None else PioneerParams()
        self.params.validate()
        self.goal = _check_goal(goal)
        self.max_episode_steps = _check_max_steps(max_episode_steps)
        self._obs_box, self._act_box = _spaces(self.params)
        self.single_observation_space = self._obs_box
        self.single_action_space = self._act_box
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._sim: PioneerSim | None = None
        self._steps = np.zeros(self.num_envs, dtype=np.int64)  # (n,)
        self._prev_done = np.zeros(self.num_envs, dtype=np.bool_)  # (n,)
        self._ball = self.params.ball is not None
        self._roles = observed_roles(self.params)
        self._n_act = len(commanded_roles(self.params))

    @property
    def sim(self) -> PioneerSim:
        """The simulator whose lanes are the sub-environments (after the first reset)."""
        if self._sim is None:
            raise SimError("call reset() before using the environment")
        return self._sim

    def _random_poses(
        self, mask: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Uniform field poses for every lane (shape ``(n,)``; only masked ones drawn)."""
        k = int(mask.sum())
        (x0, x1), (y0, y1) = self.params.field_x, self.params.field_y
        rng = self.np_random
        draws = rng.uniform(
            low=[[x0], [y0], [-math.pi]], high=[[x1], [y1], [math.pi]], size=(3, k)
        )  # (3, k)
        full = np.zeros((3, self.num_envs), dtype=np.float64)
        full[:, mask] = draws
        return full[0], full[1], full[2]

    def _reset_lanes(
        self,
        mask: NDArray[np.bool_],
        pose: Any,
        ball: Any = None,
    ) -> None:
        """Reset the masked lanes to ``pose``; with a ball, it lies at rest at ``ball`` (or
        at uniform random field positions, drawn after the poses)."""
        sim = self.sim
        x, y, theta = pose
        if not self._ball:
            sim.reset(mask, x, y, theta)
            return
        if ball is None:
            low, high = _ball_field(self.params)
            k = int(mask.sum())
            draws = self.np_random.uniform(
                low=np.array(low)[:, None], high=np.array(high)[:, None], size=(2, k)
            )  # (2, k)
            full = np.zeros((2, self.num_envs), dtype=np.float64)
            full[:, mask] = draws
            ball = (full[0], full[1])
        bx, by = ball
        sim.reset(mask, x, y, theta, ball_x=bx, ball_y=by, ball_vx=0.0, ball_vy=0.0)

    def _observation(self) -> NDArray[np.float64]:
        p = self.sim.observe()
        obs = np.stack([getattr(p, role) for role in self._roles], axis=1)  # (n, 5) or (n, 11)
        np.clip(obs, self._obs_box.low, self._obs_box.high, out=obs)
        return obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """Reset all lanes, to ``options["pose"] = (x, y, theta)`` (scalars or ``(n,)``).

        With a ball, it lies at rest at ``options["ball"] = (x, y)`` (scalars or ``(n,)``)
        or at random positions.
        """
        super().reset(seed=seed)
        rng = self.np_random
        if self._sim is None or self._sim.rng is not rng:
            self._sim = PioneerSim(self.num_envs, self.params, rng)
        ball = (options or {}).get("ball")
        if ball is not None and not self._ball:
            raise SimError("options['ball'] given, but the params have no ball")
        all_lanes = np.ones(self.num_envs, dtype=np.bool_)
        pose = (options or {}).get("pose")
        if pose is None:
            pose = self._random_poses(all_lanes)
        self._reset_lanes(all_lanes, pose, ball)
        self._steps[:] = 0
        self._prev_done[:] = False
        return self._observation(), {}

    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Apply ``actions`` of shape ``(n, 2)`` (with a ball ``(n, 3)``) for one cycle."""
        sim = self.sim
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, self._n_act)
        if self._ball:
            sim.step(a[:, 0], a[:, 1], a[:, 2])
        else:
            sim.step(a[:, 0], a[:, 1])
        self._steps += 1

        # Next-step autoreset: the lanes that finished last step start over now.
        done_before = self._prev_done
        if done_before.any():
            self._reset_lanes(done_before, self._random_poses(done_before))
            self._steps[done_before] = 0

        if self.goal is not None:
            dist = np.hypot(sim.x - self.goal[0], sim.y - self.goal[1])  # (n,)
            rewards = -dist
            terminated = dist < GOAL_RADIUS
        else:
            rewards = np.zeros(self.num_envs, dtype=np.float64)
            terminated = np.zeros(self.num_envs, dtype=np.bool_)
        truncated = (self._steps >= self.max_episode_steps) | sim.outside_field() | sim.failed
        rewards[done_before] = 0.0
        terminated[done_before] = False
        truncated[done_before] = False
        info: dict[str, Any] = {}
        if sim.failed.any():
            info["failure"] = np.array([FAILURE_REASONS[int(c)] for c in sim.failure], dtype=object)
            info["_failure"] = sim.failed.copy()
        self._prev_done = terminated | truncated
        return self._observation(), rewards, terminated, truncated, info
