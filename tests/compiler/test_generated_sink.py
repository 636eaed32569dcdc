"""The kitchen-sink project: every construct of the spec language, compiled and used.

Each generated function is checked against the expression interpreter
(`rpllearn.spec.expr.evaluate`), which works from the spec's source text independently of
the templates.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

from rpllearn.compiler.pipeline import Compiled
from rpllearn.spec.expr import evaluate, parse_expr

Arr = NDArray[np.float64]
SETTINGS = settings(max_examples=40, deadline=None)
TOL = {"rtol": 1e-12, "atol": 1e-12}


@st.composite
def si_values(draw: st.DrawFn, names: tuple[str, ...]) -> dict[str, Arr]:
    n = draw(st.integers(1, 5))
    return {name: draw(hnp.arrays(np.float64, n, elements=st.floats(-7.0, 7.0))) for name in names}


VARS = ("x", "y", "yaw", "v", "w", "ball_x", "cv", "cw")


@SETTINGS
@given(si_values(VARS), si_values(VARS), st.floats(0, 9), st.floats(0, 9))
def test_features_and_abstractions_match_the_interpreter(
    sink: dict[str, ModuleType],
    packages: dict[str, Compiled],
    now: dict[str, Arr],
    start: dict[str, Arr],
    t: float,
    t0: float,
) -> None:
    state, features = sink["state"], sink["features"]
    exp = sink["experience_sink_experience"]
    ir = packages["kitchen_sink"].ir
    n = len(now["x"])
    start = {k: np.resize(v, n) for k, v in start.items()}
    s, s0 = state.state_from_mapping(now), state.state_from_mapping(start)
    tt, ts = np.full(n, t), np.full(n, t0)
    values: dict[str, Any] = {**now, "t": tt, "t_start": ts}
    initial: dict[str, Any] = {**start, "t": ts}
    with np.errstate(all="ignore"):
        f = features.sink_features(s, s0, tt, ts)
        for feat in ir.language("sink_features").features:
            expected = np.broadcast_to(evaluate(parse_expr(feat.expr.source), values, initial), n)
            np.testing.assert_allclose(getattr(f, feat.name), expected, **TOL, err_msg=feat.name)
            values[feat.name] = expected
        for ab in ir.experience_class("sink_experience").abstractions:
            got = exp.ABSTRACTIONS[ab.name](s, s0, tt, ts)
            assert list(got) == [e.name for e in ab.elements]
            mirrored = np.zeros(n, dtype=bool)
            if ab.reflect_when is not None:
                cond = evaluate(parse_expr(ab.reflect_when.source), values, initial)
                mirrored = np.broadcast_to(cond, n)
            for e in ab.elements:
                sign = np.where(mirrored & (e.name in ab.negate), -1.0, 1.0)
                np.testing.assert_allclose(
                    got[e.name], sign * values[e.name] / e.si_factor, **TOL, err_msg=e.name
                )


@SETTINGS
@given(si_values(VARS), st.floats(0, 9), st.data())
def test_conditions_match_the_interpreter(
    sink: dict[str, ModuleType],
    packages: dict[str, Compiled],
    now: dict[str, Arr],
    elapsed: float,
    data: st.DataObject,
) -> None:
    state, exp, tasks = sink["state"], sink["experience_sink_experience"], sink["tasks"]
    ir = packages["kitchen_sink"].ir
    n = len(now["x"])
    params = {
        name: data.draw(hnp.arrays(np.float64, n, elements=st.floats(-6, 6)))
        for name in exp.PARAMETERS
    }
    p = exp.params_from_mapping(params)
    s = state.state_from_mapping(now)
    ts = np.full(n, 2.0)
    tt = ts + elapsed
    values = {**now, **params, "t": tt, "t_start": ts}
    det = ir.experience_class("sink_experience").detect
    checks = [(exp.start, det.start), (exp.end, det.end), (exp.informative, det.informative)]
    checks += [(fn, f.when) for (_, _, fn), f in zip(exp.FAILURES, det.failures, strict=True)]
    for fn, cond in checks:
        assert cond is not None
        expected = np.broadcast_to(evaluate(parse_expr(cond.source), values), n)
        np.testing.assert_array_equal(fn(s, p, tt, ts), expected, err_msg=cond.source)
    assert [(name, handler) for name, handler, _ in exp.FAILURES] == [
        ("lost", "restart"),
        ("stalled", "abort"),
    ]
    task_ir = ir.task("reach")
    spec = tasks.TASKS["reach"]
    goal = {"x_goal": now["x"] + 0.05, "y_goal": now["y"] - 0.1}
    g = spec.goal_type(**goal)
    for (name, fn), (name_ir, cond) in zip(
        (*spec.success, *spec.failure), (*task_ir.success, *task_ir.failure), strict=True
    ):
        assert name == name_ir
        expected = np.broadcast_to(evaluate(parse_expr(cond.source), {**values, **goal}), n)
        np.testing.assert_array_equal(fn(s, g, tt, ts), expected, err_msg=cond.source)


def test_nested_plan_and_bindings(sink: dict[str, ModuleType]) -> None:
    exp, dists = sink["experience_sink_experience"], sink["distributions"]
    p = exp.params_from_mapping(dists.grid())
    go_to, inner = exp.PLAN.children
    assert go_to.op == "go_to" and inner.op == "seq"
    assert [c.op for c in inner.children] == ["drive", "wait", "drive", "wait"]
    drive, hold, stop, pause = inner.children
    cmds = dict((var, fn(p)) for var, fn in drive.bindings)
    np.testing.assert_allclose(cmds["cw"], p.turn * 0.5)
    np.testing.assert_array_equal(cmds["cv"], p.speed)
    np.testing.assert_array_equal(hold.duration(p), p.hold)
    np.testing.assert_array_equal(pause.duration(p), np.full(24, 0.1))
    assert all(fn(p).shape == (24,) for _, fn in stop.bindings)
    assert {"x0": 0.02, "yaw0": np.radians(1.0)} == exp.PERTURB
    assert exp.MAX_ATTEMPTS == 2


def test_abstraction_without_outputs(sink: dict[str, ModuleType]) -> None:
    state, exp = sink["state"], sink["experience_sink_experience"]
    now = state.state_from_mapping({n: np.zeros(3) for n in state.VARIABLES})
    goal = state.state_from_mapping(
        {n: np.zeros(3) for n in state.VARIABLES} | {"x": np.array([1.0, 2.0, 3.0])}
    )
    inputs, mask = exp.routine_inputs_tuple_only(now, goal)
    assert inputs.shape == (3, 6) and not mask.any()
    np.testing.assert_allclose(inputs[:, 0], [1.0, 2.0, 3.0])
    assert exp.routine_outputs_tuple_only(np.zeros((3, 0)), mask) == {}


@SETTINGS
@given(si_values(VARS), si_values(VARS), si_values(("x_goal", "y_goal")), st.floats(0, 9))
def test_routine_expressions_and_metrics_match_the_interpreter(
    sink: dict[str, ModuleType],
    packages: dict[str, Compiled],
    now: dict[str, Arr],
    start: dict[str, Arr],
    goal: dict[str, Arr],
    t: float,
) -> None:
    tasks, state = sink["tasks"], sink["state"]
    ir = packages["kitchen_sink"].ir
    task = ir.task("reach")
    spec = tasks.TASKS["reach"]
    n = len(now["x"])
    start = {k: np.resize(v, n) for k, v in start.items()}
    goal = {k: np.resize(v, n) for k, v in goal.items()}
    s, s0 = state.state_from_mapping(now), state.state_from_mapping(start)
    g = spec.goal_type(**goal)
    tt, ts = np.full(n, t), np.zeros(n)
    limits = dict(ir.robot.limits)
    values: dict[str, Any] = {**now, **goal, **limits, "t": tt, "t_start": ts}
    time_limit = 20.0
    with np.errstate(all="ignore"):
        # the expression routine, with its parameter
        proportional = task.routine("proportional")
        rspec = spec.routines[[r.name for r in task.routines].index("proportional")]
        params = dict(proportional.parameters_si)
        assert params == {"gain": 0.8}
        for (var, expr), (name, fn) in zip(proportional.outputs, rspec.outputs, strict=True):
            assert var == name
            expected = evaluate(parse_expr(expr.source), {**values, **params})
            np.testing.assert_allclose(fn(s, g, tt, ts), np.broadcast_to(expected, n), **TOL)
        # the sequence's first step ends by its own condition
        staged = spec.routines[[r.name for r in task.routines].index("staged")]
        until = task.routine("staged").steps[0].until
        assert until is not None and staged.steps[0].until is not None
        expected = np.broadcast_to(evaluate(parse_expr(until.source), values), n)
        np.testing.assert_array_equal(staged.steps[0].until(s, g, tt, ts), expected)
        assert staged.steps[1].until is None
        # metrics over the final state, the initial state and the robot's limits
        ev = task.evaluation
        assert ev is not None
        for metric, mspec in zip(ev.metrics, spec.metrics, strict=True):
            env = {**values, "time_limit": time_limit}
            expected = evaluate(parse_expr(metric.expr.source), env, start)
            got = mspec.value(s, s0, g, tt, ts, time_limit)
            np.testing.assert_allclose(got, np.broadcast_to(expected, n), **TOL)
            for part, fn in (
                (metric.on_failure, mspec.on_failure),
                (metric.lower_bound, mspec.lower_bound),
            ):
                assert (part is None) == (fn is None)
                if part is not None and fn is not None:
                    expected = evaluate(parse_expr(part.source), env, start)
                    got = fn(s, s0, g, tt, ts, time_limit)
                    np.testing.assert_allclose(got, np.broadcast_to(expected, n), **TOL)
