"""Tests of the Gymnasium adapters of the Pioneer I simulator."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from rpllearn import catalog
from rpllearn.errors import SimError
from rpllearn.sim import BallParams, PioneerParams
from rpllearn.sim.gym import PioneerEnv, PioneerVectorEnv, commanded_roles, observed_roles


@pytest.mark.parametrize("goal", [None, (1.0, 1.0)])
def test_check_env_passes(goal: tuple[float, float] | None) -> None:
    with warnings.catch_warnings():
        # Gymnasium only recommends a [-1, 1] action box; ours is in SI units on purpose.
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(PioneerEnv(goal=goal))


def test_nothing_registered_at_import() -> None:
    # In a fresh interpreter: other tests import rpllearn.gym, which registers the ids.
    code = (
        "import gymnasium, rpllearn.sim.gym; "
        "print([i for i in gymnasium.registry if 'rpllearn' in i or 'Pioneer' in i])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_spaces_are_documented_in_si_units() -> None:
    units = PioneerEnv(BALL_PARAMS).metadata["units"]
    assert units["observation"] == {
        "x": "m", "y": "m", "theta": "rad", "v": "m/s", "omega": "rad/s",
        "ball_x": "m", "ball_y": "m", "ball_vx": "m/s", "ball_vy": "m/s",
        "ball_distance": "m", "ball_bearing": "rad",
    }  # fmt: skip
    assert units["action"] == {"cmd_v": "m/s", "cmd_omega": "rad/s", "kick": "m/s"}
    accel = dataclasses.replace(PioneerParams(), trans_command="acceleration")
    vector = PioneerVectorEnv(2, accel)
    assert vector.metadata["units"]["action"] == {"cmd_v": "m/s**2", "cmd_omega": "rad/s"}
    assert vector.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert "units" not in PioneerEnv.metadata  # per instance: the spaces depend on the params


def test_goal_radius_is_a_parameter() -> None:
    for radius, reached in ((0.1, False), (0.3, True)):
        env = PioneerEnv(goal=(0.2, 0.0), goal_radius=radius)
        env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
        assert env.step(np.zeros(2))[2] is reached
    with pytest.raises(SimError, match="goal_radius"):
        PioneerEnv(goal=(0.0, 0.0), goal_radius=0.0)


def test_action_space_bounds_from_params() -> None:
    p = PioneerParams()
    env = PioneerEnv(p)
    assert isinstance(env.action_space, gymnasium.spaces.Box)
    assert env.action_space.high.tolist() == [p.max_wheel_speed, 2 * p.max_wheel_speed / 0.33]
    assert env.action_space.low.tolist() == [-p.max_wheel_speed, -2 * p.max_wheel_speed / 0.33]
    assert env.observation_space.dtype == np.float64


def test_reset_pose_option_and_goal_reward() -> None:
    env = PioneerEnv(goal=(1.0, 0.0))
    obs, _ = env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    assert obs[:3] == pytest.approx([0.0, 0.0, 0.0], abs=0.05)
    _, reward, terminated, truncated, _ = env.step(np.array([0.5, 0.0]))
    assert reward == pytest.approx(-1.0, abs=1e-9)  # latency: the robot has not moved yet
    assert not terminated and not truncated
    for _ in range(100):
        _, reward, terminated, truncated, _ = env.step(np.array([0.5, 0.0]))
        if terminated:
            break
    assert terminated and reward > -0.1


def test_truncated_after_max_steps_and_outside_field() -> None:
    env = PioneerEnv(max_episode_steps=5)
    env.reset(seed=1, options={"pose": (0.0, 0.0, 0.0)})
    steps = [env.step(np.zeros(2)) for _ in range(5)]
    assert [step[3] for step in steps] == [False] * 4 + [True]
    assert ["truncation" in step[4] for step in steps] == [False] * 4 + [True]
    assert steps[-1][4]["truncation"] == "time_limit"
    env = PioneerEnv()
    env.reset(seed=1, options={"pose": (5.95, 0.0, 0.0)})
    truncated, info = False, {}
    for _ in range(20):
        *_, truncated, info = env.step(np.array([1.2, 0.0]))
        if truncated:
            break
    assert truncated and env.sim.outside_field()[0]
    assert info["truncation"] == "outside_field"


def test_failure_truncates_with_reason() -> None:
    env = PioneerEnv()
    env.reset(seed=2)
    *_, truncated, info = env.step(np.array([math.nan, 0.0]))
    assert truncated and info["failure"] == "non-finite command"
    assert info["truncation"] == "failure"


def test_bad_config_raises() -> None:
    with pytest.raises(SimError):
        PioneerEnv(max_episode_steps=0)
    with pytest.raises(SimError):
        PioneerEnv(goal=(math.nan, 0.0))
    with pytest.raises(SimError):
        PioneerEnv().step(np.zeros(2))
    with pytest.raises(SimError):
        PioneerVectorEnv(num_envs=0)


def test_vector_env_steps_autoresets_and_stays_in_space() -> None:
    n = 6
    big = PioneerParams(field_x=(-50.0, 50.0), field_y=(-50.0, 50.0))
    env = PioneerVectorEnv(num_envs=n, params=big, max_episode_steps=7)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = env.reset(seed=3)
    assert obs.shape == (n, 5) and obs in env.observation_space
    env.action_space.seed(3)
    for k in range(1, 30):
        obs, rewards, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert rewards.shape == terminated.shape == truncated.shape == (n,)
        # Every lane truncates at steps 7, 15, 23; the step after each is its reset step.
        assert truncated.tolist() == [k % 8 == 7] * n
        if k % 8 == 7:
            assert info["truncation"].tolist() == ["time_limit"] * n
            assert info["_truncation"].all()
        else:
            assert "truncation" not in info
        if k % 8 == 0:
            assert (env.sim.t == 0.0).all()


def test_vector_env_reset_step_reports_nothing() -> None:
    n = 16
    env = PioneerVectorEnv(num_envs=n, goal=(0.0, 0.0), max_episode_steps=50)
    env.reset(seed=4)
    env.action_space.seed(4)
    done = np.zeros(n, dtype=bool)
    resets = 0
    for _ in range(200):
        obs, rewards, terminated, truncated, _ = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert not rewards[done].any() and not (terminated | truncated)[done].any()
        assert (env.sim.t[done] == 0.0).all()
        resets += int(done.sum())
        done = terminated | truncated
    assert resets >= n


def test_vector_env_seeding_and_pose_option() -> None:
    a, b = PioneerVectorEnv(4), PioneerVectorEnv(4)
    oa, _ = a.reset(seed=9)
    ob, _ = b.reset(seed=9)
    np.testing.assert_array_equal(oa, ob)
    for _ in range(5):
        act = np.tile([0.3, 0.5], (4, 1))
        np.testing.assert_array_equal(a.step(act)[0], b.step(act)[0])
    obs, _ = a.reset(options={"pose": (np.arange(4.0), 0.0, 0.0)})
    assert obs[:, 0] == pytest.approx(np.arange(4.0), abs=0.05)


def test_vector_env_failed_lane_autoresets() -> None:
    env = PioneerVectorEnv(3)
    env.reset(seed=0)
    act = np.zeros((3, 2))
    act[1, 0] = math.nan
    _, _, _, truncated, info = env.step(act)
    assert truncated.tolist() == [False, True, False]
    assert info["failure"][1] == "non-finite command" and info["_failure"].tolist()[1]
    assert info["truncation"][1] == "failure"
    assert info["_truncation"].tolist() == [False, True, False]
    _, _, _, truncated, _ = env.step(np.zeros((3, 2)))
    assert not truncated.any() and not env.sim.failed.any()


def test_sync_vector_env_over_pioneer_env() -> None:
    envs = gymnasium.vector.SyncVectorEnv([lambda: PioneerEnv() for _ in range(3)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (3, 5)
    obs, *_ = envs.step(np.zeros((3, 2)))
    assert obs in envs.observation_space
    envs.close()


BALL_PARAMS = PioneerParams(ball=BallParams())


@pytest.mark.parametrize("goal", [None, (1.0, 1.0)])
@pytest.mark.parametrize(
    "params",
    [
        BALL_PARAMS,
        dataclasses.replace(BALL_PARAMS, trans_command="acceleration", rot_command="acceleration"),
    ],
)
def test_check_env_passes_with_a_ball(
    params: PioneerParams, goal: tuple[float, float] | None
) -> None:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(PioneerEnv(params, goal=goal))


def test_spaces_with_a_ball_add_ball_observations_and_the_kick() -> None:
    env = PioneerEnv(BALL_PARAMS)
    obs_box, act_box = env.observation_space, env.action_space
    assert isinstance(obs_box, gymnasium.spaces.Box) and isinstance(act_box, gymnasium.spaces.Box)
    assert obs_box.shape == (11,) and act_box.shape == (3,)
    assert act_box.low[2] == 0.0 and act_box.high[2] == 3.0  # kick in [0, max_kick_speed]
    assert act_box.high[:2].tolist() == PioneerEnv().action_space.high.tolist()  # type: ignore[attr-defined]
    # ball x, y, vx, vy (up to twice the fastest kick), distance, bearing: the catalog's order
    assert obs_box.low[5:].tolist() == [-7.0, -5.0, -6.0, -6.0, 0.0, -math.pi]
    assert obs_box.high[5:].tolist() == [7.0, 5.0, 6.0, 6.0, math.hypot(14.0, 10.0), math.pi]
    assert observed_roles(BALL_PARAMS) == tuple(q.role for q in catalog.QUANTITIES if not q.command)
    assert commanded_roles(BALL_PARAMS) == ("cmd_v", "cmd_omega", "kick")
    # Without a ball, nothing changes.
    plain = PioneerEnv()
    assert plain.observation_space.shape == (5,) and plain.action_space.shape == (2,)


def test_acceleration_mode_action_bounds_are_the_acceleration_limits() -> None:
    p = dataclasses.replace(PioneerParams(), trans_command="acceleration")
    box = PioneerEnv(p).action_space
    assert isinstance(box, gymnasium.spaces.Box)
    assert box.high.tolist() == [p.max_trans_accel, 2 * p.max_wheel_speed / p.wheel_base]
    p = dataclasses.replace(PioneerParams(), rot_command="acceleration")
    box = PioneerEnv(p).action_space
    assert isinstance(box, gymnasium.spaces.Box)
    assert box.high.tolist() == [p.max_wheel_speed, p.max_rot_accel]


def test_env_kicks_the_ball_and_observes_it() -> None:
    env = PioneerEnv(BALL_PARAMS)
    obs, _ = env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0), "ball": (0.4, 0.0)})
    assert obs.shape == (11,)
    assert obs[5:] == pytest.approx([0.4, 0.0, 0.0, 0.0, 0.4, 0.0], abs=0.1)
    assert (env.sim.ball_vx[0], env.sim.ball_vy[0]) == (0.0, 0.0)  # placed at rest
    env.step(np.array([0.0, 0.0, 2.0]))
    assert env.sim.ball_vx[0] == 0.0  # latency: the kick has not reached the kicker yet
    obs, *_ = env.step(np.zeros(3))
    assert env.sim.ball_vx[0] == pytest.approx(1.96, abs=0.05)  # actuation noise: ~0
    assert obs[5] == pytest.approx(0.6, abs=0.1) and obs in env.observation_space


def test_env_reset_places_the_ball_randomly_on_the_field() -> None:
    env = PioneerEnv(BALL_PARAMS)
    seen = []
    for seed in range(20):
        env.reset(seed=seed)
        seen.append((float(env.sim.ball_x[0]), float(env.sim.ball_y[0])))
    xs, ys = np.array(seen).T
    assert (np.abs(xs) <= 6.0 - 0.11).all() and (np.abs(ys) <= 4.0 - 0.11).all()
    assert len(set(seen)) == 20


def test_ball_option_without_a_ball_raises() -> None:
    with pytest.raises(SimError, match="no ball"):
        PioneerEnv().reset(seed=0, options={"ball": (0.0, 0.0)})
    with pytest.raises(SimError, match="no ball"):
        PioneerVectorEnv(2).reset(seed=0, options={"ball": (0.0, 0.0)})


def test_vector_env_with_a_ball_steps_autoresets_and_stays_in_space() -> None:
    n = 6
    env = PioneerVectorEnv(num_envs=n, params=BALL_PARAMS, max_episode_steps=7)
    obs, _ = env.reset(seed=3, options={"pose": (0.0, 0.0, 0.0), "ball": (np.arange(6.0), 1.0)})
    assert obs.shape == (n, 11) and obs in env.observation_space
    assert env.sim.ball_x.tolist() == list(range(6)) and env.sim.ball_y.tolist() == [1.0] * n
    assert env.action_space.shape == (n, 3)
    env.action_space.seed(3)
    for k in range(1, 20):
        obs, _, _, truncated, _ = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert truncated.tolist() == [k % 8 == 7] * n
        if k % 8 == 0:  # reset: the balls lie at rest at new random places
            assert not env.sim.ball_vx.any() and not env.sim.ball_vy.any()
            assert (np.abs(env.sim.ball_x) <= 5.89).all()
            assert env.sim.ball_x.tolist() != list(range(6))
    envs = gymnasium.vector.SyncVectorEnv([lambda: PioneerEnv(BALL_PARAMS) for _ in range(2)])
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 11)
    envs.close()
