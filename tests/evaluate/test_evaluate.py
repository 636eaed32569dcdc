"""Evaluation of the paper's navigation with learned routines: the declared test tasks,
matched tasks for every routine, statistics over all tasks, the paper's qualitative result.

The agilo experiences and the learned `variant_1`/`variant_2` are made once per session
(tests/conftest.py).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import TrainError
from rpllearn.evaluate import EvalChoices, evaluate
from rpllearn.evaluate.run import run_evaluation
from rpllearn.learn.problem import load_routine

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
TASK = "navigate_with_orientation"
LEARNED = ["variant_1", "variant_2"]


@pytest.fixture
def compiled(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Compiled:
    monkeypatch.chdir(tmp_path)
    return ensure_compiled([AGILO])


def _steps(path: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    return [r for r in rows if r.get("record") == "step"]


def _learned(models: Path, n_tasks: int | None = None, seed: int | None = None) -> EvalChoices:
    """The variants of LEARNED and the baseline, on the declared test tasks unless given."""
    return EvalChoices(problems=LEARNED, n_tasks=n_tasks, seed=seed, models_dir=models)


def test_same_seed_gives_the_same_report_another_seed_other_tasks(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    a = evaluate(compiled, TASK, tmp_path / "a", _learned(agilo_models, 12, 5), log_tasks=3)
    b = evaluate(compiled, TASK, tmp_path / "b", _learned(agilo_models, 12, 5), log_tasks=3)
    c = evaluate(compiled, TASK, tmp_path / "c", _learned(agilo_models, 12, 6), log_tasks=3)
    assert a.summaries == b.summaries
    for name in ("report.json", "report.md", "log_pure_pursuit.jsonl", "log_variant_2.jsonl"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    first_a = _steps(tmp_path / "a" / "log_pure_pursuit.jsonl")[0]
    first_c = _steps(tmp_path / "c" / "log_pure_pursuit.jsonl")[0]
    assert (first_a["x"], first_a["y"]) != (first_c["x"], first_c["y"])
    assert json.loads((tmp_path / "c" / "report.json").read_text())["seed"] == 6
    assert c.summaries != a.summaries


def test_the_declared_count_and_seed_are_the_default(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    report = evaluate(compiled, TASK, tmp_path, _learned(agilo_models), log_tasks=0)
    ev = compiled.ir.task(TASK).evaluation
    assert ev is not None
    assert (report.n_tasks, report.seed) == (ev.tasks, ev.seed) == (100, 0)


def test_every_routine_meets_the_same_tasks_and_every_statistic_is_reported(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    report = evaluate(compiled, TASK, tmp_path, _learned(agilo_models, 6, 2), log_tasks=6)
    assert report.task == TASK
    assert list(report.summaries) == ["pure_pursuit", "variant_1", "variant_2"]
    starts = {}
    for name in report.summaries:
        text = (tmp_path / f"log_{name}.jsonl").read_text(encoding="utf-8")
        firsts = [r for r in map(json.loads, text.splitlines()) if r.get("t") == 0.0]
        starts[name] = [(r["x"], r["y"], r["theta"]) for r in firsts]
    assert len(starts["pure_pursuit"]) == 6
    assert starts["pure_pursuit"] == starts["variant_1"] == starts["variant_2"]
    data = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    for s in data["summaries"].values():
        for key in ("success_rate", "success_ci_lo", "success_ci_hi"):
            assert 0.0 <= s[key] <= 1.0
        for metric in ("position_error", "angle_deviation", "time"):
            assert f"{metric}_mean" in s and f"{metric}_median" in s
            assert f"{metric}_mean_succeeded" in s
        assert "time_ratio_median" in s
    # every routine against every other, for success and each metric
    pairs = {(r["a"], r["b"], r["metric"]) for r in data["paired"] if r["over"] == "all"}
    assert len(pairs) == 3 * 4


def test_statistics_count_failed_tasks_with_their_on_failure_value(
    compiled: Compiled, agilo_models: Path
) -> None:
    choices = EvalChoices(
        problems=["variant_1"], n_tasks=30, seed=1, models_dir=agilo_models, baseline=False
    )
    result = run_evaluation(compiled, TASK, choices)
    ep = result.episodes["variant_1"]
    failed = ~ep.succeeded
    assert failed.any()  # variant_1 never saw a right turn: it fails some tasks
    time = result.scores["variant_1"].values["time"]
    # a failed task's time is the time limit (on_failure: time_limit), a success its own
    np.testing.assert_array_equal(time[failed], 40.0)
    np.testing.assert_allclose(time[~failed], ep.t_end[~failed])
    s = result.summaries()["variant_1"]
    assert s["time_mean"] == pytest.approx(time.mean())
    assert s["time_mean_succeeded"] == pytest.approx(ep.t_end[~failed].mean())
    assert s["time_mean"] > s["time_mean_succeeded"]


def test_the_lower_bound_on_time_is_the_straight_line_or_the_turn_from_rest(
    compiled: Compiled, agilo_models: Path
) -> None:
    choices = EvalChoices(problems=[], n_tasks=5, seed=3, models_dir=agilo_models)
    result = run_evaluation(compiled, TASK, choices, record=0)
    tasks = result.tasks
    r = compiled.ir.robot
    v, a = r.max_wheel_speed, r.max_trans_accel
    w, b = 2 * r.max_wheel_speed / r.wheel_base, r.max_rot_accel

    def from_rest(d: float, top: float, acc: float) -> float:
        reach = top * top / (2 * acc)  # distance to top speed
        return top / acc + (d - reach) / top if d >= reach else math.sqrt(2 * d / acc)

    for k in range(tasks.n):
        dist = math.hypot(
            tasks.goal["x_goal"][k] - tasks.initial["x"][k],
            tasks.goal["y_goal"][k] - tasks.initial["y"][k],
        )
        turn = abs(
            math.remainder(tasks.goal["theta_goal"][k] - tasks.initial["theta"][k], 2 * math.pi)
        )
        expected = max(from_rest(dist, v, a), from_rest(turn, w, b))
        assert result.bounds["time"][k] == pytest.approx(expected, rel=1e-9)
    # and no routine beats it
    for scores in result.scores.values():
        assert (scores.ratios["time"] >= 1.0).all()


def test_a_problem_not_learned_yet_is_an_error(compiled: Compiled, agilo_models: Path) -> None:
    with pytest.raises(TrainError, match="no learned routine for 'variant_3'"):
        choices = EvalChoices(problems=["variant_3"], n_tasks=2, models_dir=agilo_models)
        evaluate(compiled, TASK, Path("out"), choices)


def test_variant_1_without_right_turns_does_clearly_worse_than_variant_2(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    # Observed (seeds 0-3, 100 tasks): pure pursuit and variant_2 0.99-1.00; variant_1
    # 0.41-0.53, circling round to the targets on its right.
    report = evaluate(compiled, TASK, tmp_path, _learned(agilo_models), log_tasks=100)
    rate = {k: s["success_rate"] for k, s in report.summaries.items()}
    assert rate["variant_2"] >= 0.95
    assert rate["variant_1"] <= 0.8
    assert rate["variant_2"] - rate["variant_1"] >= 0.25
    assert rate["variant_2"] >= rate["pure_pursuit"] - 0.05
    # variant_1 never saw a target on the right: it turns left towards one; variant_2 right
    right = np.array([[0.8, -40.0], [1.2, -20.0]])  # d [m], phi [deg]
    turn = {
        name: load_routine(compiled, name, agilo_models).module().command(right)[:, 1]
        for name in LEARNED
    }
    assert (turn["variant_1"] > 0).all() and (turn["variant_2"] < 0).all()
    s = report.summaries
    assert s["variant_1"]["position_error_mean"] > s["variant_2"]["position_error_mean"]
    # the paired comparison says so with an interval that excludes 0
    (row,) = (
        r
        for r in report.paired
        if (r["a"], r["b"], r["metric"], r["over"]) == ("variant_1", "variant_2", "time", "all")
    )
    assert row["lo"] > 0.0


def test_evaluate_from_the_command_line(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    runner = CliRunner()
    args = ["evaluate", str(AGILO), "--problems", "variant_2", "--tasks", "5", "--seed", "1"]
    result = runner.invoke(app, [*args, "--models", str(agilo_models), "--out", "rep"])
    assert result.exit_code == 0, result.output
    assert "navigate_with_orientation (5 test tasks, seed 1):" in result.output
    # the former names still work, and say what they are now
    assert "warning: --problems is the former name of --problem" in result.output
    assert "warning: --seed is the former name of --task-seed" in result.output
    assert "| variant_2 |" in result.output and "| pure_pursuit |" in result.output
    assert "| pure_pursuit - variant_2 |" in result.output
    unknown = runner.invoke(app, ["evaluate", str(AGILO), "--problems", "variant_9"])
    assert unknown.exit_code == 2
    assert "no learning problem named 'variant_9'" in unknown.output
