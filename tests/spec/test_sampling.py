"""draw_tasks: reproducible test tasks, their ranges, expressions, `require` and errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpllearn.spec.expr import Expr, parse_expr
from rpllearn.spec.sampling import MAX_ROUNDS, Draw, DrawError, Target, TaskDraw, draw_tasks

SETTABLE = ["x", "y", "theta", "v_trans", "v_rot"]
TARGETS: list[Target] = ["draw", "initial", "goal"]


def _uniform(name: str, lo: float, hi: float, target: Target = "draw") -> Draw:
    return Draw(name, target, "uniform", (lo, hi), where=("evaluation", target, name))


def _expr(name: str, source: str, target: Target = "draw") -> Draw:
    return Draw(name, target, "expr", (), parse_expr(source), ("evaluation", target, name))


def _require(source: str, j: int = 0) -> tuple[Expr, tuple[str | int, ...]]:
    return parse_expr(source), ("evaluation", "require", j)


# The agilo draws (SI): a distance and a bearing, the start pose, the goal pose.
AGILO = [
    _uniform("distance", 1.5, 5.0),
    _uniform("bearing", -math.pi, math.pi),
    _uniform("x", -5.0, 5.0, "initial"),
    _uniform("y", -3.0, 3.0, "initial"),
    _uniform("theta", -math.pi, math.pi, "initial"),
    _expr("x_goal", "initial(x) + distance * cos(bearing)", "goal"),
    _expr("y_goal", "initial(y) + distance * sin(bearing)", "goal"),
    _uniform("theta_goal", -math.pi, math.pi, "goal"),
]
AGILO_REQUIRE = [_require("abs(x_goal) <= 5 m and abs(y_goal) <= 3 m")]


def _bytes(tasks: TaskDraw) -> dict[str, dict[str, bytes]]:
    return {
        part: {k: np.ascontiguousarray(v).tobytes() for k, v in getattr(tasks, part).items()}
        for part in ("aux", "initial", "goal")
    }


def _agilo(n: int = 100, seed: int = 0) -> TaskDraw:
    return draw_tasks(AGILO, AGILO_REQUIRE, n, seed, settable=SETTABLE)


# --- reproducibility --------------------------------------------------------------------


def test_same_seed_same_bytes() -> None:
    a, b = _agilo(seed=7), _agilo(seed=7)
    assert a.n == b.n == 100
    assert _bytes(a) == _bytes(b)


def test_another_seed_other_tasks() -> None:
    a, b = _agilo(seed=0), _agilo(seed=1)
    for part in ("aux", "initial", "goal"):
        for name, values in getattr(a, part).items():
            if name in ("v_trans", "v_rot"):  # not drawn: 0 for every seed
                continue
            assert not np.array_equal(values, getattr(b, part)[name]), (part, name)


def test_global_random_state_does_not_matter() -> None:
    np.random.seed(1)
    a = _agilo(seed=3)
    np.random.seed(2)
    np.random.random(10)
    assert _bytes(_agilo(seed=3)) == _bytes(a)


def test_n_must_be_positive() -> None:
    with pytest.raises(ValueError, match="n must be >= 1"):
        draw_tasks(AGILO, [], 0, 0)


# --- values -----------------------------------------------------------------------------


def test_arrays_have_one_value_per_task() -> None:
    tasks = _agilo(n=37)
    assert set(tasks.aux) == {"distance", "bearing"}
    assert set(tasks.initial) == set(SETTABLE)
    assert set(tasks.goal) == {"x_goal", "y_goal", "theta_goal"}
    for part in (tasks.aux, tasks.initial, tasks.goal):
        for values in part.values():
            assert values.shape == (37,)
            assert values.dtype == np.float64


def test_uniform_values_inside_their_range() -> None:
    draws = [_uniform("a", -2.0, 3.0), _uniform("x", 0.25, 0.5, "initial")]
    tasks = draw_tasks(draws, [], 2000, 5, settable=["x"])
    a, x = tasks.aux["a"], tasks.initial["x"]
    assert ((a >= -2.0) & (a <= 3.0)).all()
    assert ((x >= 0.25) & (x <= 0.5)).all()
    # uniform, not a constant or a corner of the range
    assert a.min() < -1.5 and a.max() > 2.5
    assert abs(a.mean() - 0.5) < 0.2


def test_normal_values_have_their_mean_and_sd() -> None:
    draws = [Draw("noise", "draw", "normal", (2.0, 0.5))]
    values = draw_tasks(draws, [], 5000, 0).aux["noise"]
    assert abs(values.mean() - 2.0) < 0.05
    assert abs(values.std() - 0.5) < 0.05


def test_choice_values_from_the_list() -> None:
    choices = (-1.5, 0.0, 2.25)
    draws = [Draw("v_trans", "initial", "choice", choices)]
    values = draw_tasks(draws, [], 300, 2, settable=SETTABLE).initial["v_trans"]
    assert set(values.tolist()) == set(choices)


def test_a_choice_of_one_is_that_value() -> None:
    draws = [Draw("c", "draw", "choice", (0.75,))]
    assert (draw_tasks(draws, [], 10, 0).aux["c"] == 0.75).all()


def test_expression_reads_earlier_draws_and_initial_values() -> None:
    tasks = _agilo(n=200, seed=4)
    d, b = tasks.aux["distance"], tasks.aux["bearing"]
    x0, y0 = tasks.initial["x"], tasks.initial["y"]
    np.testing.assert_allclose(tasks.goal["x_goal"], x0 + d * np.cos(b), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tasks.goal["y_goal"], y0 + d * np.sin(b), rtol=0, atol=1e-12)


def test_expressions_are_interpreted_in_si() -> None:
    draws = [
        _uniform("x", -1.0, 1.0, "initial"),
        # 50 cm and 90 deg are 0.5 m and pi/2 rad
        _expr("x_goal", "initial(x) + 50 cm", "goal"),
        _expr("theta_goal", "90 deg + initial(theta)", "goal"),
        _expr("speed", "36 km/h"),
    ]
    tasks = draw_tasks(draws, [], 20, 0, settable=SETTABLE)
    np.testing.assert_allclose(tasks.goal["x_goal"], tasks.initial["x"] + 0.5)
    np.testing.assert_allclose(tasks.goal["theta_goal"], math.pi / 2)
    np.testing.assert_allclose(tasks.aux["speed"], 10.0)


def test_expression_reads_the_constants() -> None:
    draws = [_expr("half", "max_speed / 2")]
    tasks = draw_tasks(draws, [], 4, 0, constants={"max_speed": 1.2})
    np.testing.assert_allclose(tasks.aux["half"], 0.6)


def test_an_initial_expression_reads_an_earlier_initial_value() -> None:
    draws = [_uniform("x", -1.0, 1.0, "initial"), _expr("y", "2 * initial(x)", "initial")]
    tasks = draw_tasks(draws, [], 50, 3, settable=SETTABLE)
    np.testing.assert_allclose(tasks.initial["y"], 2 * tasks.initial["x"])


def test_settable_variables_not_drawn_start_at_zero() -> None:
    draws = [_uniform("x", -1.0, 1.0, "initial"), _expr("g", "initial(v_rot) + initial(y)")]
    tasks = draw_tasks(draws, [], 25, 0, settable=SETTABLE)
    for name in ("y", "theta", "v_trans", "v_rot"):
        assert tasks.initial[name].shape == (25,)
        assert (tasks.initial[name] == 0).all(), name
    assert (tasks.aux["g"] == 0).all()
    assert (tasks.initial["x"] != 0).all()


def test_no_settable_variables_means_only_drawn_ones() -> None:
    tasks = draw_tasks([_uniform("x", -1.0, 1.0, "initial")], [], 5, 0)
    assert set(tasks.initial) == {"x"}


# --- require ----------------------------------------------------------------------------


def test_tasks_missing_a_require_are_drawn_anew() -> None:
    draws = [_uniform("a", 0.0, 1.0), _uniform("b", 0.0, 1.0)]
    free = draw_tasks(draws, [], 300, 11)
    kept = draw_tasks(draws, [_require("a > 0.9")], 300, 11)
    a, b = kept.aux["a"], kept.aux["b"]
    assert (a > 0.9).all()
    # the first round is the unconstrained draw: the tasks that met the condition keep it
    met = free.aux["a"] > 0.9
    assert 0 < met.sum() < 300
    np.testing.assert_array_equal(a[met], free.aux["a"][met])
    np.testing.assert_array_equal(b[met], free.aux["b"][met])
    # ... and the others are drawn anew, every value of them
    assert (a[~met] != free.aux["a"][~met]).all()
    assert (b[~met] != free.aux["b"][~met]).all()


def test_every_agilo_task_meets_its_require() -> None:
    tasks = _agilo(n=500, seed=9)
    assert (np.abs(tasks.goal["x_goal"]) <= 5.0).all()
    assert (np.abs(tasks.goal["y_goal"]) <= 3.0).all()
    # drawn anew as a whole: each goal still follows from its own start, distance and bearing
    d, b = tasks.aux["distance"], tasks.aux["bearing"]
    np.testing.assert_allclose(tasks.goal["x_goal"], tasks.initial["x"] + d * np.cos(b))


def test_every_condition_is_required() -> None:
    draws = [_uniform("a", 0.0, 1.0), _uniform("b", 0.0, 1.0)]
    tasks = draw_tasks(draws, [_require("a > 0.5"), _require("b < 0.5", 1)], 200, 0)
    assert (tasks.aux["a"] > 0.5).all()
    assert (tasks.aux["b"] < 0.5).all()


def test_require_reads_initial_values() -> None:
    draws = [_uniform("x", -1.0, 1.0, "initial")]
    tasks = draw_tasks(draws, [_require("initial(x) >= 0 m")], 100, 0, settable=SETTABLE)
    assert (tasks.initial["x"] >= 0).all()


def test_an_unmeetable_require_names_its_condition() -> None:
    require = [_require("a >= 0"), _require("a > 2", 1), _require("a < 5", 2)]
    with pytest.raises(DrawError) as info:
        draw_tasks([_uniform("a", 0.0, 1.0)], require, 10, 0)
    assert info.value.where == ("evaluation", "require", 1)
    assert info.value.message.startswith(
        f"only 0 of 10 test tasks meet the required conditions after {MAX_ROUNDS} rounds"
    )


def test_a_rarely_met_require_names_the_condition_most_tasks_miss() -> None:
    # a > 0.9999 almost never holds; b > 0.5 half the time
    require = [_require("b > 0.5"), _require("a > 0.99999", 1)]
    draws = [_uniform("a", 0.0, 1.0), _uniform("b", 0.0, 1.0)]
    with pytest.raises(DrawError) as info:
        draw_tasks(draws, require, 200, 0)
    assert info.value.where == ("evaluation", "require", 1)


# --- values that are not finite -----------------------------------------------------------


def test_a_non_finite_expression_names_the_draw() -> None:
    draws = [_uniform("a", 0.0, 1.0), _expr("root", "sqrt(-1)")]
    with pytest.raises(DrawError) as info:
        draw_tasks(draws, [], 5, 0)
    assert info.value.where == ("evaluation", "draw", "root")
    assert "'root'" in info.value.message
    assert "not finite" in info.value.message


def test_non_finite_for_some_tasks_only() -> None:
    draws = [_uniform("a", -1.0, 1.0), _expr("x_goal", "sqrt(a) * 1 m", "goal")]
    with pytest.raises(DrawError) as info:
        draw_tasks(draws, [], 50, 0)
    assert info.value.where == ("evaluation", "goal", "x_goal")
    assert "'x_goal'" in info.value.message


def test_a_division_by_zero_is_not_finite() -> None:
    draws = [_expr("inverse", "1 / initial(v_trans)")]
    with pytest.raises(DrawError) as info:
        draw_tasks(draws, [], 3, 0, settable=SETTABLE)
    assert info.value.where == ("evaluation", "draw", "inverse")


# --- property ---------------------------------------------------------------------------

_bound = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
_bounds = st.tuples(_bound, _bound).filter(lambda b: b[0] < b[1])


@settings(max_examples=60, deadline=None)
@given(
    bounds=st.lists(_bounds, min_size=1, max_size=4),
    targets=st.lists(st.sampled_from(TARGETS), min_size=4, max_size=4),
    n=st.integers(1, 200),
    seed=st.integers(0, 2**32 - 1),
)
def test_uniform_draws_stay_inside_and_depend_only_on_draws_n_seed(
    bounds: list[tuple[float, float]], targets: list[Target], n: int, seed: int
) -> None:
    draws = [_uniform(f"v{i}", lo, hi, targets[i]) for i, (lo, hi) in enumerate(bounds)]
    tasks = draw_tasks(draws, [], n, seed)
    for d in draws:
        table = {"draw": tasks.aux, "initial": tasks.initial, "goal": tasks.goal}[d.target]
        values = table[d.name]
        assert values.shape == (n,)
        lo, hi = d.values
        assert ((values >= lo) & (values <= hi)).all(), (d.name, lo, hi)
    # Nothing else matters: not the global generator, not unread constants, not a draw
    # before it of the same arguments; copies of the draws give the same bytes.
    np.random.seed(seed % 1000)
    draw_tasks(draws, [], n, seed + 1)
    copies = [Draw(d.name, d.target, d.kind, tuple(d.values), None, d.where) for d in draws]
    again = draw_tasks(copies, [], n, seed, constants={"unused": 3.0})
    assert _bytes(again) == _bytes(tasks)
