"""The generated AGILO plan package, used: every public function against hand-written numpy.

The references below restate the specs' formulas (specs/agilo/*.yaml) directly in numpy,
with values drawn in the declared units (m, deg, m/s, deg/s) and converted by hand.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.compiler.references import SETTINGS, TOL, Arr, lanes_of, si_state, wrap

DECLARED = {
    "x": (-8.0, 8.0),
    "y": (-6.0, 6.0),
    "theta": (-720.0, 720.0),
    "v_trans": (-1.5, 1.5),
    "v_rot": (-300.0, 300.0),
    "c_trans": (-1.2, 1.2),
    "c_rot": (-400.0, 400.0),
}


def lanes(n: int | None = None) -> st.SearchStrategy[dict[str, Arr]]:
    """Declared-unit arrays of every state variable, one value per lane."""
    return lanes_of(DECLARED, n)


def test_state_module(agilo: dict[str, ModuleType]) -> None:
    state = agilo["state"]
    assert state.PERCEPT == ("x", "y", "theta", "v_trans", "v_rot")
    assert state.CONTROL == ("c_trans", "c_rot")
    assert (*state.PERCEPT, *state.CONTROL) == state.VARIABLES
    assert state.UNITS["theta"] == "deg" and state.UNITS["c_rot"] == "deg/s"
    assert state.SI_FACTOR["theta"] == pytest.approx(np.pi / 180)
    assert state.SI_FACTOR["x"] == 1.0
    assert state.ROLES == {
        "x": "x",
        "y": "y",
        "theta": "theta",
        "v_trans": "v",
        "v_rot": "omega",
        "c_trans": "cmd_v",
        "c_rot": "cmd_omega",
    }
    deg = np.array([-90.0, 0.0, 45.0])
    np.testing.assert_allclose(state.to_si("theta", deg), np.radians(deg), **TOL)
    np.testing.assert_allclose(state.from_si("theta", np.radians(deg)), deg, **TOL)


@SETTINGS
@given(lanes(), lanes(), st.floats(0.0, 100.0), st.floats(0.0, 100.0))
def test_features_match_reference(
    agilo: dict[str, ModuleType], now: dict[str, Arr], start: dict[str, Arr], t: float, t0: float
) -> None:
    state, features = agilo["state"], agilo["features"]
    n = len(now["x"])
    start = {k: np.resize(v, n) for k, v in start.items()}
    tt, ts = np.full(n, t), np.full(n, t0)
    f = features.nav_features(si_state(state, now), si_state(state, start), tt, ts)
    dx, dy = now["x"] - start["x"], now["y"] - start["y"]
    np.testing.assert_allclose(f.d, np.hypot(dx, dy), **TOL)
    phi = wrap(np.arctan2(dy, dx) - np.radians(start["theta"]))
    np.testing.assert_allclose(f.phi, phi, **TOL)
    dtheta = wrap(np.radians(now["theta"]) - np.radians(start["theta"]))
    np.testing.assert_allclose(f.dtheta, dtheta, **TOL)
    np.testing.assert_allclose(f.elapsed, tt - ts, **TOL)
    assert all(getattr(f, k).shape == (n,) for k in ("d", "phi", "dtheta", "elapsed"))
    # the abstractions report declared units: phi, dtheta and c_rot in degrees
    exp = agilo["experience_nav_experience"]
    plain = exp.abstract_plain(si_state(state, now), si_state(state, start), tt, ts)
    assert list(plain) == ["d", "phi", "c_trans", "c_rot", "elapsed", "dtheta"]
    np.testing.assert_allclose(plain["phi"], np.degrees(phi), **TOL)
    np.testing.assert_allclose(plain["dtheta"], np.degrees(dtheta), **TOL)
    np.testing.assert_allclose(plain["c_rot"], now["c_rot"], **TOL)
    np.testing.assert_allclose(plain["c_trans"], now["c_trans"], **TOL)
    np.testing.assert_allclose(plain["elapsed"], tt - ts, **TOL)
    # reflected: when phi < 0 the experience is mirrored about the start heading
    refl = exp.abstract_reflected(si_state(state, now), si_state(state, start), tt, ts)
    sign = np.where(phi < 0, -1.0, 1.0)
    assert np.all(refl["phi"] >= 0.0)
    np.testing.assert_allclose(refl["phi"], sign * np.degrees(phi), **TOL)
    np.testing.assert_allclose(refl["c_rot"], sign * now["c_rot"], **TOL)
    np.testing.assert_allclose(refl["dtheta"], sign * np.degrees(dtheta), **TOL)
    np.testing.assert_allclose(refl["d"], plain["d"], **TOL)
    np.testing.assert_allclose(refl["c_trans"], plain["c_trans"], **TOL)


@SETTINGS
@given(lanes(), st.floats(0.0, 20.0), st.floats(0.0, 20.0), st.data())
def test_detect_conditions_match_reference(
    agilo: dict[str, ModuleType], now: dict[str, Arr], t: float, t0: float, data: st.DataObject
) -> None:
    state, exp = agilo["state"], agilo["experience_nav_experience"]
    n = len(now["x"])
    # parameters near the state, so that both outcomes of each condition occur
    x_s = now["x"] + data.draw(hnp.arrays(np.float64, n, elements=st.floats(-0.1, 0.1)))
    y_s = now["y"] + data.draw(hnp.arrays(np.float64, n, elements=st.floats(-0.1, 0.1)))
    theta_s = now["theta"] + data.draw(hnp.arrays(np.float64, n, elements=st.floats(-4, 4)))
    theta_end = data.draw(hnp.arrays(np.float64, n, elements=st.floats(-360, 360)))
    declared = {
        "x_s": x_s,
        "y_s": y_s,
        "theta_s": theta_s,
        "theta_end": theta_end,
        "rotation": np.full(n, 30.0),
        "translation": np.full(n, 0.5),
    }
    p = exp.params_from_mapping({k: v * exp.PARAM_SI_FACTOR[k] for k, v in declared.items()})
    s = si_state(state, now)
    tt, ts = np.full(n, t), np.full(n, t0)
    theta = np.radians(now["theta"])
    start = (np.hypot(now["x"] - x_s, now["y"] - y_s) < 0.05) & (
        np.abs(wrap(theta - np.radians(theta_s))) < np.radians(2.0)
    )
    np.testing.assert_array_equal(exp.start(s, p, tt, ts), start)
    np.testing.assert_array_equal(exp.end(s, p, tt, ts), wrap(theta - np.radians(theta_end)) >= 0)
    np.testing.assert_array_equal(exp.informative(s, p, tt, ts), np.ones(n, dtype=bool))
    failures = {name: (handler, cond(s, p, tt, ts)) for name, handler, cond in exp.FAILURES}
    assert list(failures) == ["out_of_bounds", "time_out"]
    assert failures["out_of_bounds"][0] == "restart" and failures["time_out"][0] == "abort"
    bounds = (np.abs(now["x"]) > 6.0) | (np.abs(now["y"]) > 4.0)
    np.testing.assert_array_equal(failures["out_of_bounds"][1], bounds)
    np.testing.assert_array_equal(failures["time_out"][1], np.full(n, t - t0 > 12.0))
    for result in (exp.start(s, p, tt, ts), *(v for _, v in failures.values())):
        assert result.dtype == np.bool_ and result.shape == (n,)


def test_detect_constants(agilo: dict[str, ModuleType]) -> None:
    exp = agilo["experience_nav_experience"]
    assert exp.NAME == "nav_experience"
    assert exp.DEFAULT_DISTRIBUTION == "medium_curves"
    assert exp.MAX_ATTEMPTS == 3
    assert exp.PERTURB == {"x_s": 0.1, "y_s": 0.1}
    assert exp.PARAMETERS == ("x_s", "y_s", "theta_s", "theta_end", "rotation", "translation")
    assert exp.PARAM_UNITS["rotation"] == "deg/s"
    assert exp.PARAM_SI_FACTOR["rotation"] == pytest.approx(np.pi / 180)
    assert list(exp.ABSTRACTIONS) == ["plain", "reflected"]
    assert exp.ABSTRACTIONS["reflected"] is exp.abstract_reflected
    for name in exp.__all__:
        assert hasattr(exp, name), name


def test_collect_plan(agilo: dict[str, ModuleType]) -> None:
    exp, dists = agilo["experience_nav_experience"], agilo["distributions"]
    p = exp.params_from_mapping(dists.medium_curves())
    plan = exp.PLAN
    assert plan.op == "seq" and [c.op for c in plan.children] == ["go_to", "drive"]
    go_to, drive = plan.children
    assert go_to.via == "teleport" and go_to.tolerance == pytest.approx(0.05)
    values = {var: fn(p) for var, fn in go_to.bindings}
    assert list(values) == ["x", "y", "theta"]
    np.testing.assert_array_equal(values["x"], np.full(861, -5.0))
    np.testing.assert_array_equal(values["theta"], np.zeros(861))
    commands = {var: fn(p) for var, fn in drive.bindings}
    np.testing.assert_array_equal(commands["c_trans"], p.translation)
    np.testing.assert_array_equal(commands["c_rot"], p.rotation)


@SETTINGS
@given(
    lanes(),
    hnp.arrays(np.float64, 6, elements=st.floats(0.1, 3.0)),
    hnp.arrays(np.float64, 6, elements=st.floats(0.05, 3.0)),
)
def test_routine_inputs_reflect_a_target_on_the_right(
    agilo: dict[str, ModuleType], now: dict[str, Arr], ahead: Arr, right: Arr
) -> None:
    state, exp = agilo["state"], agilo["experience_nav_experience"]
    n = len(now["x"])
    ahead, right = ahead[:n], right[:n]
    theta = np.radians(now["theta"])
    # a target `ahead` in front of the robot and `right` to its right
    gx = now["x"] + ahead * np.cos(theta) + right * np.sin(theta)
    gy = now["y"] + ahead * np.sin(theta) - right * np.cos(theta)
    goal = {**now, "x": gx, "y": gy}
    s_now, s_goal = si_state(state, now), si_state(state, goal)
    inputs, mask = exp.routine_inputs_reflected(s_now, s_goal)
    assert inputs.shape == (n, 2) and mask.dtype == np.bool_
    assert mask.all()
    assert np.all(inputs[:, 1] >= 0.0)
    phi = wrap(np.arctan2(gy - now["y"], gx - now["x"]) - theta)
    np.testing.assert_allclose(inputs[:, 0], np.hypot(ahead, right), **TOL)
    np.testing.assert_allclose(inputs[:, 1], -np.degrees(phi), **TOL)
    # the same inputs are what the reflected abstraction recorded for such an experience
    zero = np.zeros(n)
    recorded = exp.abstract_reflected(s_goal, s_now, zero, zero)
    np.testing.assert_allclose(inputs, np.stack([recorded["d"], recorded["phi"]], 1), **TOL)
    # outputs: a routine trained on reflected experiences answers for the mirrored case
    y = np.stack([recorded["c_trans"], recorded["c_rot"]], axis=1)
    out = exp.routine_outputs_reflected(y, mask)
    np.testing.assert_allclose(out["c_trans"], now["c_trans"], **TOL)
    np.testing.assert_allclose(out["c_rot"], np.radians(now["c_rot"]), **TOL)
    # not reflected: plain, and the sign of c_rot stays
    plain_in, plain_mask = exp.routine_inputs_plain(s_now, s_goal)
    assert not plain_mask.any()
    np.testing.assert_allclose(plain_in[:, 1], np.degrees(phi), **TOL)
    out = exp.routine_outputs_plain(y, plain_mask)
    np.testing.assert_allclose(out["c_rot"], -np.radians(now["c_rot"]), **TOL)


def test_routine_left_target_is_not_reflected(agilo: dict[str, ModuleType]) -> None:
    state, exp = agilo["state"], agilo["experience_nav_experience"]
    zeros = {n: np.zeros(2) for n in state.VARIABLES}
    now = state.state_from_mapping(zeros)
    goal = state.state_from_mapping(
        {**zeros, "x": np.array([1.0, 1.0]), "y": np.array([1.0, -1.0])}
    )
    inputs, mask = exp.routine_inputs_reflected(now, goal)
    np.testing.assert_array_equal(mask, [False, True])
    np.testing.assert_allclose(inputs, [[np.sqrt(2), 45.0], [np.sqrt(2), 45.0]], **TOL)
    out = exp.routine_outputs_reflected(np.array([[0.5, 30.0], [0.5, 30.0]]), mask)
    np.testing.assert_allclose(out["c_rot"], np.radians([30.0, -30.0]), **TOL)
    np.testing.assert_allclose(out["c_trans"], [0.5, 0.5], **TOL)


@SETTINGS
@given(lanes(), hnp.arrays(np.float64, 6, elements=st.floats(-8, 8)), st.floats(0, 50))
def test_tasks_match_reference(
    agilo: dict[str, ModuleType], now: dict[str, Arr], goal_xy: Arr, t: float
) -> None:
    state, tasks = agilo["state"], agilo["tasks"]
    n = len(now["x"])
    gx, gy = now["x"] + goal_xy[:n] * 0.05, now["y"] - goal_xy[:n] * 0.02
    s = si_state(state, now)
    tt, ts = np.full(n, t), np.zeros(n)
    assert list(tasks.TASKS) == ["navigate_without_orientation", "navigate_with_orientation"]
    task = tasks.TASKS["navigate_without_orientation"]
    assert task.goal_binds == (("x_goal", "x"), ("y_goal", "y"))
    g = task.goal_type(x_goal=gx, y_goal=gy)
    ((name, reached),) = task.success
    assert name == "reached"
    np.testing.assert_array_equal(
        reached(s, g, tt, ts), np.hypot(now["x"] - gx, now["y"] - gy) < 0.15
    )
    failure = dict(task.failure)
    np.testing.assert_array_equal(failure["time_out"](s, g, tt, ts), np.full(n, t > 30.0))
    bounds = (np.abs(now["x"]) > 6.0) | (np.abs(now["y"]) > 4.0)
    np.testing.assert_array_equal(failure["out_of_bounds"](s, g, tt, ts), bounds)
    oriented = tasks.TASKS["navigate_with_orientation"]
    assert oriented.goal_units == (("x_goal", "m"), ("y_goal", "m"), ("theta_goal", "deg"))
    # a goal pose: the position within 0.2 m and the heading within 5 deg
    heading = np.radians(now["theta"]) + goal_xy[:n] * 0.01
    g2 = oriented.goal_type(x_goal=gx, y_goal=gy, theta_goal=heading)
    hit = dict(oriented.success)["reached"](s, g2, tt, ts)
    off = np.abs(wrap(np.radians(now["theta"]) - heading))
    np.testing.assert_array_equal(
        hit, (np.hypot(now["x"] - gx, now["y"] - gy) < 0.2) & (off < np.radians(5.0))
    )


def test_package_metadata(agilo: dict[str, ModuleType], packages: Any) -> None:
    init = agilo["__init__"]
    assert init.PROJECT == "agilo"
    assert packages["agilo"].ir.sha256 == init.SPEC_SHA256
    assert init.EXPERIENCE_CLASSES == ("nav_experience",)
