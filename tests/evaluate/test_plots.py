"""Tests of the evaluation figures: each explains itself (a legend entry for every kind of
mark, units on the axes, titles), panels share their ranges, error bars stay in range.

The figures are inspected as matplotlib objects before they are saved; synthetic courses
keep most tests fast, and two evaluations (agilo's baseline, the kick skill's) check the
figures a report draws from a spec.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.evaluate.episodes import SUCCEEDED, TIME_LIMIT, Episodes
from rpllearn.evaluate.plots import (
    Variable,
    courses_figure,
    distribution_figure,
    evaluation_figures,
    metric_floor,
    metrics_figure,
    save_figure,
    trajectories_figure,
)
from rpllearn.evaluate.run import EvalChoices, run_evaluation
from rpllearn.evaluate.stats import bounded_mean_interval, mean_interval
from rpllearn.spec.expr.parse import parse_expr

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.container import ErrorbarContainer

REPO = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

X, Y = Variable("x", "m"), Variable("y", "m")
THETA = Variable("theta", "deg", math.pi / 180.0, wraps=True)
V, OMEGA = Variable("v", "m/s"), Variable("omega", "deg/s", math.pi / 180.0)
BALL = (Variable("bx", "m"), Variable("by", "m"))


@pytest.fixture(autouse=True)
def _close_figures() -> Any:
    yield
    plt.close("all")


def _episodes(shift: float = 0.0, n: int = 4, steps: int = 40, curves: bool = True) -> Episodes:
    """Robots driving arcs from different starts (SI), the first lane stopping early and
    failing; `shift` moves every course, so that routines' panels differ in range."""
    t = np.arange(steps)[:, None] * 0.1
    lanes = np.arange(n)[None, :]
    omega = np.full((steps, n), 0.4) * np.where(lanes % 2, 1.0, -1.0)
    theta = (lanes * 2.0 + omega * t + math.pi) % (2 * math.pi) - math.pi
    v = np.full((steps, n), 0.5)
    x = shift + lanes + 0.5 * np.cumsum(np.cos(theta), axis=0) * 0.1
    y = lanes * 0.5 + 0.5 * np.cumsum(np.sin(theta), axis=0) * 0.1
    trace = {"x": x, "y": y, "theta": theta, "v": v, "omega": omega}
    trace |= {"bx": x + 0.4, "by": y.copy(), "cmd": v.copy()}
    for arr in trace.values():
        arr[steps // 2 :, 0] = np.nan  # the first lane finished early
    last = {k: np.where(np.isfinite(a[-1]), a[-1], a[steps // 2 - 1]) for k, a in trace.items()}
    outcome = np.full(n, SUCCEEDED, np.int8)
    outcome[0] = TIME_LIMIT
    ends = [(a[0], last[k]) for k, a in (("x", x), ("y", y))]
    path = np.stack([np.linspace(a, b, 30).T for a, b in ends], axis=-1)  # (n, 30, 2)
    return Episodes(
        outcome=outcome,
        t_end=np.full(n, steps * 0.1),
        initial={k: a[0].copy() for k, a in trace.items()},
        final=last,
        trace=trace,
        n_recorded=n,
        curves=path if curves else None,
        dt=0.1,
    )


def _legend_texts(fig: Any) -> list[str]:
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def _panels(fig: Any) -> list[Any]:
    """The figure's axes without its colour bar."""
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


# -- trajectories ---------------------------------------------------------------------------


def test_trajectories_have_a_key_for_every_mark_a_unit_on_the_colour_bar_and_one_range() -> None:
    results = {"near": _episodes(), "far": _episodes(shift=6.0)}
    goals = [(1.0, 2.0, 0.5), (2.0, 1.0, -1.0), (0.0, 0.0, 3.0), (3.0, 3.0, 0.0)]
    fig = trajectories_figure(
        results,
        xy=(X, Y),
        heading=THETA,
        velocity=(V, OMEGA),
        goals=goals,
        title="navigate: the first 4 of 100 test tasks",
    )
    texts = _legend_texts(fig)
    for kind in ("path the routine followed", "course (position)", "start pose", "end pose"):
        assert kind in texts
    assert "goal pose" in texts
    assert any(t.startswith("course every 2 cycles: a tick across the heading") for t in texts)
    assert "goal position" not in texts  # only the kinds drawn
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert [b.get_ylabel() for b in bars] == ["rotational velocity omega [deg/s]"]
    panels = _panels(fig)
    assert len(panels) == 2
    assert panels[0].get_xlim() == panels[1].get_xlim()
    assert panels[0].get_ylim() == panels[1].get_ylim()
    assert all(ax.get_aspect() == 1.0 for ax in panels)
    # the shared range holds both routines' courses
    lo, hi = panels[0].get_xlim()
    assert lo < 0.0 and hi > 6.0 + 3.0
    assert [ax.get_xlabel() for ax in panels] == ["x [m]", "x [m]"]
    assert panels[0].get_ylabel() == "y [m]"
    assert fig._suptitle.get_text() == "navigate: the first 4 of 100 test tasks"
    assert panels[0].get_title() == "near: 3 of the 4 shown succeeded"


def test_trajectories_show_the_declared_units_not_si() -> None:
    cm = (Variable("x", "cm", 0.01), Variable("y", "cm", 0.01))
    fig = trajectories_figure({"a": _episodes()}, xy=cm)
    (ax,) = _panels(fig)
    assert ax.get_xlabel() == "x [cm]"
    assert ax.get_xlim()[1] > 300.0  # lanes up to 3 m + the arc, in centimetres


@pytest.mark.parametrize(
    ("goals", "shown", "absent"),
    [
        ([(1.0, 1.0, None)] * 4, "goal position", "goal pose"),
        ([(None, None, 1.0)] * 4, "goal heading (drawn at the start)", "goal position"),
        ([], None, "goal pose"),
    ],
)
def test_trajectory_goals_have_the_key_of_their_kind(
    goals: list[Any], shown: str | None, absent: str
) -> None:
    fig = trajectories_figure({"a": _episodes()}, xy=(X, Y), heading=THETA, goals=goals)
    texts = _legend_texts(fig)
    if shown is not None:
        assert shown in texts
    assert absent not in texts


def test_trajectories_without_heading_or_velocity_draw_positions_and_no_colour_bar() -> None:
    fig = trajectories_figure({"a": _episodes(curves=False)}, xy=(X, Y))
    texts = _legend_texts(fig)
    assert texts == ["course (position)", "start position", "end position"]
    assert all(ax.get_label() != "<colorbar>" for ax in fig.axes)


def test_trajectories_with_a_ball_key_its_course_and_name_it_on_the_axes() -> None:
    fig = trajectories_figure({"a": _episodes()}, xy=(X, Y), ball=BALL)
    assert {"ball course", "ball start"} <= set(_legend_texts(fig))
    assert _panels(fig)[0].get_xlabel() == "x, bx [m]"


def test_trajectories_need_a_routine() -> None:
    with pytest.raises(ValueError, match="no results"):
        trajectories_figure({}, xy=(X, Y))


# -- courses --------------------------------------------------------------------------------


def test_courses_share_one_time_axis_and_one_range_per_variable() -> None:
    results = {"a": _episodes(), "b": _episodes(shift=6.0)}
    goals = {"x": np.array([1.0, 2.0, 3.0, 4.0])}
    fig = courses_figure(
        results, variables=[X, THETA, Variable("cmd", "m/s")], goals=goals, title="t over time"
    )
    axes = np.array(fig.axes).reshape(3, 2)
    assert len({ax.get_xlim() for ax in axes.ravel()}) == 1
    for row in axes:
        assert row[0].get_ylim() == row[1].get_ylim()
    # the second routine's x range holds the first's too
    assert axes[0][0].get_ylim()[1] > 6.0
    assert [axes[r][0].get_ylabel() for r in range(3)] == ["x [m]", "theta [deg]", "cmd [m/s]"]
    assert [axes[2][c].get_xlabel() for c in range(2)] == ["t [s]", "t [s]"]
    texts = _legend_texts(fig)
    assert texts == ["task 1", "task 2", "task 3", "task 4", "course", "the task's goal"]
    assert fig.legends[0].get_title().get_text() == "colour: the same test task"
    assert fig._suptitle.get_text() == "t over time"


def test_a_wrapped_angle_breaks_where_it_wraps_instead_of_crossing_the_panel() -> None:
    results = {"a": _episodes()}
    fig = courses_figure(results, variables=[THETA], goals={})
    (ax,) = fig.axes
    ys = [np.asarray(line.get_ydata(), np.float64) for line in ax.get_lines()]
    for y in ys:
        finite = np.isfinite(y)
        # no step between neighbouring drawn points of more than half a turn
        both = finite[1:] & finite[:-1]
        assert (np.abs(np.diff(y))[both] <= 180.0).all()
    assert any(np.isnan(y[: np.flatnonzero(np.isfinite(y))[-1]]).any() for y in ys)
    assert "the task's goal" not in _legend_texts(fig)


def test_a_heading_that_wraps_every_cycle_is_still_drawn_and_commands_as_steps() -> None:
    # A robot turning more than half a turn a cycle: its course breaks at every cycle, so
    # each value is marked; a command holds over its cycle, so it is drawn as steps.
    res = _episodes()
    steps = res.trace["theta"].shape[0]
    res.trace["theta"][:, 1] = np.where(np.arange(steps) % 2, 3.0, -3.0)  # +-172 deg
    cmd = Variable("cmd", "m/s", held=True)
    fig = courses_figure({"a": res}, variables=[THETA, cmd], goals={})
    theta_ax, cmd_ax = fig.axes[:2]
    marked = [
        ln for ln in theta_ax.get_lines() if ln.get_marker() == "." and ln.get_linestyle() == "None"
    ]
    (dots,) = marked  # lane 1 only: the other lanes' courses are lines
    assert len(dots.get_ydata()) == steps
    np.testing.assert_allclose(np.abs(dots.get_ydata()), np.degrees(3.0))
    assert all(ln.get_drawstyle() == "steps-post" for ln in cmd_ax.get_lines())
    assert all(ln.get_drawstyle() == "default" for ln in theta_ax.get_lines())


def test_isolated_values_are_those_no_line_reaches() -> None:
    from rpllearn.evaluate.plots import _isolated

    values = np.array([np.nan, 1.0, np.nan, 2.0, 3.0, np.nan, 4.0])
    assert _isolated(values).tolist() == [False, True, False, False, False, False, True]
    assert _isolated(np.array([5.0])).tolist() == [True]


# -- metrics --------------------------------------------------------------------------------


def _error_bars(ax: Any) -> list[tuple[float, float, float]]:
    """(x, lower end, upper end) of every error bar of a panel."""
    (bars,) = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    segs = bars.lines[2][0].get_segments()
    return [(float(s[0][0]), float(s[0][1]), float(s[1][1])) for s in segs]


def _skewed() -> dict[str, dict[str, np.ndarray]]:
    """A non-negative metric mostly 0 with rare large values: its symmetric t interval
    reaches below 0; a signed metric with a negative mean."""
    small = np.zeros(20)
    small[0] = 30.0
    return {
        "good": {"deviation": small, "offset": np.linspace(-3.0, 1.0, 20)},
        "bad": {"deviation": np.linspace(0.0, 40.0, 20), "offset": np.linspace(-1.0, 1.0, 20)},
    }


def test_metric_error_bars_stay_above_the_least_value_a_metric_can_take() -> None:
    values = _skewed()
    assert mean_interval(values["good"]["deviation"]).lo < 0.0  # what the bars used to show
    fig = metrics_figure(
        values,
        [("deviation", "deg"), ("offset", "cm")],
        success={"good": (20, 20), "bad": (0, 20)},
        floors={"deviation": 0.0},
        title="task: every routine on the same 20 test tasks (seed 0)",
    )
    rate, deviation, offset = _panels(fig)
    for _, lo, hi in _error_bars(rate):
        assert 0.0 <= lo <= hi <= 1.0
    ends = _error_bars(deviation)
    assert all(lo >= 0.0 for _, lo, _ in ends)
    assert ends[0][1] == 0.0 < ends[0][2]  # an asymmetric interval ending at the bound
    # a metric without a known bound keeps its symmetric interval, below 0 if need be
    assert min(lo for _, lo, _ in _error_bars(offset)) < 0.0
    assert rate.get_ylabel() == "success rate [1]\nrate, Wilson 95% CI"
    assert deviation.get_ylabel() == "deviation [deg]\nmean, 95% CI (>= 0)"
    assert offset.get_ylabel() == "offset [cm]\nmean, 95% CI"
    assert [t.get_text() for t in deviation.get_xticklabels()] == ["good", "bad"]
    texts = _legend_texts(fig)
    assert texts[0] == "bar: mean over all tasks (success: rate)"
    assert texts[1].startswith("error bar: 95% CI (success rate: Wilson; means: Student t")
    assert texts[2] == "median over all tasks"
    assert "20 test tasks" in fig._suptitle.get_text()


def test_metric_bars_without_success_rates_or_bounds() -> None:
    fig = metrics_figure(_skewed(), [("offset", "")])
    (ax,) = _panels(fig)
    assert ax.get_ylabel() == "offset [1]\nmean, 95% CI"
    assert _legend_texts(fig)[1] == "error bar: 95% CI (means: Student t)"


def test_every_success_error_bar_stays_in_0_1_at_every_count() -> None:
    names = [f"r{k}" for k in range(11)]
    success = {n: (k, 10) for k, n in enumerate(names)}
    values = {n: {"m": np.ones(10)} for n in names}
    fig = metrics_figure(values, [("m", "s")], success=success)
    for _, lo, hi in _error_bars(_panels(fig)[0]):
        assert 0.0 <= lo <= hi <= 1.0


def test_metrics_need_routines_and_metrics() -> None:
    with pytest.raises(ValueError, match="nothing to plot"):
        metrics_figure({}, [("m", "s")])


@pytest.mark.parametrize(
    ("values", "lower", "upper", "expect"),
    [
        ([0.0] * 9 + [30.0], 0.0, math.inf, (3.0, 0.0, None)),
        ([10.0, 11.0, 12.0], 0.0, math.inf, (11.0, None, None)),  # far from 0: as t
        ([0.9, 1.0, 1.0, 1.0], 0.0, 1.0, (0.975, None, 1.0)),
        ([5.0], 0.0, math.inf, (5.0, math.nan, math.nan)),  # one value: no interval
    ],
)
def test_bounded_mean_interval_clips_the_t_interval_to_the_range(
    values: list[float], lower: float, upper: float, expect: tuple[float, Any, Any]
) -> None:
    iv = bounded_mean_interval(values, lower, upper)
    t = mean_interval(values)
    mean, lo, hi = expect
    assert iv.mean == pytest.approx(mean)
    assert iv.n == t.n
    for got, want, raw in ((iv.lo, lo, t.lo), (iv.hi, hi, t.hi)):
        if want is None:
            assert got == raw
        elif math.isnan(want):
            assert math.isnan(got)
        else:
            assert got == want


def test_bounded_mean_interval_needs_an_ordered_range() -> None:
    with pytest.raises(ValueError, match="lower <= upper"):
        bounded_mean_interval([1.0, 2.0], 1.0, 0.0)


@pytest.mark.parametrize(
    ("expr", "on_failure", "floor"),
    [
        ("hypot(x - x_goal, y - y_goal)", None, 0.0),
        ("abs(angle_diff(theta, theta_goal))", None, 0.0),
        ("t - t_start", "time_limit", 0.0),
        ("(x - 1 m)**2 + sqrt(y**2)", None, 0.0),
        ("max(x, 0 m)", None, 0.0),
        ("abs(x) if x > 0 m else 2 m", None, 0.0),
        ("x - x_stop", None, -math.inf),
        ("t - t_start", "-1 s", -math.inf),
        ("min(x, 0 m)", None, -math.inf),
        ("angle_diff(theta, theta_goal)", None, -math.inf),
    ],
)
def test_metric_floor_is_0_only_for_a_metric_non_negative_by_its_form(
    expr: str, on_failure: str | None, floor: float
) -> None:
    trees = [parse_expr(expr)] + ([parse_expr(on_failure)] if on_failure else [])
    assert metric_floor(*trees) == floor


def test_metric_floor_of_an_unknown_expression_is_unbounded() -> None:
    assert metric_floor(None) == -math.inf
    assert metric_floor() == -math.inf


# -- distributions and files ----------------------------------------------------------------


def test_distribution_says_what_a_dot_is_and_how_many() -> None:
    fig = distribution_figure([1.0, 2.0, 3.0], [0.0, 1.0, 0.5], "d [m]", "phi [deg]", "p: 3")
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["one experience (n = 3)"]
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()) == ("d [m]", "phi [deg]", "p: 3")
    with pytest.raises(ValueError, match="differ in size"):
        distribution_figure([1.0], [1.0, 2.0], "a", "b", "c")


def test_save_figure_writes_a_png_and_closes_the_figure(tmp_path: Path) -> None:
    fig = metrics_figure(_skewed(), [("offset", "cm")])
    path = save_figure(fig, tmp_path / "deep" / "metrics.png")
    assert path == tmp_path / "deep" / "metrics.png"
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert not plt.fignum_exists(fig.number)
    assert list(path.parent.iterdir()) == [path]  # no temporary file left behind


# -- the figures of an evaluation -----------------------------------------------------------


def test_an_evaluations_figures_carry_its_task_units_and_bounds(compiled: Compiled) -> None:
    choices = EvalChoices(problems=[], n_tasks=4)
    result = run_evaluation(compiled, "navigate_with_orientation", choices)
    figures = dict(evaluation_figures(compiled.ir, result))
    assert list(figures) == ["metrics", "trajectories", "courses"]
    metrics = figures["metrics"]
    assert "navigate_with_orientation" in metrics._suptitle.get_text()
    assert "4 test tasks" in metrics._suptitle.get_text()
    _, *panels = _panels(metrics)  # after the success rates
    labels = [ax.get_ylabel() for ax in panels]
    assert labels == [
        "position_error [m]\nmean, 95% CI (>= 0)",
        "angle_deviation [deg]\nmean, 95% CI (>= 0)",
        "time [s]\nmean, 95% CI (>= 0)",
    ]
    for ax in panels:
        assert all(lo >= 0.0 for _, lo, _ in _error_bars(ax))
    trajectories = figures["trajectories"]
    assert "the first 4 of 4 test tasks" in trajectories._suptitle.get_text()
    assert {"goal pose", "start pose", "end pose"} <= set(_legend_texts(trajectories))
    bars = [ax.get_ylabel() for ax in trajectories.axes if ax.get_label() == "<colorbar>"]
    assert bars == ["rotational velocity v_rot [deg/s]"]
    assert "the task's goal" in _legend_texts(figures["courses"])


def test_a_kick_draws_the_balls_course_to_its_goal_position(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    compiled = ensure_compiled([REPO / "tests" / "data" / "kick_skill"])
    result = run_evaluation(compiled, "kick_to", EvalChoices(problems=[], n_tasks=3))
    figures = dict(evaluation_figures(compiled.ir, result))
    texts = set(_legend_texts(figures["trajectories"]))
    assert {"ball course", "ball start", "goal position", "start pose"} <= texts
    assert _panels(figures["trajectories"])[0].get_xlabel() == "rx, bx [m]"
    ylabels = [ax.get_ylabel() for ax in _panels(figures["metrics"])]
    assert ylabels[1:] == ["miss [cm]\nmean, 95% CI (>= 0)", "roll_time [s]\nmean, 95% CI (>= 0)"]
