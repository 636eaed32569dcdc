"""`rpllearn run`: specs to report in one command, for agilo and for the spin skill.

Each test runs in a temporary working directory: the project compiles into
`build/<project>` there, and the database and `runs/<project>` land there too.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from PIL import Image
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import TrainError
from rpllearn.learn.problem import load_routine
from rpllearn.nav.evaluate import learned_approach

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _invoke(*args: str) -> str:
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    return result.output


def _assert_png(path: Path) -> None:
    assert path.read_bytes()[:8] == PNG_MAGIC, path
    with Image.open(path) as img:
        img.verify()
    with Image.open(path) as img:
        width, height = img.size
    assert width > 100 and height > 100, (path, img.size)


def test_run_agilo_end_to_end_then_again_and_feed_its_logs_to_passive_collection(
    work: Path,
) -> None:
    output = _invoke("run", str(AGILO), "--tasks", "20")
    assert "collected active:nav_experience/medium_curves/seed=0: 697 new, 0 already stored" in (
        output
    )
    for p in ("variant_1", "variant_2", "variant_3"):
        assert f"learned {p}: " in output

    report = work / "runs" / "agilo" / "report"
    md = (report / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# Evaluation of `navigate_with_orientation`")
    routines = ("pure_pursuit", "variant_1", "variant_2", "variant_3")
    for name in routines:
        rows = [line for line in md.splitlines() if line.startswith(f"| {name} |")]
        assert len(rows) == 1, name
        assert rows[0].count("|") == 7
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    assert (data["task"], data["mode"], data["n_tasks"], data["seed"]) == (
        "navigate_with_orientation",
        "bezier",
        20,
        0,
    )
    assert list(data["summaries"]) == list(routines)
    assert all(s["n"] == 20 for s in data["summaries"].values())
    pngs = ["trajectories.png", "accuracy_time.png"]
    pngs += [f"distribution_variant_{i}.png" for i in (1, 2, 3)]
    for name in pngs:
        _assert_png(report / name)
    for name in routines:
        assert (report / f"log_{name}.jsonl").stat().st_size > 0
    models = work / "runs" / "agilo" / "models"
    assert sorted(p.name for p in models.iterdir()) == sorted(
        [f"variant_{i}.npz" for i in (1, 2, 3)] + [f"routine_variant_{i}.py" for i in (1, 2, 3)]
    )

    # a second run reuses the stored experiences and reports the same results
    again = _invoke("run", str(AGILO), "--tasks", "20")
    assert "collected active:nav_experience/medium_curves/seed=0: 0 new, 697 already stored" in (
        again
    )
    assert "medium_curves_fast/seed=0: 0 new, 369 already stored" in again
    assert json.loads((report / "report.json").read_text(encoding="utf-8")) == data

    # the evaluation's JSON Lines logs are recorded courses: passive collection reads them
    log = report / "log_pure_pursuit.jsonl"
    out = _invoke("collect", str(AGILO), "-e", "nav_experience", "--passive", str(log))
    line = out.strip().splitlines()[-1]
    assert re.fullmatch(
        r"passive:nav_experience/log_pure_pursuit\.jsonl/sha256=[0-9a-f]+: stored \d+ episodes "
        r"\(.*\), \d+ already stored; \d+ robot-steps in [0-9.]+ s \(.*/s\) -> experiences\.duckdb",
        line,
    ), line


def test_run_spin_skill_learns_a_routine_that_faces_the_goal_heading(work: Path) -> None:
    output = _invoke("run", str(SPIN), "--tasks", "20")
    assert "collected active:spin_experience/spins/seed=0: 90 new" in output
    assert "learned spin_problem: " in output
    report = work / "runs" / "spin_skill" / "report"
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    assert (data["task"], data["mode"], data["n_tasks"]) == ("face_heading", "direct", 20)
    summary = data["summaries"]["spin_problem"]
    # Observed: 1.00 for seeds 0-3 (20 tasks), mean final heading error about 2 deg, under
    # the 0.05 rad (2.9 deg) of `facing`. A routine not told the goal heading got 0.15.
    assert summary["success_rate"] >= 0.8
    assert summary["angle_error_mean_deg"] < 2.9
    assert (report / "report.md").read_text(encoding="utf-8").count("| spin_problem |") == 1
    for name in ("trajectories.png", "accuracy_time.png", "distribution_spin_problem.png"):
        _assert_png(report / name)
    # the routine needs the goal heading; an evaluation that cannot give it is refused
    compiled = ensure_compiled([SPIN])
    routine = load_routine(compiled, "spin_problem", work / "runs" / "spin_skill" / "models")
    with pytest.raises(TrainError, match="goal 'heading_goal' of 'face_heading' binds 'heading'"):
        learned_approach(compiled, routine)
