"""The Gymnasium environments of a spec project's control task, made through Gymnasium."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rpllearn.gym
from rpllearn.compiler.pipeline import Compiled, compile_project
from rpllearn.errors import CompileError, SimError, TrainError
from rpllearn.evaluate import draw_test_tasks
from rpllearn.sim.gym import PioneerEnv, PioneerVectorEnv

ROOT = Path(__file__).resolve().parents[2]
AGILO = ROOT / "specs" / "agilo"
TASK = "navigate_with_orientation"
ID = "rpllearn/ControlTask-v0"
# success: hypot(x - x_goal, y - y_goal) < 0.2 m and abs(angle_diff(theta, theta_goal)) < 5 deg
TOLERANCE = "hypot(x - x_goal, y - y_goal) < 0.2 m and abs(angle_diff(theta, theta_goal)) < 5 deg"


@pytest.fixture(scope="module")
def compiled() -> Compiled:
    """agilo compiled once for the module (nothing is written)."""
    return compile_project([AGILO])


@pytest.fixture
def strict_warnings() -> Iterator[None]:
    """Every warning an error, but Gymnasium's advice to normalize the action box (ours is
    SI on purpose)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        yield


def _make(compiled: Compiled, **kwargs: Any) -> PioneerEnv:
    env = gymnasium.make(ID, specs=compiled, task=TASK, **kwargs).unwrapped
    assert isinstance(env, PioneerEnv)
    return env


def _place_at_goal(env: PioneerEnv, dx: float, dtheta_deg: float) -> None:
    """Put the robot at rest `dx` metres beside its goal, `dtheta_deg` off its heading."""
    x_goal, y_goal, theta_goal = env._goal[0]
    theta = theta_goal + math.radians(dtheta_deg)
    env.sim.teleport(np.ones(1, dtype=bool), x_goal + dx, y_goal, theta)


def _readme_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Gymnasium\n", 1)[1].split("\n## ", 1)[0]
    match = re.search(r"```python\n(.*?)```", section, re.DOTALL)
    assert match is not None, "the README's Gymnasium section has no python example"
    return match.group(1)


def test_readme_example_runs_and_reaches_the_goal_pose() -> None:
    out = subprocess.run(
        [sys.executable, "-c", _readme_example()],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "1.0 {'is_success': True, 'outcome': 'reached'}"


def test_registered_and_made_by_module_id_in_a_fresh_interpreter() -> None:
    # Without importing rpllearn.gym: gymnasium.make imports the module named in the id.
    code = (
        "import gymnasium\n"
        f"env = gymnasium.make('rpllearn.gym:{ID}', specs={str(AGILO)!r})\n"
        f"vec = gymnasium.make_vec({ID!r}, num_envs=3, specs=env.unwrapped.task.compiled)\n"
        "print(env.spec.id, type(env.unwrapped).__name__, type(vec).__name__, vec.num_envs)\n"
        "print(sorted(i for i in gymnasium.registry if i.startswith('rpllearn/')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.splitlines() == [
        f"{ID} PioneerEnv PioneerVectorEnv 3",
        "['rpllearn/ControlTask-v0', 'rpllearn/Pioneer-v0']",
    ]


def test_check_env_passes_on_the_made_envs(compiled: Compiled, strict_warnings: None) -> None:
    check_env(gymnasium.make(ID, specs=compiled).unwrapped)
    check_env(gymnasium.make(ID, specs=str(AGILO), task=TASK).unwrapped)
    check_env(gymnasium.make("rpllearn/Pioneer-v0", goal=(1.0, 0.0), goal_radius=0.3).unwrapped)


def test_robot_spaces_and_units_from_the_spec(compiled: Compiled) -> None:
    env = _make(compiled)
    params = env.params
    assert (params.max_wheel_speed, params.control_cycle) == (1.2, 0.1)  # robot.yaml
    assert env.observation_space.shape == (8,) and env.action_space.shape == (2,)
    assert env.metadata["units"] == {
        "observation": {
            "x": "m", "y": "m", "theta": "rad", "v": "m/s", "omega": "rad/s",
            "x_goal": "m", "y_goal": "m", "theta_goal": "rad",
        },
        "action": {"cmd_v": "m/s", "cmd_omega": "rad/s"},
    }  # fmt: skip
    assert env.metadata["variables"]["action"] == {"cmd_v": "c_trans", "cmd_omega": "c_rot"}
    box = env.observation_space
    assert isinstance(box, gymnasium.spaces.Box)
    assert box.high[5:].tolist() == [7.0, 5.0, math.pi]  # the goal in its quantities' boxes
    assert env.max_episode_steps == 400  # the evaluation's time_limit: 40 s at 0.1 s a cycle


def test_starts_and_goals_are_the_evaluations(compiled: Compiled) -> None:
    env = _make(compiled)
    tests = draw_test_tasks(compiled.ir, compiled.ir.task(TASK))
    for i in (0, 7):
        obs, _ = env.reset(seed=0, options={"test_task": i})
        sim = env.sim
        start = [tests.initial[v][i] for v in ("x", "y", "theta", "v_trans", "v_rot")]
        truth = [sim.x[0], sim.y[0], sim.theta[0], sim.v[0], sim.omega[0]]
        assert truth == pytest.approx(start, abs=1e-12)
        assert obs[5:].tolist() == [tests.goal[g][i] for g in ("x_goal", "y_goal", "theta_goal")]
    distances = []
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        x_goal, y_goal, _ = obs[5:]
        assert abs(x_goal) <= 5.0 and abs(y_goal) <= 3.0  # the evaluation's `require`
        distances.append(math.hypot(x_goal - env.sim.x[0], y_goal - env.sim.y[0]))
    assert min(distances) >= 1.5 and max(distances) <= 5.0  # its `draw: distance`
    assert len(set(distances)) == 40
    first, _ = env.reset(seed=3)
    again, _ = env.reset(seed=3)
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize(
    ("dx", "dtheta", "reached"),
    [(0.15, 0.0, True), (0.0, 3.0, True), (0.25, 0.0, False), (0.0, 10.0, False)],
)
def test_the_tolerances_are_the_tasks_success_condition(
    compiled: Compiled, dx: float, dtheta: float, reached: bool
) -> None:
    assert TOLERANCE in (AGILO / "tasks.yaml").read_text(encoding="utf-8")
    env = _make(compiled)
    env.reset(seed=5, options={"test_task": 0})
    _place_at_goal(env, dx, dtheta)
    _, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert (terminated, reward, info["is_success"]) == (reached, float(reached), reached)
    assert not truncated
    assert info.get("outcome") == ("reached" if reached else None)


def test_an_edited_tolerance_is_followed(tmp_path: Path) -> None:
    specs = tmp_path / "agilo"
    shutil.copytree(AGILO, specs)
    tasks = specs / "tasks.yaml"
    text = tasks.read_text(encoding="utf-8")
    tasks.write_text(text.replace(TOLERANCE, TOLERANCE.replace("0.2 m", "0.5 m")), "utf-8")
    env = gymnasium.make(ID, specs=specs, task=TASK).unwrapped
    assert isinstance(env, PioneerEnv)
    env.reset(seed=5)
    _place_at_goal(env, 0.4, 0.0)
    _, reward, terminated, _, info = env.step(np.zeros(2))
    assert terminated and reward == 1.0 and info["outcome"] == "reached"


def test_failure_conditions_terminate_and_the_time_limit_truncates(compiled: Compiled) -> None:
    env = _make(compiled)
    env.reset(seed=1)
    env.sim.teleport(np.ones(1, dtype=bool), 6.5, 0.0, 0.0)  # abs(x) > 6 m: out_of_bounds
    _, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert terminated and reward == 0.0
    assert truncated  # off the field too
    assert info == {"is_success": False, "outcome": "out_of_bounds", "truncation": "outside_field"}
    env = _make(compiled, time_limit=0.5)
    env.reset(seed=1)
    steps = [env.step(np.zeros(2)) for _ in range(5)]
    assert [step[2:4] for step in steps] == [(False, False)] * 4 + [(False, True)]
    assert steps[-1][4]["truncation"] == "time_limit"


def test_vector_env_judges_every_lane_and_draws_new_tasks(compiled: Compiled) -> None:
    n = 6
    env = gymnasium.make_vec(ID, num_envs=n, specs=compiled, task=TASK, time_limit=0.5)
    assert isinstance(env, PioneerVectorEnv) and env.metadata["units"]["observation"]["theta_goal"]
    obs, _ = env.reset(seed=2)
    assert obs.shape == (n, 8) and obs in env.observation_space
    assert len({tuple(goal) for goal in obs[:, 5:]}) == n  # every lane its own task
    x_goal, y_goal, theta_goal = obs[0, 5:]
    env.sim.teleport(np.arange(n) == 0, x_goal, y_goal, theta_goal)
    obs, rewards, terminated, truncated, info = env.step(np.zeros((n, 2)))
    assert terminated.tolist() == [True] + [False] * (n - 1) and rewards.tolist()[0] == 1.0
    assert info["outcome"][0] == "reached" and info["_outcome"].tolist() == terminated.tolist()
    assert info["is_success"].tolist() == terminated.tolist()
    goals = obs[:, 5:].copy()
    obs, rewards, terminated, *_ = env.step(np.zeros((n, 2)))  # lane 0 starts its next task
    assert not rewards[0] and not terminated[0] and env.sim.t[0] == 0.0
    assert obs[0, 5:].tolist() != goals[0].tolist() and obs[1:, 5:].tolist() == goals[1:].tolist()
    for _ in range(3):
        *_, truncated, _ = env.step(np.zeros((n, 2)))
    assert truncated.tolist() == [False] + [True] * (n - 1)  # 5 steps, 0.5 s


def test_sync_vectorization_over_the_single_env(compiled: Compiled) -> None:
    envs = gymnasium.make_vec(ID, num_envs=2, vectorization_mode="sync", specs=compiled)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 8)
    obs, *_ = envs.step(np.zeros((2, 2)))
    assert obs in envs.observation_space
    envs.close()


def test_the_task_and_its_options_are_checked(compiled: Compiled) -> None:
    assert rpllearn.gym.make_env(compiled).task.task.name == TASK  # type: ignore[union-attr]
    with pytest.raises(TrainError, match="declares no evaluation"):
        gymnasium.make(ID, specs=compiled, task="navigate_without_orientation")
    with pytest.raises(CompileError, match="no control task named 'fly'"):
        gymnasium.make(ID, specs=compiled, task="fly")
    env = _make(compiled)
    with pytest.raises(SimError, match="unknown reset options"):
        env.reset(options={"pose": (0.0, 0.0, 0.0)})
    with pytest.raises(SimError, match=r"indices in \[0, 100\)"):
        env.reset(options={"test_task": 100})
    with pytest.raises(SimError, match="time_limit"):
        _make(compiled, time_limit=0.0)


def test_the_action_box_is_the_declared_command_bounds_within_the_robots(
    compiled: Compiled,
) -> None:
    env = _make(compiled)
    box = env.action_space
    assert isinstance(box, gymnasium.spaces.Box)
    wmax = 2.0 * env.params.max_wheel_speed / env.params.wheel_base  # 7.27 rad/s
    # c_trans is declared within [-1.2, 1.2] m/s (the robot's own), c_rot [-400, 400] deg/s
    np.testing.assert_allclose(box.high, [1.2, math.radians(400.0)])
    np.testing.assert_allclose(box.low, [-1.2, -math.radians(400.0)])
    assert math.radians(400.0) < wmax
    env.reset(seed=0)
    env.step(np.array([0.5, 20.0]))  # beyond the declared rotation: clipped to it
    assert math.radians(400.0) in env.sim.cmd_rot[:, 0].tolist()
    assert 0.5 in env.sim.cmd_trans[:, 0].tolist()


def test_a_task_that_gives_only_the_kick_acts_by_the_kick_alone(strict_warnings: None) -> None:
    """The kick skill's control vector is the kick: no drive command in the action, the
    robot stands, and a kick beyond its declared [0, 3] m/s is clipped."""
    kick = ROOT / "tests" / "data" / "kick_skill"
    env = gymnasium.make(ID, specs=str(kick)).unwrapped
    assert isinstance(env, PioneerEnv)
    assert env.metadata["units"]["action"] == {"kick": "m/s"}
    # the simulator's names of the components, and the spec's: its variables, its goal, and
    # None for the speeds it declares no variables of
    assert env.metadata["variables"] == {
        "observation": {
            "x": "rx", "y": "ry", "theta": "heading", "v": None, "omega": None,
            "ball_x": "bx", "ball_y": "by", "ball_vx": "bvx", "ball_vy": "bvy",
            "ball_distance": "ball_dist", "ball_bearing": "ball_dir",
            "bx_goal": "bx_goal", "by_goal": "by_goal",
        },
        "action": {"kick": "kick"},
    }  # fmt: skip
    assert list(env.metadata["variables"]["observation"]) == list(
        env.metadata["units"]["observation"]
    )
    box = env.action_space
    assert isinstance(box, gymnasium.spaces.Box)
    assert (box.low.tolist(), box.high.tolist()) == ([0.0], [3.0])
    check_env(env)
    env.reset(seed=1)
    x, y = float(env.sim.x[0]), float(env.sim.y[0])
    for _ in range(3):
        env.step(np.array([10.0]))
    assert env.sim.cmd_kick.max() == 3.0
    assert (float(env.sim.x[0]), float(env.sim.y[0])) == (x, y)  # no drive command given
    vector = rpllearn.gym.make_vector_env(4, specs=kick)
    assert vector.action_space.shape == (4, 1)
    vector.reset(seed=2)
    vector.step(np.full((4, 1), 1.5))
