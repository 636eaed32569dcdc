"""Gymnasium environments of a spec project's control tasks, registered with Gymnasium.

``gymnasium.make("rpllearn/ControlTask-v0", specs="specs/agilo",
task="navigate_with_orientation")`` compiles the spec project and returns a
:class:`~rpllearn.sim.gym.PioneerEnv` whose robot, episodes and endings are the spec's:

- the simulator parameters come from the project's ``Robot`` and ``World`` documents
  (:func:`rpllearn.runtime.binding.pioneer_params`);
- every reset draws a start (initial state) and a goal from the control task's declared
  ``evaluation`` (its ``draw``, ``initial``, ``goal`` and ``require``), with the sampler
  of ``rpllearn evaluate`` (:func:`rpllearn.evaluate.draw_test_tasks`) seeded from the
  environment's generator; ``options={"test_task": i}`` starts instead from the ``i``-th of
  the evaluation's own test tasks (its declared count and seed), the tasks ``rpllearn
  evaluate`` scores routines on;
- an episode ends (``terminated``) when one of the task's generated success or failure
  conditions holds, evaluated on the perceived state and the action in force exactly as
  ``rpllearn evaluate`` does; the tolerances are therefore whatever the spec's conditions
  say (``hypot(x - x_goal, y - y_goal) < 0.2 m and abs(angle_diff(theta, theta_goal)) < 5
  deg`` for agilo's ``navigate_with_orientation``), any expression included, rather than a
  fixed radius. The reward is ``1.0`` on the step the task succeeds, else ``0.0``;
  ``info["outcome"]`` names the condition that ended the episode and ``info["is_success"]``
  says whether it was a success condition;
- episodes are truncated after the evaluation's ``time_limit`` (``time_limit=`` seconds
  overrides it), on leaving the field, or when the simulated robot fails.

Observation: the perceived robot (and ball) quantities, then the goal's components in the
task's order; action: the translational and rotational commands (and a kick); every value
SI (m, rad, s), not in the spec's declared units: a goal written in ``deg`` is observed in
``rad``. ``env.metadata["units"]`` maps each component to its unit, in box order, and
``env.metadata["variables"]`` to the spec's name of it (its state variable or goal
parameter; None for a quantity the spec declares no variable of): the components are
named as the simulator names them (``x``, ``theta``, ``v``, ``cmd_v``, ...).
``gymnasium.make_vec("rpllearn/ControlTask-v0", num_envs=64, specs=...)`` gives a
:class:`~rpllearn.sim.gym.PioneerVectorEnv` over one vectorized simulator instead.
``rpllearn/Pioneer-v0`` is the bare simulator (no spec; ``params``, ``goal`` and
``goal_radius`` as :class:`~rpllearn.sim.gym.PioneerEnv` takes them).

**Registration.** Importing this module registers both ids. Gymnasium 1.0 removed the
plugin discovery of earlier versions (the ``gymnasium.envs`` entry-point group that Gym
0.23 to Gymnasium 0.29 loaded at import), and the Gymnasium this project requires
(``>= 1.0``) reads no entry points of installed packages; an entry point in
``pyproject.toml`` would never be loaded. Gymnasium's own ways for a third-party package
remain, and both work after ``pip install -e .``: ``gymnasium.make`` imports the module
named before a colon, ``gymnasium.make("rpllearn.gym:rpllearn/ControlTask-v0", ...)``, or
``import rpllearn.gym`` (``gymnasium.register_envs(rpllearn.gym)`` marks the import as used).
The environments' own entry points are the factories :func:`make_env` and
:func:`make_vector_env`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from rpllearn.arrays import BoolArray, FloatArray
from rpllearn.compiler.ir import ControlTaskIR, EvaluationIR
from rpllearn.compiler.pipeline import Compiled, compile_project
from rpllearn.errors import SimError, TrainError
from rpllearn.evaluate.run import draw_test_tasks, evaluable_tasks
from rpllearn.planlib import TaskSpec
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.sim import Percept, PioneerParams
from rpllearn.sim.gym import PioneerEnv, PioneerVectorEnv, Starts, commanded_roles
from rpllearn.spec.sampling import TaskDraw

__all__ = [
    "CONTROL_TASK_ID",
    "PIONEER_ID",
    "SpecTask",
    "make_env",
    "make_vector_env",
    "spec_task",
]

#: A spec project: its directory (or files), or the project compiled already.
Specs = str | os.PathLike[str] | Sequence[str | os.PathLike[str]] | Compiled

#: The id of a spec project's control task as an environment.
CONTROL_TASK_ID = "rpllearn/ControlTask-v0"
#: The id of the bare simulator.
PIONEER_ID = "rpllearn/Pioneer-v0"


class SpecTask:
    """A control task of a compiled project as the episodes of the environments.

    Implements :class:`rpllearn.sim.gym.EpisodeTask` with the task's declared evaluation
    (starts and goals) and its generated success and failure conditions (endings).
    """

    def __init__(self, compiled: Compiled, task: str, params: PioneerParams) -> None:
        """Bind the task of ``compiled`` to the simulator of ``params``."""
        ir = compiled.ir
        self.compiled = compiled
        self.task: ControlTaskIR = ir.task(task)
        self.evaluation: EvaluationIR = _evaluation(self.task)
        self.spec: TaskSpec = compiled.tasks().TASKS[task]
        self.binding = Binding(ir, compiled.state())
        roles = {**self.binding.observed, **self.binding.commanded}
        self._goal_roles = {g.name: roles[g.binds] for g in self.task.goal}
        self._outcomes = tuple(name for name, _ in (*self.spec.success, *self.spec.failure))
        bounds = {v.name: v.bounds_si for v in ir.variables}
        self._declared = {role: bounds[var] for var, role in self.binding.commanded.items()}
        columns = {role: j for j, role in enumerate(commanded_roles(params, self))}
        self._commands = {var: columns[role] for var, role in self.binding.commanded.items()}
        self._test_tasks: TaskDraw | None = None

    @property
    def goal_roles(self) -> Mapping[str, str]:
        """Each goal component (the task's ``goal:``, in order) and the role it binds."""
        return self._goal_roles

    @property
    def outcome_names(self) -> tuple[str, ...]:
        """The success conditions' names, then the failure conditions'."""
        return self._outcomes

    @property
    def commands(self) -> Mapping[str, tuple[float, float] | None]:
        """The commands of the spec's control vector (roles), with their declared bounds."""
        return self._declared

    def variables(self, units: Mapping[str, Mapping[str, str]]) -> dict[str, dict[str, str | None]]:
        """For ``metadata["units"]``'s components (the simulator's names, and the goal's),
        the spec's name of each: its state variable, its goal parameter, or None for a
        quantity the spec declares no variable of."""
        spec = {
            role: var
            for var, role in (*self.binding.observed.items(), *self.binding.commanded.items())
        }
        spec.update({name: name for name in self._goal_roles})
        return {part: {name: spec.get(name) for name in names} for part, names in units.items()}

    def test_tasks(self) -> TaskDraw:
        """The evaluation's own test tasks (declared count and seed), drawn once."""
        if self._test_tasks is None:
            self._test_tasks = draw_test_tasks(self.compiled.ir, self.task)
        return self._test_tasks

    def draw(self, rng: np.random.Generator, k: int, options: Mapping[str, Any]) -> Starts:
        """``k`` starts: new draws from the evaluation's distributions (seeded from
        ``rng``), or the test tasks ``options["test_task"]`` (an index, or ``k`` of them)."""
        unknown = set(options) - {"test_task"}
        if unknown:
            raise SimError(
                f"unknown reset options {sorted(unknown)} for control task '{self.task.name}'"
                " (its starts and goals come from its evaluation; 'test_task' picks one)"
            )
        if "test_task" in options:
            drawn = self.test_tasks()
            index = _indices(options["test_task"], k, drawn.n)
        else:
            seed = int(rng.integers(np.iinfo(np.int64).max))
            drawn, index = draw_test_tasks(self.compiled.ir, self.task, k, seed), np.arange(k)
        initial = {self.binding.observed[v]: a[index] for v, a in drawn.initial.items()}
        goal = np.stack([drawn.goal[name][index] for name in self._goal_roles], axis=1)
        return Starts(initial, goal.reshape(k, len(self._goal_roles)))

    def judge(
        self, percept: Percept, action: FloatArray, goal: FloatArray, t: FloatArray
    ) -> tuple[BoolArray, NDArray[np.int8]]:
        """The task's conditions on the perceived state with the action in force: success
        first, then the first failure that holds (as ``rpllearn evaluate`` judges)."""
        commands = {var: action[:, j] for var, j in self._commands.items()}
        s = self.binding.state(percept, commands)
        g = self.spec.goal_type(**{name: goal[:, j] for j, name in enumerate(self._goal_roles)})
        t_start = np.zeros_like(t)  # an episode starts at its reset, t = 0
        code = np.zeros(t.shape[0], dtype=np.int8)
        for c, (_, fn) in enumerate((*self.spec.success, *self.spec.failure), start=1):
            code[np.asarray(fn(s, g, t, t_start), dtype=np.bool_) & (code == 0)] = c
        ok: BoolArray = (code >= 1) & (code <= len(self.spec.success))
        return ok, code


def _evaluation(task: ControlTaskIR) -> EvaluationIR:
    if task.evaluation is None:
        raise TrainError(
            f"control task '{task.name}' declares no evaluation, where an environment's "
            "starts, goals and time limit come from: add 'evaluation:' to it"
        )
    return task.evaluation


def _indices(value: Any, k: int, n: int) -> NDArray[np.intp]:
    """``options["test_task"]`` as ``k`` indices into ``n`` test tasks."""
    try:
        index = np.broadcast_to(np.asarray(value), (k,))
    except ValueError:
        raise SimError(f"options['test_task'] must be one index or {k}, got {value!r}") from None
    if index.dtype.kind not in "iu" or ((index < 0) | (index >= n)).any():
        raise SimError(f"options['test_task'] must be indices in [0, {n}), got {value!r}")
    return index.astype(np.intp)


def _compiled(specs: Specs) -> Compiled:
    """The spec project compiled (nothing is written), or as given."""
    if isinstance(specs, Compiled):
        return specs
    if isinstance(specs, str | os.PathLike):
        return compile_project([Path(specs)])
    return compile_project([Path(p) for p in specs])


def _task_name(compiled: Compiled, task: str | None) -> str:
    """The task asked for, or the project's only control task with an evaluation."""
    if task is not None:
        return task
    candidates = evaluable_tasks(compiled.ir)
    if len(candidates) != 1:
        known = ", ".join(candidates) or "none"
        raise TrainError(f"name the control task: task=... (those with an evaluation: {known})")
    return candidates[0]


def spec_task(specs: Specs, task: str | None = None) -> tuple[SpecTask, PioneerParams]:
    """A project's control task as episodes, and the simulator parameters of its robot."""
    compiled = _compiled(specs)
    params = pioneer_params(compiled.ir)
    return SpecTask(compiled, _task_name(compiled, task), params), params


def _max_steps(task: SpecTask, params: PioneerParams, time_limit: float | None) -> int:
    """Control cycles in the time limit (s): the given one or the evaluation's."""
    limit = task.evaluation.time_limit if time_limit is None else float(time_limit)
    if not (math.isfinite(limit) and limit > 0.0):
        raise SimError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    return max(1, math.ceil(limit / params.control_cycle - 1e-9))


def make_env(
    specs: Specs, task: str | None = None, *, time_limit: float | None = None
) -> PioneerEnv:
    """One robot on a control task of the spec project ``specs`` (see the module doc).

    ``task`` defaults to the project's only control task with an evaluation;
    ``time_limit`` (s) to the evaluation's.
    """
    episodes, params = spec_task(specs, task)
    env = PioneerEnv(
        params, max_episode_steps=_max_steps(episodes, params, time_limit), task=episodes
    )
    env.metadata["variables"] = episodes.variables(env.metadata["units"])
    return env


def make_vector_env(
    num_envs: int = 1,
    *,
    specs: Specs,
    task: str | None = None,
    time_limit: float | None = None,
) -> PioneerVectorEnv:
    """``num_envs`` robots on a control task of ``specs`` in one vectorized simulator."""
    episodes, params = spec_task(specs, task)
    steps = _max_steps(episodes, params, time_limit)
    env = PioneerVectorEnv(num_envs, params, max_episode_steps=steps, task=episodes)
    env.metadata["variables"] = episodes.variables(env.metadata["units"])
    return env


def _register() -> None:
    """Register the environments (again on a reimport, without Gymnasium's warning)."""
    for env_id, entry, vector_entry in (
        (CONTROL_TASK_ID, "rpllearn.gym:make_env", "rpllearn.gym:make_vector_env"),
        (PIONEER_ID, "rpllearn.sim.gym:PioneerEnv", "rpllearn.sim.gym:PioneerVectorEnv"),
    ):
        gymnasium.registry.pop(env_id, None)
        gymnasium.register(id=env_id, entry_point=entry, vector_entry_point=vector_entry)


_register()
