"""The runner of test tasks: moving starts, outcomes, frozen lanes, pose goals.

Programmed and expression routines only (no learned model needed); the plan packages of
agilo and of the cruise skill are compiled once per module into a temporary directory.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.control.routines import ExpressionRoutine
from rpllearn.control.variants import variants
from rpllearn.evaluate.episodes import SUCCEEDED, TIME_LIMIT, Episodes, run_episodes
from rpllearn.evaluate.run import draw_test_tasks
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.sim import PioneerParams, PioneerSim

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
CRUISE = REPO / "tests" / "data" / "cruise_skill"
KMH = 1 / 3.6  # m/s


@pytest.fixture(scope="module")
def plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Compiled]:
    root = tmp_path_factory.mktemp("episode_plans")
    return {
        "agilo": ensure_compiled([AGILO], root / "agilo"),
        "cruise": ensure_compiled([CRUISE], root / "cruise_skill"),
    }


def _run(
    compiled: Compiled,
    task: str,
    routine: Any,
    initial: dict[str, np.ndarray],
    goal: dict[str, np.ndarray],
    *,
    time_limit: float,
    seed: int = 0,
    params: PioneerParams | None = None,
    record: int = 4,
) -> Episodes:
    ir = compiled.ir
    spec = compiled.module("tasks").TASKS[task]
    n = len(next(iter(goal.values())))
    sim = PioneerSim(n, params or pioneer_params(ir), np.random.default_rng(seed))
    return run_episodes(
        sim,
        Binding(ir, compiled.state()),
        ir.task(task),
        spec,
        routine,
        initial,
        spec.goal_type(**goal),
        time_limit=time_limit,
        record=record,
    )


def _set_point(compiled: Compiled) -> Any:
    (v,) = (v for v in variants(compiled, "reach_speed", problems=[]) if v.name == "set_point")
    return v.build


def _quiet(compiled: Compiled) -> PioneerParams:
    p = pioneer_params(compiled.ir)
    return PioneerParams(
        **{
            **p.__dict__,
            "actuation_noise": 0.0,
            "perception_noise_xy": 0.0,
            "perception_noise_theta": 0.0,
            "perception_noise_v": 0.0,
            "perception_noise_omega": 0.0,
        }
    )


def test_a_test_task_starts_moving_with_the_commands_that_made_its_speed(
    plans: dict[str, Compiled],
) -> None:
    cruise = plans["cruise"]
    n = 3
    initial = {
        "pos_x": np.zeros(n),
        "pos_y": np.zeros(n),
        "yaw": np.zeros(n),
        "speed": np.full(n, 1.0),  # m/s (SI)
        "yaw_rate": np.array([0.0, 0.3, -0.3]),
    }
    # the first task's goal is the speed it already has: done at once, as its command is
    # the one in force; the others brake to 0.2 m/s
    goal = {"target": np.array([1.0, 0.2, 0.2])}
    ep = _run(
        cruise,
        "reach_speed",
        _set_point(cruise)(n),
        initial,
        goal,
        time_limit=8.0,
        params=_quiet(cruise),
    )
    np.testing.assert_array_equal(ep.outcome, [SUCCEEDED] * n)
    assert ep.t_end[0] == 0.0
    # the true state at the start is the one set: moving, and turning
    np.testing.assert_array_equal(ep.initial["speed"], initial["speed"])
    np.testing.assert_array_equal(ep.initial["yaw_rate"], initial["yaw_rate"])
    np.testing.assert_array_equal(ep.initial["cmd_speed"], initial["speed"])
    np.testing.assert_array_equal(ep.initial["cmd_yaw"], initial["yaw_rate"])
    assert ep.trace["speed"][0, 1] == 1.0 and ep.trace["yaw_rate"][0, 1] == 0.3
    # braking 0.8 m/s at 0.8 m/s**2 after 2 cycles of latency: 1 s, at 0.05 s a cycle; the
    # robot keeps driving meanwhile (in a straight line, the first lanes' turn rate is 0)
    latency, decel, dt = 0.1, 0.8, 0.05
    assert ep.t_end[1] == pytest.approx(latency + 0.8 / decel, abs=2 * dt)
    travelled = math.hypot(ep.final["pos_x"][1], ep.final["pos_y"][1])
    expected = 1.0 * latency + (1.0**2 - 0.2**2) / (2 * decel)
    assert travelled == pytest.approx(expected, abs=0.08)
    assert ep.final["speed"][1] == pytest.approx(0.2, abs=0.1 * KMH)


def test_a_lane_that_is_not_done_fails_by_the_time_limit_and_a_failure_condition_stops_it(
    plans: dict[str, Compiled],
) -> None:
    cruise = plans["cruise"]
    n = 2
    # the first lane drives out of the hall (|pos_x| > 55 m fails); the second never
    # settles, as its goal is out of the robot's reach
    initial = {
        "pos_x": np.array([54.9, 0.0]),
        "pos_y": np.zeros(n),
        "yaw": np.zeros(n),
        "speed": np.full(n, 1.0),
        "yaw_rate": np.zeros(n),
    }
    goal = {"target": np.array([1.5, 5.0])}
    ep = _run(cruise, "reach_speed", _set_point(cruise)(n), initial, goal, time_limit=3.0)
    assert ep.outcome[0] == 1  # the first failure condition of reach_speed: left_hall
    assert ep.outcome[1] == TIME_LIMIT
    assert 0.0 < ep.t_end[0] < 0.5 and ep.t_end[1] == 3.0
    # a stopped lane is recorded up to its end and NaN afterwards
    steps = np.isfinite(ep.trace["pos_x"]).sum(axis=0)
    assert steps[0] == round(ep.t_end[0] / 0.05) and steps[1] == round(3.0 / 0.05)
    assert np.isnan(ep.trace["pos_x"][steps[0] :, 0]).all()


def _sideways_goal_tasks(n: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Goals straight ahead of the start, with the goal heading 90 deg to the left."""
    rng = np.random.default_rng(5)
    theta = rng.uniform(-math.pi, math.pi, n)
    d = rng.uniform(1.5, 3.0, n)
    x, y = rng.uniform(-2, 2, n), rng.uniform(-1.5, 1.5, n)
    initial = {"x": x, "y": y, "theta": theta}
    goal = {
        "x_goal": x + d * np.cos(theta),
        "y_goal": y + d * np.sin(theta),
        "theta_goal": theta + math.pi / 2,
    }
    return initial, goal


def test_the_orientation_tolerance_makes_a_wrongly_oriented_arrival_a_failure(
    plans: dict[str, Compiled],
) -> None:
    agilo = plans["agilo"]
    n = 12
    initial, goal = _sideways_goal_tasks(n)

    # drive straight ahead and stop on the goal position: the heading stays the start's
    def c_trans(s: Any, g: Any, t: np.ndarray, t0: np.ndarray) -> np.ndarray:
        ahead = (g.x_goal - s.x) * np.cos(s.theta) + (g.y_goal - s.y) * np.sin(s.theta)
        return np.asarray(np.sqrt(2 * 0.8 * np.maximum(ahead, 0.0)).clip(0, 1.0))

    def c_rot(s: Any, g: Any, t: np.ndarray, t0: np.ndarray) -> np.ndarray:
        return np.zeros_like(t)

    straight = _run(
        agilo,
        "navigate_with_orientation",
        ExpressionRoutine((("c_trans", c_trans), ("c_rot", c_rot))),
        initial,
        goal,
        time_limit=15.0,
    )
    err = np.hypot(straight.final["x"] - goal["x_goal"], straight.final["y"] - goal["y_goal"])
    assert (err < 0.2).all()  # every robot stands on its goal position,
    assert not straight.succeeded.any()  # 90 deg off the goal heading: none succeeded
    assert (straight.outcome == TIME_LIMIT).all()
    # the declared routine (Bezier curve, then the final alignment) reaches the same poses
    (declared,) = variants(agilo, "navigate_with_orientation", problems=[])
    curved = _run(
        agilo, "navigate_with_orientation", declared.build(n), initial, goal, time_limit=15.0
    )
    assert curved.succeeded.all()
    off = np.abs(np.angle(np.exp(1j * (curved.final["theta"] - goal["theta_goal"]))))
    assert np.degrees(off).max() < 5.0


def test_same_seed_same_episodes_and_finished_lanes_keep_their_final_state(
    plans: dict[str, Compiled],
) -> None:
    agilo = plans["agilo"]
    n = 8
    tasks = draw_test_tasks(agilo.ir, agilo.ir.task("navigate_with_orientation"), n, 2)
    (declared,) = variants(agilo, "navigate_with_orientation", problems=[])

    def once(seed: int) -> Episodes:
        return _run(
            agilo,
            "navigate_with_orientation",
            declared.build(n),
            tasks.initial,
            tasks.goal,
            time_limit=40.0,
            seed=seed,
        )

    a, b, c = once(1), once(1), once(2)
    for field in ("outcome", "t_end"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    for var in a.final:
        np.testing.assert_array_equal(a.final[var], b.final[var])
        np.testing.assert_array_equal(a.trace.get(var, np.zeros(1)), b.trace.get(var, np.zeros(1)))
    assert not np.array_equal(a.final["x"], c.final["x"])
    # the last recorded cycle of a finished lane is where it stands at the end
    for lane in range(a.n_recorded):
        last = np.flatnonzero(np.isfinite(a.trace["x"][:, lane]))[-1]
        assert abs(a.trace["x"][last, lane] - a.final["x"][lane]) < 0.15


def test_the_runner_refuses_initial_values_of_another_number_of_lanes(
    plans: dict[str, Compiled],
) -> None:
    from rpllearn.errors import SimError

    cruise = plans["cruise"]
    with pytest.raises(SimError, match="initial values of shape"):
        _run(
            cruise,
            "reach_speed",
            ExpressionRoutine(()),
            {"speed": np.zeros(3)},
            {"target": np.zeros(2)},
            time_limit=1.0,
        )
