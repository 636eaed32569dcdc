"""Tests of the routines of control tasks: the programmed ones, expressions and sequences."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from rpllearn import catalog
from rpllearn.control.base import Commands, Roles, Routine
from rpllearn.control.bezier import BezierRoutine
from rpllearn.control.routines import (
    PROGRAMMED,
    ExpressionRoutine,
    LearnedApproach,
    ProgrammedContext,
    PurePursuitRoutine,
    SequenceRoutine,
    TurnRoutine,
)
from rpllearn.runtime.steering import pure_pursuit

Arr = NDArray[np.float64]
Mask = NDArray[np.bool_]

ROLES = Roles(
    state={"x": "x", "y": "y", "theta": "theta", "v": "v", "omega": "omega"},
    commands={"cmd_v": "c_v", "cmd_omega": "c_w"},
)


@dataclass(frozen=True)
class S:
    """A stand-in for a plan's generated State."""

    x: Arr
    y: Arr
    theta: Arr
    v: Arr
    omega: Arr


@dataclass(frozen=True)
class G:
    """A stand-in for a task's goal: a pose."""

    gx: Arr
    gy: Arr
    gth: Arr


@dataclass(frozen=True)
class Point:
    """A stand-in for a subtask's goal: a point."""

    px: Arr
    py: Arr


GOAL_FIELDS = {"x": "gx", "y": "gy", "theta": "gth"}
POINT_FIELDS = {"x": "px", "y": "py"}


def goal_of(g: Any, role: str) -> Arr:
    value: Arr = getattr(g, GOAL_FIELDS[role])
    return value


def point_of(g: Any, role: str) -> Arr:
    value: Arr = getattr(g, POINT_FIELDS[role])
    return value


def _arr(values: Any, n: int) -> Arr:
    return np.broadcast_to(np.asarray(values, np.float64), (n,)).copy()


def state(
    n: int, x: Any = 0.0, y: Any = 0.0, theta: Any = 0.0, v: Any = 0.0, omega: Any = 0.0
) -> S:
    return S(*(_arr(a, n) for a in (x, y, theta, v, omega)))


def goal(n: int, gx: Any = 0.0, gy: Any = 0.0, gth: Any = 0.0) -> G:
    return G(*(_arr(a, n) for a in (gx, gy, gth)))


def _context(name: str, n: int) -> ProgrammedContext:
    decl = catalog.PROGRAMMED_ROUTINES[name]
    if not decl.calls_subtask:
        return ProgrammedContext(n, ROLES, goal_of, decl.defaults())
    sub = PurePursuitRoutine(
        ProgrammedContext(
            n, ROLES, point_of, catalog.PROGRAMMED_ROUTINES["pure_pursuit"].defaults()
        )
    )
    return ProgrammedContext(n, ROLES, goal_of, decl.defaults(), sub, Point)


# -- the registry ---------------------------------------------------------------------------


def test_registry_covers_exactly_the_catalog() -> None:
    assert set(PROGRAMMED) == set(catalog.PROGRAMMED_ROUTINES)


@pytest.mark.parametrize("name", sorted(catalog.PROGRAMMED_ROUTINES))
def test_catalog_defaults_are_accepted(name: str) -> None:
    n = 3
    decl = catalog.PROGRAMMED_ROUTINES[name]
    routine = PROGRAMMED[name](_context(name, n))
    s = state(n, x=[0.0, 1.0, -1.0], y=[0.0, 0.5, 2.0], theta=[0.0, 1.0, -2.0])
    g = goal(n, gx=[2.0, -1.0, 1.0], gy=[1.0, 0.0, -1.0], gth=[0.5, -1.0, 3.0])
    t = np.zeros(n)
    routine.start(np.ones(n, bool), s, g, t)
    commands = routine.step(s, g, t)
    assert commands
    assert set(commands) <= {"c_v", "c_w"}
    for value in commands.values():
        value = np.asarray(value)
        assert value.shape == (n,)
        assert np.isfinite(value).all()
    # Every lane is a fair way from its goal pose: it is told to do something.
    assert (np.abs(commands["c_w"]) + np.abs(commands.get("c_v", 0.0)) > 0).all()
    done = np.asarray(routine.finished(s, g, t))
    assert done.shape == (n,) and done.dtype == np.bool_
    if not decl.finishes:
        assert not done.any()
    curves = routine.curves()
    assert curves is None or curves.shape[:1] == (n,)


def test_catalog_declares_what_the_implementations_read() -> None:
    # An implementation reading a parameter the catalog does not declare fails with KeyError;
    # one not accepting a declared parameter with TypeError. Both with a parameter dropped.
    for name in catalog.PROGRAMMED_ROUTINES:
        for p in catalog.PROGRAMMED_ROUTINES[name].parameters:
            ctx = _context(name, 2)
            params = {k: v for k, v in ctx.params.items() if k != p.name}
            short = ProgrammedContext(2, ROLES, goal_of, params, ctx.subroutine, ctx.subgoal)
            s, g, t = state(2, theta=[0.0, 0.0]), goal(2, 1.0, 1.0, 1.0), np.zeros(2)
            with pytest.raises((KeyError, TypeError)):
                r = PROGRAMMED[name](short)
                r.start(np.ones(2, bool), s, g, t)
                r.step(s, g, t)
                r.finished(s, g, t)


def test_bezier_is_built_around_the_subroutine() -> None:
    n = 2
    ctx = _context("bezier", n)
    routine = PROGRAMMED["bezier"](ctx)
    assert isinstance(routine, BezierRoutine)
    assert routine.sub is ctx.subroutine
    s = state(n, x=[0.0, 0.0], y=[0.0, 1.0])
    g = goal(n, gx=[3.0, 3.0], gy=[0.0, 1.0], gth=[0.0, 0.0])
    t = np.zeros(n)
    routine.start(np.ones(n, bool), s, g, t)
    curves = routine.curves()
    assert curves is not None
    np.testing.assert_allclose(curves[:, 0], [[0.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(curves[:, -1], [[3.0, 0.0], [3.0, 1.0]])
    # On straight curves straight ahead: drive forward without turning.
    commands = routine.step(s, g, t)
    assert (commands["c_v"] > 0).all()
    np.testing.assert_allclose(commands["c_w"], 0.0, atol=1e-9)


def test_pure_pursuit_routine_is_the_pursuit_law() -> None:
    n = 4
    ctx = _context("pure_pursuit", n)
    routine = PurePursuitRoutine(ctx)
    rng = np.random.default_rng(0)
    s = state(n, *rng.uniform(-2, 2, (3, n)))
    g = goal(n, *rng.uniform(-2, 2, (2, n)))
    commands = routine.step(s, g, np.zeros(n))
    v, w = pure_pursuit(s.x, s.y, s.theta, g.gx, g.gy, **ctx.params)
    np.testing.assert_array_equal(commands["c_v"], v)
    np.testing.assert_array_equal(commands["c_w"], w)
    # A project without a rotation command gets only the translation.
    only_v = Roles(state=ROLES.state, commands={"cmd_v": "c_v"})
    ctx2 = ProgrammedContext(n, only_v, goal_of, ctx.params)
    assert set(PurePursuitRoutine(ctx2).step(s, g, np.zeros(n))) == {"c_v"}


# -- turn -----------------------------------------------------------------------------------


def _turn(n: int, roles: Roles = ROLES) -> TurnRoutine:
    return TurnRoutine(
        ProgrammedContext(n, roles, goal_of, catalog.PROGRAMMED_ROUTINES["turn"].defaults())
    )


def test_turn_turns_the_short_way_without_translating() -> None:
    theta = [0.0, 0.0, 3.0, -3.0, 1.0, 0.5]
    target = [1.0, -0.5, -3.0, 3.0, 1.0 - 2 * math.pi + 0.2, 0.5 + 3.0]
    n = len(theta)
    routine = _turn(n)
    commands = routine.step(state(n, theta=theta), goal(n, gth=target), np.zeros(n))
    np.testing.assert_array_equal(commands["c_v"], 0.0)
    w = commands["c_w"]
    # Left, right, left across +pi, right across -pi, left by 0.2, left by 3.0 (clipped).
    assert (np.sign(w) == [1, -1, 1, -1, 1, 1]).all()
    p = catalog.PROGRAMMED_ROUTINES["turn"].defaults()
    assert w[2] == pytest.approx(p["gain"] * (2 * math.pi - 6.0))
    assert w[4] == pytest.approx(p["gain"] * 0.2)
    assert w[5] == pytest.approx(p["max_rate"])
    assert (np.abs(w) <= p["max_rate"]).all()


def test_turn_is_finished_only_within_tolerance_and_nearly_at_rest() -> None:
    tol = catalog.PROGRAMMED_ROUTINES["turn"].defaults()["tolerance"]
    theta = [0.0, 0.0, 0.0, 0.0, math.pi - 0.25 * tol, 0.0]
    target = [0.5 * tol, 0.5 * tol, 2.0 * tol, -0.9 * tol, -math.pi + 0.25 * tol, 0.0]
    omega = [0.0, 0.5, 0.0, 0.01, 0.0, -0.2]
    n = len(theta)
    done = _turn(n).finished(state(n, theta=theta, omega=omega), goal(n, gth=target), np.zeros(n))
    np.testing.assert_array_equal(done, [True, False, False, True, True, False])


def test_turn_without_an_omega_role_finishes_on_the_heading_alone() -> None:
    roles = Roles(
        state={"x": "x", "y": "y", "theta": "theta"}, commands={"cmd_v": "c_v", "cmd_omega": "c_w"}
    )
    n = 2
    s = state(2, theta=[0.0, 0.0], omega=[1.0, 1.0])
    done = _turn(n, roles).finished(s, goal(2, gth=[0.001, 0.5]), np.zeros(n))
    np.testing.assert_array_equal(done, [True, False])


# -- expressions ----------------------------------------------------------------------------


def test_expression_routine_returns_its_outputs() -> None:
    n = 3
    seen: list[tuple[Any, Any, Arr, Arr]] = []

    def c_v(s: S, g: G, t: Arr, zero: Arr) -> Arr:
        seen.append((s, g, t, zero))
        return 2.0 * s.x + t

    def c_w(s: S, g: G, t: Arr, zero: Arr) -> Arr:
        return g.gth - s.theta + zero

    routine = ExpressionRoutine([("c_v", c_v), ("c_w", c_w)])
    s = state(n, x=[1.0, 2.0, 3.0], theta=[0.1, 0.2, 0.3])
    g = goal(n, gth=[1.0, 1.0, 1.0])
    t = np.array([0.0, 0.5, 1.0])
    commands = routine.step(s, g, t)
    assert set(commands) == {"c_v", "c_w"}
    np.testing.assert_allclose(commands["c_v"], [2.0, 4.5, 7.0])
    np.testing.assert_allclose(commands["c_w"], [0.9, 0.8, 0.7])
    assert all(v.dtype == np.float64 for v in commands.values())
    # Called with the state, the goal, the time and a zero array of the lanes' shape.
    ((s1, g1, t1, zero),) = seen
    assert s1 is s and g1 is g and t1 is t
    np.testing.assert_array_equal(zero, np.zeros(n))
    assert not routine.finished(s, g, t).any()
    assert routine.curves() is None


# -- sequences ------------------------------------------------------------------------------


@dataclass
class Scripted:
    """A routine whose commands are constants and whose `finished` is set by the test; it
    records the lanes it was started on."""

    commands: dict[str, float]
    done: Mask
    starts: list[Mask] = field(default_factory=list)

    def start(self, mask: Mask, s: Any, g: Any, t: Arr) -> None:
        self.starts.append(np.array(mask, copy=True))

    def step(self, s: Any, g: Any, t: Arr) -> Commands:
        return {k: np.full(t.shape, v) for k, v in self.commands.items()}

    def finished(self, s: Any, g: Any, t: Arr) -> Mask:
        return self.done.copy()

    def curves(self) -> NDArray[np.float64] | None:
        return None


def _x_above(limit: float) -> Callable[..., Mask]:
    def until(s: S, g: G, t: Arr, zero: Arr) -> Mask:
        out: Mask = s.x + zero > limit
        return out

    return until


def test_sequence_moves_lanes_on_when_until_holds_or_the_step_is_finished() -> None:
    n = 4
    a = Scripted({"c_v": 1.0}, np.array([False, False, True, False]))
    b = Scripted({"c_v": 2.0, "c_w": 0.5}, np.zeros(n, bool))
    c = Scripted({"c_w": -1.0}, np.zeros(n, bool))
    seq = SequenceRoutine(n, [(a, _x_above(0.5)), (b, None), (c, None)])
    s = state(n, x=[0.0, 1.0, 0.0, 0.0])
    g, t = goal(n), np.zeros(n)
    seq.start(np.ones(n, bool), s, g, t)
    assert len(a.starts) == 1 and a.starts[0].all()
    # Lane 1: until holds; lane 2: a is finished; lanes 0 and 3 stay.
    commands = seq.step(s, g, t)
    np.testing.assert_array_equal(seq.current, [0, 1, 1, 0])
    assert len(b.starts) == 1
    np.testing.assert_array_equal(b.starts[0], [False, True, True, False])
    assert c.starts == []
    # Each lane commanded by its own step; a command a step does not give is 0.
    np.testing.assert_array_equal(commands["c_v"], [1.0, 2.0, 2.0, 1.0])
    np.testing.assert_array_equal(commands["c_w"], [0.0, 0.5, 0.5, 0.0])
    # Nothing holds: nobody moves, nothing is started.
    seq.step(state(n), g, t)
    np.testing.assert_array_equal(seq.current, [0, 1, 1, 0])
    assert len(b.starts) == 1 and c.starts == []
    # b finishes on lane 2 (and on lane 3, which is not on b: it must not move).
    b.done = np.array([False, False, True, True])
    commands = seq.step(state(n), g, t)
    np.testing.assert_array_equal(seq.current, [0, 1, 2, 0])
    assert len(c.starts) == 1
    np.testing.assert_array_equal(c.starts[0], [False, False, True, False])
    np.testing.assert_array_equal(commands["c_v"], [1.0, 2.0, 0.0, 1.0])
    np.testing.assert_array_equal(commands["c_w"], [0.0, 0.5, -1.0, 0.0])


def test_sequence_may_pass_several_steps_in_one_cycle() -> None:
    n = 2
    a = Scripted({"c_v": 1.0}, np.array([True, False]))
    b = Scripted({"c_v": 2.0}, np.array([True, True]))
    c = Scripted({"c_v": 3.0}, np.zeros(n, bool))
    seq = SequenceRoutine(n, [(a, None), (b, None), (c, None)])
    s, g, t = state(n), goal(n), np.zeros(n)
    seq.start(np.ones(n, bool), s, g, t)
    commands = seq.step(s, g, t)
    np.testing.assert_array_equal(seq.current, [2, 0])
    np.testing.assert_array_equal(b.starts[0], [True, False])
    np.testing.assert_array_equal(c.starts[0], [True, False])
    np.testing.assert_array_equal(commands["c_v"], [3.0, 1.0])


def test_sequence_finished_is_the_last_steps() -> None:
    n = 3
    a = Scripted({"c_v": 1.0}, np.array([True, False, False]))
    b = Scripted({"c_v": 2.0}, np.array([True, True, True]))  # done on every lane
    seq = SequenceRoutine(n, [(a, None), (b, None)])
    s, g, t = state(n), goal(n), np.zeros(n)
    seq.start(np.ones(n, bool), s, g, t)
    # Before any step no lane is on the last step: not finished, although b says done.
    assert not seq.finished(s, g, t).any()
    seq.step(s, g, t)
    np.testing.assert_array_equal(seq.finished(s, g, t), [True, False, False])
    b.done = np.array([False, True, True])
    np.testing.assert_array_equal(seq.finished(s, g, t), [False, False, False])


def test_sequence_restart_of_some_lanes() -> None:
    n = 3
    a = Scripted({"c_v": 1.0}, np.ones(n, bool))
    b = Scripted({"c_v": 2.0}, np.zeros(n, bool))
    seq = SequenceRoutine(n, [(a, None), (b, None)])
    s, g, t = state(n), goal(n), np.zeros(n)
    seq.start(np.ones(n, bool), s, g, t)
    seq.step(s, g, t)
    np.testing.assert_array_equal(seq.current, [1, 1, 1])
    mask = np.array([False, True, False])
    seq.start(mask, s, g, t)
    np.testing.assert_array_equal(seq.current, [1, 0, 1])
    np.testing.assert_array_equal(a.starts[-1], mask)


def test_sequence_of_turn_then_expression() -> None:
    n = 2
    turn = _turn(n)
    drive = ExpressionRoutine([("c_v", lambda s, g, t, zero: zero + 0.7)])
    seq = SequenceRoutine(n, [(turn, None), (drive, None)])
    g, t = goal(n, gth=[0.0, 1.0]), np.zeros(n)
    s = state(n, theta=[0.0, 0.0])
    seq.start(np.ones(n, bool), s, g, t)
    commands = seq.step(s, g, t)
    # Lane 0 is at its heading: it drives; lane 1 turns on the spot.
    np.testing.assert_array_equal(seq.current, [1, 0])
    np.testing.assert_allclose(commands["c_v"], [0.7, 0.0])
    assert commands["c_w"][0] == 0.0 and commands["c_w"][1] > 0.0


# -- learned --------------------------------------------------------------------------------


def test_learned_approach_sees_the_goal_and_clips_to_the_bounds() -> None:
    n = 3

    def inputs(s: S, reached: S) -> tuple[Arr, Mask]:
        return np.stack([reached.x - s.x, reached.y - s.y], axis=1), np.ones(n, bool)

    def outputs(y: Arr, mask: Mask) -> dict[str, Arr]:
        return {"c_v": y[:, 0], "c_w": y[:, 1]}

    routine: Routine = LearnedApproach(
        goal_binds=[("px", "x"), ("py", "y")],
        state_from_mapping=lambda m: S(**m),
        variables=("x", "y", "theta", "v", "omega"),
        inputs=inputs,
        outputs=outputs,
        predict=lambda x: 2.0 * x,
        bounds={"c_v": (-1.0, 1.0)},
    )
    s = state(n, x=[0.0, 1.0, 0.0], y=[0.0, 0.0, 1.0])
    g = Point(np.array([0.2, 3.0, -2.0]), np.array([0.1, 0.0, 1.0]))
    commands = routine.step(s, g, np.zeros(n))
    np.testing.assert_allclose(commands["c_v"], [0.4, 1.0, -1.0])
    np.testing.assert_allclose(commands["c_w"], [0.2, 0.0, 0.0])
    assert not routine.finished(s, g, np.zeros(n)).any()


def test_the_robot_limits_of_generated_code_are_the_catalogs() -> None:
    import dataclasses

    from rpllearn.planlib import RobotLimits

    assert [f.name for f in dataclasses.fields(RobotLimits)] == [
        lim.name for lim in catalog.ROBOT_LIMITS
    ]


def test_an_expression_routine_clips_its_commands_into_their_declared_bounds() -> None:
    def accel(s: Any, g: Any, t: np.ndarray, t_start: np.ndarray) -> np.ndarray:
        return np.array([-7.4, 0.5, 3.0])

    def turn(s: Any, g: Any, t: np.ndarray, t_start: np.ndarray) -> np.ndarray:
        return np.array([9.0, -9.0, 0.0])

    routine = ExpressionRoutine((("acc", accel), ("turn", turn)), {"acc": (-1.2, 1.2)})
    out = routine.step(None, None, np.zeros(3))
    assert out["acc"].tolist() == [-1.2, 0.5, 1.2]
    assert out["turn"].tolist() == [9.0, -9.0, 0.0]  # declared without bounds: as computed
