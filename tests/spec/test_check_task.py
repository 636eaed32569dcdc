"""Checks of ControlTask documents: routines, evaluation, and the dry run of the test tasks."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from rpllearn.diagnostics import Diagnostic
from rpllearn.errors import SpecError
from rpllearn.spec import models as m
from rpllearn.spec.check import load_project
from rpllearn.spec.expr import Expr, parse_expr
from rpllearn.spec.project import PathT, SpecProject, parse_quantity
from rpllearn.spec.sampling import Draw, DrawError, Target, TaskDraw, draw_tasks

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SETTABLE = ["x", "y", "theta", "v_trans", "v_rot"]

REQUIRE = "    - abs(x_goal) <= 5 m and abs(y_goal) <= 3 m\n"
LEARNED = "    learned_from: [variant_1, variant_2, variant_3]\n"
BEZIER_UNTIL = "        until: hypot(x - x_goal, y - y_goal) < 0.15 m\n"
PURSUIT_UNTIL = "        until: hypot(x - x_goal, y - y_goal) < 0.1 m\n"
LOWER_BOUND_X = "hypot(x_goal - initial(x), y_goal - initial(y))"
PROPORTIONAL = """  # a proportional controller, written as expressions
  - name: proportional
    parameters: {{gain: 1.5 1/s, turn_gain: 2 1/s}}
    outputs:
      c_trans: min(0.5 m/s, gain * hypot(x - x_goal, y - y_goal))
      c_rot: {c_rot}
"""
C_ROT = "turn_gain * angle_diff(atan2(y_goal - y, x_goal - x), theta)"


def _agilo_with(tmp_path: Path, *edits: tuple[str, str]) -> Path:
    """A copy of agilo with `tasks.yaml` edited: each `old` occurs once and becomes `new`."""
    project = tmp_path / "agilo"
    shutil.copytree(AGILO, project)
    path = project / "tasks.yaml"
    text = path.read_text(encoding="utf-8")
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path.write_text(text, encoding="utf-8")
    return project


def _errors(project: Path) -> list[Diagnostic]:
    with pytest.raises(SpecError) as info:
        load_project([project])
    return info.value.diagnostics


def _at(d: Diagnostic, text: str) -> None:
    """The diagnostic's caret starts at `text` in its source line."""
    assert d.pos is not None and d.source_line is not None
    assert d.source_line[d.pos.col - 1 :].startswith(text), (d.source_line, d.pos)


def _evaluation_draws(
    spec: SpecProject,
) -> tuple[list[Draw], list[tuple[Expr, PathT]], m.Evaluation]:
    """The draws and require conditions of navigate_with_orientation, built from the spec."""
    doc = spec.get(m.ControlTask, "navigate_with_orientation")
    ev = doc.model.evaluation
    assert ev is not None
    draws: list[Draw] = []
    target: Target
    for target in ("draw", "initial", "goal"):
        for name, value in getattr(ev, target).items():
            path: PathT = ("evaluation", target, name)
            if isinstance(value, str):
                draws.append(Draw(name, target, "expr", (), spec.expr(doc, path), path))
                continue
            assert isinstance(value, m.Uniform)
            values = tuple(parse_quantity(v).si for v in value.uniform)
            draws.append(Draw(name, target, "uniform", values, None, path))
    require: list[tuple[Expr, PathT]] = [
        (parse_expr(text), ("evaluation", "require", j)) for j, text in enumerate(ev.require)
    ]
    return draws, require, ev


def _direct(spec: SpecProject) -> TaskDraw:
    draws, require, ev = _evaluation_draws(spec)
    return draw_tasks(draws, require, ev.tasks, ev.seed, settable=SETTABLE)


# --- agilo as shipped ---------------------------------------------------------------------


def test_agilo_as_shipped_is_valid() -> None:
    spec = load_project([AGILO])
    tasks = spec.of_kind(m.ControlTask)
    assert set(tasks) == {"navigate_without_orientation", "navigate_with_orientation"}
    ev = tasks["navigate_with_orientation"].model.evaluation
    assert ev is not None
    assert [metric.name for metric in ev.metrics] == ["position_error", "angle_deviation", "time"]
    # the tasks validate drew are the ones draw_tasks draws: all of them meet `require`
    drawn = _direct(spec)
    assert drawn.n == ev.tasks
    assert (np.abs(drawn.goal["x_goal"]) <= 5.0).all()
    assert (np.abs(drawn.goal["y_goal"]) <= 3.0).all()


# --- the dry run --------------------------------------------------------------------------


@pytest.mark.parametrize("tolerance", ["0.05 m", "0.0001 m"], ids=["rare", "too_rare"])
def test_dry_run_agrees_with_draw_tasks(tmp_path: Path, tolerance: str) -> None:
    """A rarely met `require`: validate passes or fails exactly as draw_tasks does."""
    condition = f"abs(x_goal) <= {tolerance} and abs(y_goal) <= 3 m"
    project = _agilo_with(tmp_path, (REQUIRE, f"    - {condition}\n"))
    shipped = load_project([AGILO])
    draws, _, ev = _evaluation_draws(shipped)
    require: list[tuple[Expr, PathT]] = [(parse_expr(condition), ("evaluation", "require", 0))]
    try:
        draw_tasks(draws, require, ev.tasks, ev.seed, settable=SETTABLE)
    except DrawError as exc:
        direct: DrawError | None = exc
    else:
        direct = None
    if tolerance == "0.05 m":
        assert direct is None
        load_project([project])
        return
    assert direct is not None and direct.where == ("evaluation", "require", 0)
    (d,) = _errors(project)
    assert d.code == "E072"
    assert d.message == direct.message
    assert "of 100 test tasks meet the required conditions" in d.message
    _at(d, condition)


def test_goals_outside_the_field_without_require(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, ("  require:\n" + REQUIRE, ""))
    diags = _errors(project)
    assert [d.code for d in diags] == ["E073", "E073"]
    assert "goal 'x_goal' outside the field [-6, 6] m" in diags[0].message
    assert "goal 'y_goal' outside the field [-4, 4] m" in diags[1].message
    _at(diags[0], "initial(x) + distance")
    _at(diags[1], "initial(y) + distance")


# --- expression routines ------------------------------------------------------------------


def test_an_expression_routine_is_valid(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, (LEARNED, LEARNED + PROPORTIONAL.format(c_rot=C_ROT)))
    spec = load_project([project])
    routines = spec.get(m.ControlTask, "navigate_without_orientation").model.routines
    assert routines[-1].outputs is not None
    assert set(routines[-1].outputs) == {"c_trans", "c_rot"}


@pytest.mark.parametrize(
    ("c_rot", "culprit"),
    [
        # a state variable, but a command: not a percept of the task
        ("2 rad/m * c_trans", "c_trans"),
        # a typo of the parameter
        ("turn_gian * angle_diff(atan2(y_goal - y, x_goal - x), theta)", "turn_gian"),
        # a robot limit: evaluation expressions read them, routines do not
        ("max_turn_rate", "max_turn_rate"),
    ],
)
def test_an_expression_routine_reads_percepts_goal_and_parameters_only(
    tmp_path: Path, c_rot: str, culprit: str
) -> None:
    project = _agilo_with(tmp_path, (LEARNED, LEARNED + PROPORTIONAL.format(c_rot=c_rot)))
    (d,) = _errors(project)
    assert d.code == "E107"
    assert d.message.startswith(
        f"'{culprit}' is not a percept, goal parameter or parameter of this routine"
    )
    _at(d, culprit)
    assert d.length == len(culprit)


# --- sequences ----------------------------------------------------------------------------


def test_a_middle_bezier_step_needs_no_until(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, (BEZIER_UNTIL, ""))
    spec = load_project([project])
    (routine,) = spec.get(m.ControlTask, "navigate_with_orientation").model.routines
    assert routine.sequence is not None
    assert routine.sequence[0].programmed == "bezier"
    assert routine.sequence[0].until is None


def test_a_middle_pure_pursuit_step_needs_until(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, (PURSUIT_UNTIL, ""))
    (d,) = _errors(project)
    assert d.code == "E069"
    assert d.message.startswith("step 2 of the sequence never ends")
    _at(d, "programmed: pure_pursuit")


def test_the_last_step_may_run_until_the_task_ends(tmp_path: Path) -> None:
    # a learned step as the last one: the task's success or failure ends it
    project = _agilo_with(
        tmp_path,
        ("      - programmed: turn\n", "      - outputs: {c_trans: 0 m/s, c_rot: 30 deg/s}\n"),
    )
    load_project([project])


# --- metrics ------------------------------------------------------------------------------


def test_metric_unit_must_fit_its_expression(tmp_path: Path) -> None:
    old = "      expr: hypot(x - x_goal, y - y_goal)\n      unit: m\n"
    project = _agilo_with(tmp_path, (old, old.replace("unit: m", "unit: s")))
    (d,) = _errors(project)
    assert d.code == "E108"
    assert d.message == "'hypot(x - x_goal, y - y_goal)' is in m (length), expected s (time)"
    _at(d, "hypot(x - x_goal")


def test_lower_bound_reads_initial_values_only(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, (LOWER_BOUND_X, "hypot(x_goal - x, y_goal - initial(y))"))
    (d,) = _errors(project)
    assert d.code == "E107"
    assert d.message.startswith("'x' is read only as initial(x) here")
    # the caret is on the bare x inside the folded block scalar
    _at(d, "x, y_goal - initial(y))")
    assert d.length == 1


def test_lower_bound_cannot_read_the_time(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, (LOWER_BOUND_X, LOWER_BOUND_X + " + (t - t_start) * max_speed"))
    (d,) = _errors(project)
    assert d.code == "E107"
    assert d.message.startswith("'t' is not available here")
    _at(d, "t - t_start")


# --- known defects ------------------------------------------------------------------------


def test_a_draw_cannot_read_an_initial_value_drawn_after_it(tmp_path: Path) -> None:
    project = _agilo_with(
        tmp_path,
        (
            "    bearing: {uniform: [-180 deg, 180 deg]}\n",
            "    bearing: {uniform: [-180 deg, 180 deg]}\n    x0: initial(x) + 0 m\n",
        ),
    )
    (d,) = _errors(project)
    assert d.code == "E107"
    _at(d, "initial(x) + 0 m")


def test_a_bad_goal_draw_does_not_cascade_into_require(tmp_path: Path) -> None:
    project = _agilo_with(
        tmp_path,
        (
            "    x_goal: initial(x) + distance * cos(bearing)\n",
            "    x_goal: x + distance * cos(bearing)\n",
        ),
    )
    assert [d.code for d in _errors(project)] == ["E107"]


def test_an_unknown_goal_variable_does_not_cascade_into_routines(tmp_path: Path) -> None:
    project = _agilo_with(
        tmp_path,
        ("  y_goal: {binds: y, unit: m}\npercepts", "  y_goal: {binds: why, unit: m}\npercepts"),
    )
    assert [d.code for d in _errors(project)] == ["E064"]
