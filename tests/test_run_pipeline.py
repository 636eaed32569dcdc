"""`rpllearn run`: specs to report in one command, for agilo, the spin and the cruise skill.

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

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"
CRUISE = REPO / "tests" / "data" / "cruise_skill"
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
    assert "collected active:nav_experience/medium_curves/seed=0: 861 new, 0 already stored" in (
        output
    )
    for p in ("variant_1", "variant_2", "variant_3"):
        assert f"learned {p}: " in output

    report = work / "runs" / "agilo" / "report"
    md = (report / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# Evaluation of `navigate_with_orientation`")
    routines = ("pure_pursuit", "variant_1", "variant_2", "variant_3")
    for name in routines:
        # the main table, the table over successes and the outcomes
        rows = [line for line in md.splitlines() if line.startswith(f"| {name} |")]
        assert len(rows) == 3, name
        assert rows[0].count("|") == 7  # routine, success, 3 metrics, 1 lower-bound ratio
    for a, b in (("pure_pursuit", "variant_1"), ("variant_2", "variant_3")):
        assert sum(line.startswith(f"| {a} - {b} |") for line in md.splitlines()) == 2
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    assert (data["task"], data["n_tasks"], data["seed"]) == ("navigate_with_orientation", 20, 0)
    assert [m["name"] for m in data["metrics"]] == ["position_error", "angle_deviation", "time"]
    assert list(data["summaries"]) == list(routines)
    for s in data["summaries"].values():
        assert s["n"] == 20
        assert sum(s["outcomes"].values()) == 20
        for key in ("success_rate", "success_ci_lo", "success_ci_hi", "time_mean", "time_median"):
            assert key in s
    pairs = {(r["a"], r["b"]) for r in data["paired"]}
    assert len(pairs) == 6
    pngs = ["trajectories.png", "metrics.png", "courses.png"]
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
    assert "collected active:nav_experience/medium_curves/seed=0: 0 new, 861 already stored" in (
        again
    )
    assert "medium_curves_fast/seed=0: 0 new, 533 already stored" in again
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


def test_run_spin_skill_evaluates_its_declared_turning_starts(work: Path) -> None:
    output = _invoke("run", str(SPIN))
    assert "collected active:spin_experience/spins/seed=0: 90 new" in output
    assert "learned spin_problem: " in output
    report = work / "runs" / "spin_skill" / "report"
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    # the evaluation the spec declares: 50 tasks, seed 3, its own metrics
    assert (data["task"], data["n_tasks"], data["seed"]) == ("face_heading", 50, 3)
    assert [m["name"] for m in data["metrics"]] == ["heading_error", "time", "drift"]
    assert list(data["summaries"]) == ["spin_problem", "programmed_turn"]
    learned = data["summaries"]["spin_problem"]
    # Observed (seed 3): 1.00 for both routines, mean final heading error about 2.2 deg
    # (learned) and 2.6 deg (programmed), under the 0.05 rad (2.9 deg) of `facing`.
    assert learned["success_rate"] >= 0.9
    assert learned["heading_error_median"] < 2.9
    assert learned["time_ratio_median"] >= 1.0  # no routine beats the physical lower bound
    for name in ("metrics.png", "courses.png", "trajectories.png", "distribution_spin_problem.png"):
        _assert_png(report / name)


def test_run_cruise_skill_a_speed_goal_from_moving_starts(work: Path) -> None:
    output = _invoke("run", str(CRUISE))
    assert "collected active:speed_change/speed_steps/seed=0: 162 new" in output
    report = work / "runs" / "cruise_skill" / "report"
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    assert (data["task"], data["n_tasks"], data["seed"]) == ("reach_speed", 60, 4)
    s = data["summaries"]
    assert list(s) == ["speed_problem", "set_point", "proportional"]
    # Observed (seed 4): the learned routine settles on 0.95 of the tasks, the hand-written
    # expression routines on all; every one settles within the tolerance of `settled`.
    assert s["speed_problem"]["success_rate"] >= 0.85
    assert s["set_point"]["success_rate"] == 1.0
    for row in s.values():
        assert row["speed_error_median_succeeded"] < 0.1  # km/h
    md = (report / "report.md").read_text(encoding="utf-8")
    assert "speed_error [km/h] mean / median" in md
    _assert_png(report / "courses.png")


def test_run_kick_skill_a_ball_kicked_to_rest_at_a_point(work: Path) -> None:
    output = _invoke("run", str(REPO / "tests" / "data" / "kick_skill"))
    assert "collected active:kick_experience/kicks/seed=0: 51 new" in output
    data = json.loads(
        (work / "runs" / "kick_skill" / "report" / "report.json").read_text(encoding="utf-8")
    )
    assert (data["task"], data["n_tasks"], data["seed"]) == ("kick_to", 60, 7)
    s = data["summaries"]
    assert list(s) == ["kick_problem", "physics"]
    # Observed (seed 7): both kick every ball to rest within 0.3 m of its point; the
    # learned routine misses by 9 cm on average, the one that knows the friction by 1 cm.
    assert s["kick_problem"]["success_rate"] >= 0.9
    assert s["physics"]["success_rate"] == 1.0
    assert s["physics"]["miss_mean"] < s["kick_problem"]["miss_mean"] < 30.0  # cm


def test_run_brake_skill_acceleration_commands_stop_at_a_point(work: Path) -> None:
    output = _invoke("run", str(REPO / "tests" / "data" / "brake_skill"))
    assert "collected active:brake_experience/brakes/seed=0: 297 new" in output
    data = json.loads(
        (work / "runs" / "brake_skill" / "report" / "report.json").read_text(encoding="utf-8")
    )
    s = data["summaries"]
    assert list(s) == ["brake_problem", "physics", "full_brake"]
    # Observed (seed 5): the learned brake stops within 10 cm of the point on 0.97 of the
    # tasks, braking as hard as it can always stops short.
    assert s["brake_problem"]["success_rate"] >= 0.8
    assert s["full_brake"]["success_rate"] == 0.0
    assert s["full_brake"]["outcomes"] == {"stopped_short": 60}
    assert abs(s["brake_problem"]["stop_error_median"]) < 15.0  # cm
