"""Evaluation of learned routines: deterministic per seed, and the paper's qualitative result.

The agilo experiences and the learned `variant_1`/`variant_2` are made once per session
under pytest's base temporary directory (shared with tests/learn/test_problem.py).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import TrainError
from rpllearn.nav.evaluate import EvalReport, evaluate

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"


@pytest.fixture
def compiled(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Compiled:
    monkeypatch.chdir(tmp_path)
    return ensure_compiled([AGILO])


def _steps(path: Path) -> list[dict[str, Any]]:
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    return [r for r in rows if r.get("record") == "step"]


def _run(compiled: Compiled, models: Path, out: Path, **kw: Any) -> EvalReport:
    return evaluate(compiled, ["variant_1", "variant_2"], out, models_dir=models, **kw)


def test_same_seed_gives_the_same_report_another_seed_other_tasks(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    a = _run(compiled, agilo_models, tmp_path / "a", n_tasks=12, seed=5, log_tasks=3)
    b = _run(compiled, agilo_models, tmp_path / "b", n_tasks=12, seed=5, log_tasks=3)
    c = _run(compiled, agilo_models, tmp_path / "c", n_tasks=12, seed=6, log_tasks=3)
    assert a.summaries == b.summaries
    for name in ("report.json", "report.md", "log_pure_pursuit.jsonl", "log_variant_2.jsonl"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    assert (tmp_path / "a" / "report.json").read_bytes() != (
        tmp_path / "c" / "report.json"
    ).read_bytes()
    # other tasks: the first course starts elsewhere
    first_a = _steps(tmp_path / "a" / "log_pure_pursuit.jsonl")[0]
    first_c = _steps(tmp_path / "c" / "log_pure_pursuit.jsonl")[0]
    assert (first_a["x"], first_a["y"]) != (first_c["x"], first_c["y"])
    assert json.loads((tmp_path / "c" / "report.json").read_text())["seed"] == 6
    assert c.summaries != a.summaries


def test_every_routine_meets_the_same_tasks(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    report = _run(compiled, agilo_models, tmp_path, n_tasks=6, seed=2, log_tasks=6)
    assert (report.task, report.mode) == ("navigate_with_orientation", "bezier")
    assert list(report.summaries) == ["pure_pursuit", "variant_1", "variant_2"]
    starts = {}
    for name in report.summaries:
        text = (tmp_path / f"log_{name}.jsonl").read_text(encoding="utf-8")
        # each experience starts with its first step at t = 0: the task's start pose
        firsts = [r for r in map(json.loads, text.splitlines()) if r.get("t") == 0.0]
        starts[name] = [(r["x"], r["y"], r["theta"]) for r in firsts]
    assert len(starts["pure_pursuit"]) == 6
    assert starts["pure_pursuit"] == starts["variant_1"] == starts["variant_2"]


def test_a_problem_not_learned_yet_is_an_error(compiled: Compiled, agilo_models: Path) -> None:
    with pytest.raises(TrainError, match="no learned routine for 'variant_3'"):
        evaluate(compiled, ["variant_3"], Path("out"), models_dir=agilo_models, n_tasks=2)


def test_variant_1_without_right_turns_does_clearly_worse_than_variant_2(
    compiled: Compiled, agilo_models: Path, tmp_path: Path
) -> None:
    # Observed (seeds 0-3, 100 tasks): pure pursuit 1.00; variant_1 0.51-0.62, every
    # command a left turn (mean c_rot about +31 deg/s); variant_2 0.99-1.00, left and right
    # turns about equally often.
    report = _run(compiled, agilo_models, tmp_path, n_tasks=100, seed=0, log_tasks=100)
    rate = {k: s["success_rate"] for k, s in report.summaries.items()}
    assert rate["variant_2"] >= 0.9
    assert rate["variant_1"] <= 0.8
    assert rate["variant_2"] - rate["variant_1"] >= 0.25
    # the reflected routine is as good as the programmed baseline, within a margin
    assert rate["variant_2"] >= rate["pure_pursuit"] - 0.1

    c_rot = {
        name: np.array([r["c_rot"] for r in _steps(tmp_path / f"log_{name}.jsonl")])
        for name in ("variant_1", "variant_2")
    }
    # variant_1 learned from left curves only: its course turns left (c_rot > 0) far more
    v1 = c_rot["variant_1"]
    assert v1.mean() > 10.0  # deg/s
    assert (v1 > 0).mean() >= 0.9
    assert (v1 > 0).sum() >= 10 * max(1, (v1 < 0).sum())
    # variant_2 (reflection) turns both ways
    v2 = c_rot["variant_2"]
    assert 0.3 <= (v2 > 0).mean() <= 0.7
    assert abs(v2.mean()) < 15.0
    # and variant_1's unsuccessful courses end far from the goal
    s1 = report.summaries["variant_1"]
    assert s1["xy_error_mean"] > report.summaries["variant_2"]["xy_error_mean"]
