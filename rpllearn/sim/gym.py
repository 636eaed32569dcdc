"""Gymnasium adapters of the Pioneer I simulator.

:class:`PioneerEnv` is a single-robot ``gymnasium.Env``; :class:`PioneerVectorEnv` is a
``gymnasium.vector.VectorEnv`` over one :class:`~rpllearn.sim.pioneer.PioneerSim` whose
lanes are the sub-environments, with next-step autoreset (like Gymnasium's
``CartPoleVectorEnv``). Importing this module registers nothing with Gymnasium:
:mod:`rpllearn.gym` registers both, and builds them from a spec project's control task.

**Units.** Every observation and action is SI (m, rad, s): the simulator's own units, not
a spec's declared ones. ``env.metadata["units"]`` holds, for ``"observation"`` and
``"action"``, each component's name and unit in the order of the box, e.g.
``{"x": "m", "y": "m", "theta": "rad", "v": "m/s", "omega": "rad/s"}``.

Observation and action are the simulator's percepts and commands as
:data:`rpllearn.catalog.QUANTITIES` declares them, in its order (:func:`observed_roles`,
:func:`commanded_roles`): the perceived ``(x, y, theta, v, omega)`` as ``float64``,
followed, when the params have a ball, by the perceived ``(ball_x, ball_y, ball_vx,
ball_vy, ball_distance, ball_bearing)``, and, with a ``task`` (:class:`EpisodeTask`), by
the episode's goal (its components in the task's order, in the box of the quantity each
one is a value of). The values are clipped into the observation box, which extends the
field by :data:`OBSERVATION_MARGIN` metres and allows twice the reachable speeds; the clip
only matters for a robot stepped long after leaving the field. Action: ``(translational
m/s, rotational rad/s)`` within ``±max_wheel_speed`` and ``±2 max_wheel_speed /
wheel_base`` (in ``"acceleration"`` mode: m/s**2 within ``±max_trans_accel``, rad/s**2
within ``±max_rot_accel``), followed, with a ball, by the kick (m/s) within ``[0,
max_kick_speed]``. With a task, the action holds the commands it gives
(:attr:`EpisodeTask.commands`, in the same order; one it does not give is 0), each box
narrowed to the range the task declares, and an action is clipped into those ranges.

**Episodes.** Without a task, a reset puts the robot at ``options["pose"] = (x, y,
theta)`` or a uniformly random field pose, and a ball at rest at ``options["ball"] = (x,
y)`` or a uniformly random position on the field (drawn after the robot's pose); the reward
is ``0.0``, or the negative true distance to a fixed ``goal``, reached (``terminated``)
closer than ``goal_radius``. With a task, the task draws each episode's start and goal and
judges, every step, whether one of its conditions ends the episode (reward ``1.0`` on the
step it succeeds, else ``0.0``; ``info["outcome"]`` names the condition, ``info["is_success"]``
says whether it was a success). Either way ``truncated`` comes after ``max_episode_steps``
steps, on leaving the field, or when the simulated robot fails (``info["failure"]`` names
the reason); ``info["truncation"]`` says which (:data:`TRUNCATIONS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Final, TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn import catalog
from rpllearn.arrays import BoolArray, FloatArray
from rpllearn.errors import SimError
from rpllearn.sim.params import FAILURE_REASONS, PioneerParams
from rpllearn.sim.percept import Percept
from rpllearn.sim.pioneer import PioneerSim
from rpllearn.sim.spaces import (
    OBSERVATION_MARGIN,
    SI_UNITS,
    Layout,
    commanded_roles,
    layout,
    observed_roles,
)
from rpllearn.sim.task import EpisodeTask, Starts

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ModuleNotFoundError as exc:  # the core install has no gymnasium
    raise ModuleNotFoundError(
        "the Gymnasium environments need gymnasium: pip install 'rpllearn[gym]'", name=exc.name
    ) from exc

__all__ = [
    "GOAL_RADIUS",
    "OBSERVATION_MARGIN",
    "SI_UNITS",
    "TRUNCATIONS",
    "EnvOptions",
    "EpisodeTask",
    "PioneerEnv",
    "PioneerVectorEnv",
    "Starts",
    "commanded_roles",
    "observed_roles",
]

#: Without a task, a fixed goal counts as reached closer than this by default (m).
GOAL_RADIUS = 0.1


def _ball_field(params: PioneerParams) -> tuple[list[float], list[float]]:
    """Low and high corner of the region where a ball fits on the field."""
    assert params.ball is not None
    r = params.ball.radius
    (x0, x1), (y0, y1) = params.field_x, params.field_y
    return [x0 + r, y0 + r], [x1 - r, y1 - r]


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


def _check_task(
    task: EpisodeTask | None, goal: tuple[float, float] | None, goal_radius: float
) -> float:
    """A task brings its own goals; a fixed goal's radius must be positive."""
    if task is not None and goal is not None:
        raise SimError("give a task or a fixed goal, not both")
    radius = float(goal_radius)
    if not (math.isfinite(radius) and radius > 0.0):
        raise SimError(f"goal_radius must be a positive number of metres, got {goal_radius!r}")
    return radius


def _random_starts(
    params: PioneerParams, rng: np.random.Generator, k: int, options: Mapping[str, Any]
) -> Starts:
    """Without a task: ``options["pose"]`` and ``["ball"]``, else uniform field poses."""
    ball = options.get("ball")
    if ball is not None and params.ball is None:
        raise SimError("options['ball'] given, but the params have no ball")
    pose = options.get("pose")
    if pose is None:
        (x0, x1), (y0, y1) = params.field_x, params.field_y
        pose = rng.uniform(low=[[x0], [y0], [-math.pi]], high=[[x1], [y1], [math.pi]], size=(3, k))
    initial: dict[str, ArrayLike] = dict(zip(("x", "y", "theta"), pose, strict=True))
    if ball is not None:
        initial["ball_x"], initial["ball_y"] = ball
    return Starts(initial, np.zeros((k, 0)))


def _lane_values(mask: BoolArray, value: ArrayLike) -> FloatArray:
    """A scalar or ``(k,)`` value for the ``k`` masked lanes spread over all lanes."""
    full = np.zeros(mask.shape[0], dtype=np.float64)
    full[mask] = np.broadcast_to(np.asarray(value, dtype=np.float64), (int(mask.sum()),))
    return full


def _place(
    sim: PioneerSim, rng: np.random.Generator, mask: BoolArray, initial: Mapping[str, ArrayLike]
) -> None:
    """Reset the masked lanes to ``initial`` (see :class:`Starts`); a ball without a given
    position lies at rest at a uniformly random place on the field (drawn last)."""
    unknown = set(initial) - {q.role for q in catalog.QUANTITIES if q.settable}
    if unknown:
        raise SimError(f"cannot start an episode with {sorted(unknown)} set")
    values = {role: _lane_values(mask, v) for role, v in initial.items()}
    zero = np.zeros(mask.shape[0])

    def get(role: str) -> FloatArray:
        return values.get(role, zero)

    if sim.params.ball is None:
        if any(r.startswith("ball_") for r in values):
            raise SimError("a ball's start given, but the params have no ball")
        sim.reset(mask, get("x"), get("y"), get("theta"), v=get("v"), omega=get("omega"))
        return
    if "ball_x" not in values or "ball_y" not in values:
        low, high = _ball_field(sim.params)
        k = int(mask.sum())
        draws = rng.uniform(low=np.array(low)[:, None], high=np.array(high)[:, None], size=(2, k))
        values["ball_x"], values["ball_y"] = (_lane_values(mask, d) for d in draws)
    sim.reset(
        mask, get("x"), get("y"), get("theta"), v=get("v"), omega=get("omega"),
        ball_x=get("ball_x"), ball_y=get("ball_y"), ball_vx=get("ball_vx"), ball_vy=get("ball_vy"),
    )  # fmt: skip


def _observe(
    percept: Percept, roles: tuple[str, ...], goal: FloatArray, box: spaces.Box
) -> FloatArray:
    """The observations ``(n, d)``: the percepts by role, then the goal, clipped to the box."""
    perceived = np.stack([np.asarray(getattr(percept, role)) for role in roles], axis=1)
    obs = np.concatenate([perceived, goal], axis=1)
    np.clip(obs, box.low, box.high, out=obs)
    return obs


#: Why an episode was truncated (``info["truncation"]``), first cause first.
TRUNCATIONS: Final = ("failure", "outside_field", "time_limit")


def _truncation(sim: PioneerSim, steps: NDArray[np.int64], max_steps: int) -> NDArray[np.str_]:
    """Per lane, why its episode is truncated now (:data:`TRUNCATIONS`), or ``""``."""
    why = np.full(sim.n_lanes, "", dtype="<U13")
    why[steps >= max_steps] = "time_limit"
    why[sim.outside_field()] = "outside_field"
    why[sim.failed] = "failure"
    return why


def _goal_distance(sim: PioneerSim, goal: tuple[float, float]) -> FloatArray:
    """The true distance of every lane to a fixed goal (m)."""
    out: FloatArray = np.hypot(sim.x - goal[0], sim.y - goal[1])
    return out


class EnvOptions(TypedDict, total=False):
    """The keywords both environments take after the robot's parameters, each optional:
    ``goal`` (m, default none), ``max_episode_steps`` (default 600), ``goal_radius`` (m,
    default :data:`GOAL_RADIUS`; only with a goal) and ``task`` (default none)."""

    goal: tuple[float, float] | None
    max_episode_steps: int
    goal_radius: float
    task: EpisodeTask | None


class _Configured:
    """What both environments are made of: the robot's parameters, a fixed goal or a task, the
    episode length, the layout of the spaces, and the simulator once it is reset."""

    metadata: dict[str, Any]

    def _configure(self, lanes: int, params: PioneerParams | None, options: EnvOptions) -> Layout:
        """Check and keep the arguments of ``__init__``; the single-robot layout of spaces."""
        self.params = params if params is not None else PioneerParams()
        self.params.validate()
        goal, task = options.get("goal"), options.get("task")
        self.goal = _check_goal(goal)
        self.goal_radius = _check_task(task, goal, options.get("goal_radius", GOAL_RADIUS))
        self.task = task
        self.max_episode_steps = _check_max_steps(options.get("max_episode_steps", 600))
        boxes = layout(self.params, task)
        self.metadata = {**type(self).metadata, "units": boxes.units}
        self._obs_box = boxes.observation
        self._sim: PioneerSim | None = None
        self._roles = observed_roles(self.params)
        self._act_roles = commanded_roles(self.params, task)
        # Actions are clipped into the ranges the task declares (the routines' commands
        # are); beyond the robot's limits the simulator saturates them itself.
        declared = [task.commands.get(r) if task else None for r in self._act_roles]
        self._act_clip = (
            None
            if all(d is None for d in declared)
            else (
                np.array([-math.inf if d is None else d[0] for d in declared]),
                np.array([math.inf if d is None else d[1] for d in declared]),
            )
        )
        column = {role: j for j, role in enumerate(self._act_roles)}
        self._act_columns = (column.get("cmd_v"), column.get("cmd_omega"), column.get("kick"))
        self._goal = np.zeros((lanes, len(task.goal_roles) if task else 0))  # (lanes, g)
        return boxes

    def _command(self, sim: PioneerSim, action: ArrayLike, lanes: int) -> FloatArray:
        """Step `sim` with `action` of shape ``(lanes, a)`` clipped into the task's declared
        ranges (a command the action does not hold is 0); the clipped action."""
        a = np.asarray(action, dtype=np.float64).reshape(lanes, len(self._act_roles))
        if self._act_clip is not None:
            a = np.clip(a, *self._act_clip)
        v, w, kick = (None if j is None else a[:, j] for j in self._act_columns)
        if v is None or w is None:  # a command the task does not give is 0
            zero = np.zeros(lanes)
            v, w = zero if v is None else v, zero if w is None else w
        sim.step(v, w, kick)
        return a

    @property
    def sim(self) -> PioneerSim:
        """The simulator behind the environment, one lane per robot (after the first reset)."""
        if self._sim is None:
            raise SimError("call reset() before using the environment")
        return self._sim


class PioneerEnv(_Configured, gymnasium.Env[NDArray[Any], NDArray[Any]]):
    """One Pioneer I robot as a Gymnasium environment; spaces SI (see the module doc).

    Without a task, the reward is ``0.0``, or the negative true distance (m) to ``goal``
    when one is given, ``terminated`` once it is closer than ``goal_radius`` (m). With a
    ``task``, its conditions end the episode (reward ``1.0`` on success; ``info["outcome"]``
    and ``info["is_success"]``). ``truncated`` after ``max_episode_steps`` steps, on leaving
    the field, or when the simulated robot fails (``info["failure"]`` names the reason).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - Gymnasium convention

    def __init__(self, params: PioneerParams | None = None, **options: Unpack[EnvOptions]) -> None:
        """Create the environment (the keywords: :class:`EnvOptions`); call :meth:`reset`
        before :meth:`step`."""
        boxes = self._configure(1, params, options)
        self.observation_space = boxes.observation
        self.action_space = boxes.action
        self._steps = 0
        self._all = np.ones(1, dtype=np.bool_)

    def _observation(self, percept: Percept) -> FloatArray:
        obs: FloatArray = _observe(percept, self._roles, self._goal, self._obs_box)[0]
        return obs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Start an episode: the task's next start and goal, or, without a task, at
        ``options["pose"] = (x, y, theta)`` or a random field pose (with a ball, at rest at
        ``options["ball"] = (x, y)`` or a random position)."""
        super().reset(seed=seed)
        rng = self.np_random
        if self._sim is None or self._sim.rng is not rng:
            self._sim = PioneerSim(1, self.params, rng)
        opts = options or {}
        if self.task is None:
            starts = _random_starts(self.params, rng, 1, opts)
        else:
            starts = self.task.draw(rng, 1, opts)
        _place(self._sim, rng, self._all, starts.initial)
        self._goal = np.asarray(starts.goal, dtype=np.float64).reshape(self._goal.shape)
        self._steps = 0
        return self._observation(self._sim.observe()), {}

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` (its components: ``metadata["units"]["action"]``; clipped into
        the ranges a task declares) for one control cycle."""
        sim = self.sim
        a = self._command(sim, action, 1)
        self._steps += 1
        percept = sim.observe()
        reward, terminated = 0.0, False
        info: dict[str, Any] = {}
        failed = bool(sim.failed[0])
        if self.task is not None:
            ok, code = self.task.judge(percept, a, self._goal, sim.t)
            success = bool(ok[0]) and not failed
            terminated = bool(code[0]) and not failed
            reward = 1.0 if success else 0.0
            info["is_success"] = success
            if terminated:
                info["outcome"] = self.task.outcome_names[int(code[0]) - 1]
        elif self.goal is not None:
            dist = float(_goal_distance(sim, self.goal)[0])
            reward, terminated = -dist, dist < self.goal_radius
        if failed:
            info["failure"] = FAILURE_REASONS[int(sim.failure[0])]
        why = str(_truncation(sim, np.array([self._steps]), self.max_episode_steps)[0])
        if why:
            info["truncation"] = why
        return self._observation(percept), reward, terminated, bool(why), info


class PioneerVectorEnv(
    _Configured, VectorEnv[NDArray[np.float64], NDArray[np.float64], NDArray[Any]]
):
    """``num_envs`` Pioneer I robots in one vectorized :class:`PioneerSim`; spaces SI.

    Same rewards, terminations and truncations per lane as :class:`PioneerEnv` (its info
    keys as arrays with their ``_key`` masks). Autoreset is :attr:`AutoresetMode.NEXT_STEP`:
    the step after a lane terminates or truncates resets that lane (its action is ignored)
    to the task's next start, or without a task to a random field pose, and reports reward
    0 and no termination or truncation for it.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium convention
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        params: PioneerParams | None = None,
        **options: Unpack[EnvOptions],
    ) -> None:
        """Create the vector environment (the keywords: :class:`EnvOptions`); call
        :meth:`reset` before :meth:`step`."""
        if isinstance(num_envs, bool) or int(num_envs) < 1:
            raise SimError(f"num_envs must be >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        boxes = self._configure(self.num_envs, params, options)
        self.single_observation_space = boxes.observation
        self.single_action_space = boxes.action
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)  # (n,)
        self._prev_done = np.zeros(self.num_envs, dtype=np.bool_)  # (n,)

    def _start(self, mask: BoolArray, options: Mapping[str, Any]) -> None:
        """Start new episodes on the masked lanes: their starts and goals."""
        k = int(mask.sum())
        rng = self.np_random
        if self.task is None:
            starts = _random_starts(self.params, rng, k, options)
        else:
            starts = self.task.draw(rng, k, options)
        _place(self.sim, rng, mask, starts.initial)
        self._goal[mask] = np.asarray(starts.goal, dtype=np.float64).reshape(k, -1)
        self._steps[mask] = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Reset all lanes: to the task's next starts, or without a task to ``options["pose"]
        = (x, y, theta)`` (scalars or ``(n,)``) or random field poses, with a ball at rest
        at ``options["ball"] = (x, y)`` (scalars or ``(n,)``) or at random positions."""
        super().reset(seed=seed)
        rng = self.np_random
        if self._sim is None or self._sim.rng is not rng:
            self._sim = PioneerSim(self.num_envs, self.params, rng)
        self._start(np.ones(self.num_envs, dtype=np.bool_), options or {})
        self._prev_done[:] = False
        return _observe(self._sim.observe(), self._roles, self._goal, self._obs_box), {}

    def _judge(
        self, percept: Percept, actions: FloatArray, info: dict[str, Any]
    ) -> tuple[FloatArray, BoolArray]:
        """Every lane's reward and termination (the task's, or the fixed goal's)."""
        sim, n = self.sim, self.num_envs
        if self.task is not None:
            ok, code = self.task.judge(percept, actions, self._goal, sim.t)
            success = ok & ~sim.failed
            terminated: BoolArray = (code != 0) & ~sim.failed
            names = np.array(("", *self.task.outcome_names), dtype=object)
            info["outcome"], info["_outcome"] = names[code], terminated.copy()
            info["is_success"], info["_is_success"] = success, np.ones(n, dtype=np.bool_)
            return success.astype(np.float64), terminated
        if self.goal is not None:
            dist = _goal_distance(sim, self.goal)  # (n,)
            return -dist, dist < self.goal_radius
        return np.zeros(n, dtype=np.float64), np.zeros(n, dtype=np.bool_)

    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[FloatArray, FloatArray, BoolArray, BoolArray, dict[str, Any]]:
        """Apply ``actions`` of shape ``(n, a)`` (each row as :meth:`PioneerEnv.step`
        applies an action) for one cycle."""
        sim = self.sim
        a = self._command(sim, actions, self.num_envs)
        self._steps += 1

        # Next-step autoreset: the lanes that finished last step start over now.
        done_before = self._prev_done
        if done_before.any():
            self._start(done_before, {})

        percept = sim.observe()
        info: dict[str, Any] = {}
        rewards, terminated = self._judge(percept, a, info)
        why = _truncation(sim, self._steps, self.max_episode_steps)
        why[done_before] = ""
        truncated = why != ""
        if truncated.any():
            info["truncation"], info["_truncation"] = why.astype(object), truncated.copy()
        rewards[done_before] = 0.0
        terminated[done_before] = False
        for key in ("outcome", "is_success"):
            if key in info:
                info[f"_{key}"] &= ~done_before
        if sim.failed.any():
            info["failure"] = np.array([FAILURE_REASONS[int(c)] for c in sim.failure], dtype=object)
            info["_failure"] = sim.failed.copy()
        self._prev_done = terminated | truncated
        return (
            _observe(percept, self._roles, self._goal, self._obs_box),
            rewards,
            terminated,
            truncated,
            info,
        )
