"""The generated spin-skill package (cm, rad, ms) against hand-written numpy references."""

from __future__ import annotations

from types import ModuleType

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.compiler.references import SETTINGS, TOL, Arr, lanes_of, si_state, wrap

DECLARED = {  # declared units: cm, cm, rad, cm/s, rad/s, cm/s, rad/s
    "px": (-400.0, 400.0),
    "py": (-300.0, 300.0),
    "heading": (-10.0, 10.0),
    "speed": (-80.0, 80.0),
    "turn_rate": (-5.0, 5.0),
    "cmd_speed": (-80.0, 80.0),
    "cmd_turn": (-5.0, 5.0),
}


def lanes() -> st.SearchStrategy[dict[str, Arr]]:
    return lanes_of(DECLARED)


def test_units(spin: dict[str, ModuleType]) -> None:
    state = spin["state"]
    assert state.SI_FACTOR["px"] == 0.01 and state.SI_FACTOR["speed"] == 0.01
    assert state.SI_FACTOR["heading"] == 1.0
    assert state.ROLES["px"] == "x" and state.ROLES["cmd_turn"] == "cmd_omega"
    exp = spin["experience_spin_experience"]
    assert exp.PARAM_SI_FACTOR == {
        "home_x": 0.01,
        "home_y": 0.01,
        "home_heading": 1.0,
        "spin": 1.0,
        "run_time": 1.0,
    }


@SETTINGS
@given(lanes(), lanes(), st.floats(0.0, 10.0), st.floats(0.0, 10.0))
def test_features_and_abstractions(
    spin: dict[str, ModuleType], now: dict[str, Arr], start: dict[str, Arr], t: float, t0: float
) -> None:
    state, features = spin["state"], spin["features"]
    exp = spin["experience_spin_experience"]
    n = len(now["px"])
    start = {k: np.resize(v, n) for k, v in start.items()}
    s, s0 = si_state(state, now), si_state(state, start)
    tt, ts = np.full(n, t), np.full(n, t0)
    turned = wrap(now["heading"] - start["heading"])
    drift_cm = np.hypot(now["px"] - start["px"], now["py"] - start["py"])
    duration_ms = (t - t0) * 1000.0
    f = features.spin_features(s, s0, tt, ts)  # SI: rad, m, s
    np.testing.assert_allclose(f.turned, turned, **TOL)
    np.testing.assert_allclose(f.drift, drift_cm / 100.0, **TOL)
    np.testing.assert_allclose(f.duration, np.full(n, t - t0), **TOL)
    by_turn = exp.abstract_by_turn(s, s0, tt, ts)  # declared: rad, cm, ms
    assert list(by_turn) == ["turned", "cmd_turn", "duration", "drift"]
    np.testing.assert_allclose(by_turn["turned"], turned, **TOL)
    np.testing.assert_allclose(by_turn["cmd_turn"], now["cmd_turn"], **TOL)
    np.testing.assert_allclose(by_turn["drift"], drift_cm, **TOL)
    np.testing.assert_allclose(by_turn["duration"], np.full(n, duration_ms), **TOL)
    mirrored = exp.abstract_mirrored(s, s0, tt, ts)
    assert list(mirrored) == ["turned", "cmd_turn", "duration"]
    sign = np.where(turned < 0, -1.0, 1.0)
    np.testing.assert_allclose(mirrored["turned"], np.abs(turned), **TOL)
    np.testing.assert_allclose(mirrored["cmd_turn"], sign * now["cmd_turn"], **TOL)
    np.testing.assert_allclose(mirrored["duration"], np.full(n, duration_ms), **TOL)
    # the routine's view of the same pair of states, and back to SI commands
    zero = np.zeros(n)
    inputs, mask = exp.routine_inputs_mirrored(s0, s)
    np.testing.assert_array_equal(mask, turned < 0)
    recorded = exp.abstract_mirrored(s, s0, zero, zero)
    np.testing.assert_allclose(inputs[:, 0], recorded["turned"], **TOL)
    out = exp.routine_outputs_mirrored(recorded["cmd_turn"][:, None], mask)
    np.testing.assert_allclose(out["cmd_turn"], now["cmd_turn"], **TOL)
    plain_in, plain_mask = exp.routine_inputs_by_turn(s0, s)
    assert not plain_mask.any()
    np.testing.assert_allclose(plain_in[:, 0], turned, **TOL)
    out = exp.routine_outputs_by_turn(now["cmd_turn"][:, None], plain_mask)
    np.testing.assert_allclose(out["cmd_turn"], now["cmd_turn"], **TOL)


@SETTINGS
@given(lanes(), st.floats(0.0, 5.0), st.data())
def test_detect_conditions(
    spin: dict[str, ModuleType], now: dict[str, Arr], elapsed: float, data: st.DataObject
) -> None:
    state, exp = spin["state"], spin["experience_spin_experience"]
    n = len(now["px"])
    home_x = now["px"] + data.draw(hnp.arrays(np.float64, n, elements=st.floats(-60, 60)))
    home_y = now["py"] + data.draw(hnp.arrays(np.float64, n, elements=st.floats(-5, 5)))
    run_time = data.draw(hnp.arrays(np.float64, n, elements=st.floats(0.5, 3.0)))
    declared = {
        "home_x": home_x,
        "home_y": home_y,
        "home_heading": np.full(n, 0.5),
        "spin": np.ones(n),
        "run_time": run_time,
    }
    p = exp.params_from_mapping({k: v * exp.PARAM_SI_FACTOR[k] for k, v in declared.items()})
    s = si_state(state, now)
    ts = np.full(n, 1.0)
    tt = ts + elapsed
    dist_cm = np.hypot(now["px"] - home_x, now["py"] - home_y)
    # A lane at a threshold to within rounding may fall either way once converted to SI
    # (3 cm is 0.03 m only to within an ulp); every other lane must agree.
    near_start, near_slip = np.isclose(dist_cm, 3.0, rtol=1e-9), np.isclose(dist_cm, 50.0)
    start = exp.start(s, p, tt, ts)
    np.testing.assert_array_equal(start[~near_start], (dist_cm < 3.0)[~near_start])
    at_end = np.isclose(tt - ts, run_time, rtol=1e-9)
    end = exp.end(s, p, tt, ts)
    np.testing.assert_array_equal(end[~at_end], ((tt - ts) >= run_time)[~at_end])
    ((name, handler, slipped),) = exp.FAILURES
    assert (name, handler) == ("slipped", "abort")
    np.testing.assert_array_equal(slipped(s, p, tt, ts)[~near_slip], (dist_cm > 50.0)[~near_slip])
    assert exp.informative(s, p, tt, ts).all()
    assert exp.PERTURB == {} and exp.MAX_ATTEMPTS == 3


def test_collect_plan(spin: dict[str, ModuleType]) -> None:
    exp, dists = spin["experience_spin_experience"], spin["distributions"]
    p = exp.params_from_mapping(dists.paired_spins())
    go_to, drive, wait = exp.PLAN.children
    assert (go_to.op, drive.op, wait.op) == ("go_to", "drive", "wait")
    assert go_to.tolerance == 0.02  # 2 cm
    pose = {var: fn(p) for var, fn in go_to.bindings}
    np.testing.assert_array_equal(pose["heading"], np.full(5, 0.5))
    commands = {var: fn(p) for var, fn in drive.bindings}
    np.testing.assert_array_equal(commands["cmd_speed"], np.zeros(5))
    np.testing.assert_array_equal(commands["cmd_turn"], p.spin)
    assert wait.duration is not None
    np.testing.assert_allclose(wait.duration(p), p.run_time + 1.0)


def test_task(spin: dict[str, ModuleType]) -> None:
    state, tasks = spin["state"], spin["tasks"]
    task = tasks.TASKS["face_heading"]
    heading = np.array([0.0, 0.04, -0.06, 2 * np.pi + 0.01])
    s = state.state_from_mapping({n: np.zeros(4) for n in state.VARIABLES} | {"heading": heading})
    g = task.goal_type(heading_goal=np.zeros(4))
    facing = dict(task.success)["facing"](s, g, np.zeros(4), np.zeros(4))
    np.testing.assert_array_equal(facing, [True, True, False, True])
    slow = dict(task.failure)["too_slow"](s, g, np.array([0.0, 10.0, 10.5, 11.0]), np.zeros(4))
    np.testing.assert_array_equal(slow, [False, False, True, True])
