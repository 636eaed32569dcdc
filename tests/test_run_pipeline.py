"""`rpllearn run`: specs to report in one command, for agilo, the spin and the cruise skill.

Each test runs in a temporary working directory: the project compiles into
`build/<project>` there, and the database and `runs/<project>` land there too.
"""

from __future__ import annotations

import json
import re
import shutil
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from PIL import Image
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.evaluate import EvalReport
from rpllearn.learn.problem import LearnedRoutine
from rpllearn.pipeline import RunOptions, compile_stage, run_all
from rpllearn.progress import collect_summary
from rpllearn.runtime.executor import CollectReport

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
    assert "compiled agilo: " in output
    assert "active:nav_experience/medium_curves/seed=0: stored 861 episodes" in output
    for p in ("variant_1", "variant_2", "variant_3"):
        assert f"learned {p}: " in output

    # the stage line names the task whose tables follow it
    assert "evaluated navigate_with_orientation (20 test tasks, seed 0):\n| routine |" in output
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
    assert "compiled agilo" not in again and "build/agilo is up to date" in again
    assert (
        "active:nav_experience/medium_curves/seed=0: already complete, 861 episodes stored "
        "before; nothing to collect"
    ) in again
    assert "medium_curves_fast/seed=0: already complete, 533 episodes stored before" in again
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
    assert "active:spin_experience/spins/seed=0: stored 90 episodes" in output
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
    assert "active:speed_change/speed_steps/seed=0: stored 162 episodes" in output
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
    assert "active:kick_experience/kicks/seed=0: stored 51 episodes" in output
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
    assert "active:brake_experience/brakes/seed=0: stored 297 episodes" in output
    data = json.loads(
        (work / "runs" / "brake_skill" / "report" / "report.json").read_text(encoding="utf-8")
    )
    s = data["summaries"]
    assert list(s) == ["brake_problem", "physics", "full_brake"]
    # Observed (task seed 5): the learned brake stops within 10 cm of the point on 0.68 of
    # the tasks, braking as hard as it can always stops short. How well the learned brake
    # does depends on the episodes it learned from: over collection seeds 0-4 it scored 0.68,
    # 0.78, 1.0, 1.0, 0.92 (0.78, 1.0, 0.95, 0.93, 1.0 with the draws of two words a pair
    # and libm's arc; 0.97, 0.70, 0.87, 0.88, 0.63 with numpy's standard_normal before
    # those), so the bound is a floor under all fifteen, not the observed figure.
    assert s["brake_problem"]["success_rate"] >= 0.6
    assert s["full_brake"]["success_rate"] == 0.0
    assert s["full_brake"]["outcomes"] == {"stopped_short": 60}
    assert abs(s["brake_problem"]["stop_error_median"]) < 15.0  # cm


def test_run_says_when_no_task_uses_a_routine_it_learned(work: Path) -> None:
    specs = work / "brake_skill"
    shutil.copytree(REPO / "tests" / "data" / "brake_skill", specs)
    spec = specs / "brake.yaml"
    text = spec.read_text(encoding="utf-8")
    learned = "  - {name: learned, learned_from: [brake_problem]}\n"
    assert learned in text
    spec.write_text(text.replace(learned, ""), encoding="utf-8")
    output = _invoke("run", str(specs))
    assert "learned brake_problem: " in output
    assert output.splitlines()[-1].startswith(
        "nothing evaluated: no control task declares an evaluation and uses a routine learned "
        "from these problems"
    )
    assert not (work / "runs" / "brake_skill" / "report").exists()


def _screen(stream: bytes) -> list[str]:
    """The lines a terminal shows at the end of `stream`: text, carriage returns, newlines,
    and the two controls a transient progress bar erases itself with (cursor up, erase
    line); other control sequences change nothing on screen."""
    lines = [""]
    row, col = 0, 0
    for token in re.findall(rb"\x1b\[[0-9;?]*[A-Za-z]|\r\n|\r|\n|[^\x1b\r\n]+", stream):
        if token in (b"\n", b"\r\n"):
            row, col = row + 1, 0
            if row == len(lines):
                lines.append("")
        elif token == b"\r":
            col = 0
        elif token.startswith(b"\x1b["):
            if token.endswith(b"A"):
                row = max(0, row - int(token[2:-1] or b"1"))
            elif token == b"\x1b[2K":
                lines[row] = ""
        else:
            text = token.decode("utf-8", "replace")
            line = lines[row].ljust(col)
            lines[row] = line[:col] + text + line[col + len(text) :]
            col += len(text)
    return [line for line in lines if line.strip()]


def _in_a_terminal(*args: str, cwd: Path) -> list[str]:
    """Run rpllearn in a pseudo-terminal (so progress bars are live); the final screen."""
    import os
    import pty
    import subprocess
    import sys

    main, child = pty.openpty()
    env = {**os.environ, "COLUMNS": "160", "LINES": "50", "TERM": "xterm"}
    cmd = [sys.executable, "-m", "rpllearn", *args]
    proc = subprocess.Popen(cmd, stdin=child, stdout=child, stderr=child, cwd=cwd, env=env)
    os.close(child)
    out = b""
    while True:
        try:
            chunk = os.read(main, 65536)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    os.close(main)
    assert proc.wait(timeout=600) == 0, out.decode("utf-8", "replace")
    assert b"\x1b[2K" in out  # the bars were live, and erased
    return _screen(out)


BAR = "━"


def test_run_shows_one_stage_at_a_time_and_a_line_as_each_finishes(work: Path) -> None:
    args = ("run", str(SPIN), "--tasks", "4", "--lanes", "16", "--shard-size", "16")
    screen = _in_a_terminal(*args, cwd=work)
    assert not [line for line in screen if BAR in line], screen  # every bar is gone
    stages = [line for line in screen if not line.startswith("|")]
    assert stages[0] == "compiled spin_skill: 11 documents -> build/spin_skill", screen
    assert stages[1].startswith("active:spin_experience/spins/seed=0: stored 90 episodes (")
    assert stages[2].startswith("learned spin_problem: 63 experiences")
    assert stages[3] == "evaluated face_heading (4 test tasks, seed 3):"
    assert stages[-1] == "report and plots in runs/spin_skill/report"

    again = [line for line in _in_a_terminal(*args, cwd=work) if not line.startswith("|")]
    assert again[0] == "compile spin_skill: build/spin_skill is up to date (11 documents)"
    assert again[1] == (
        "active:spin_experience/spins/seed=0: already complete, 90 episodes stored before; "
        "nothing to collect -> experiences.duckdb"
    )


class _Recorder:
    """A RunObserver that records what it is told, and checks that no two stages overlap."""

    def __init__(self) -> None:
        self.events: list[str] = []
        self.open: str | None = None

    @contextmanager
    def _stage(self, name: str) -> Iterator[Callable[..., None]]:
        assert self.open is None, f"{name} started while {self.open} is shown"
        self.open = name
        self.events.append(f"start {name}")
        yield lambda *_args: None
        self.open = None

    def _done(self, name: str) -> None:
        assert self.open is None, f"{name} finished inside {self.open}"
        self.events.append(f"done {name}")

    def collecting(self, experience_class: str, distribution: str, total: int) -> Any:
        return self._stage(f"collect {experience_class}/{distribution} of {total}")

    def collected(self, report: CollectReport) -> None:
        self._done(f"collect {report.run_key}")

    def learning(self, problem: str, cycles: int) -> Any:
        return self._stage(f"learn {problem}")

    def learned(self, routine: LearnedRoutine) -> None:
        self._done(f"learn {routine.problem}")

    def evaluating(self, task: str) -> Any:
        return self._stage(f"evaluate {task}")

    def evaluated(self, report: EvalReport, out: Path) -> None:
        self._done(f"evaluate {report.task} -> {out.name}")


def test_run_all_reports_each_stage_after_it_finished(work: Path) -> None:
    compiled = compile_stage([SPIN]).compiled
    seen = _Recorder()
    options = RunOptions(lanes=16, shard_size=32, n_tasks=3, task_seed=8)
    result = run_all(compiled, work / "e.duckdb", work / "out", options, seen)
    assert seen.events == [
        "start collect spin_experience/spins of 90",
        "done collect active:spin_experience/spins/seed=0",
        "start learn spin_problem",
        "done learn spin_problem",
        "start evaluate face_heading",
        "done evaluate face_heading -> report",
    ]
    assert (result.reports[0].n_tasks, result.reports[0].seed) == (3, 8)
    assert (work / "out" / "models" / "spin_problem.npz").is_file()


def test_a_summary_says_whether_a_collection_was_complete_or_resumed() -> None:
    key = "active:c/d/seed=0"
    done = collect_summary(CollectReport(key, 90, skipped=90), Path("e.duckdb"))
    assert (
        done
        == f"{key}: already complete, 90 episodes stored before; nothing to collect -> e.duckdb"
    )
    resumed = CollectReport(key, 90, stored=58, skipped=32, status=Counter(succeeded=58))
    line = collect_summary(resumed, Path("e.duckdb"))
    assert line.startswith(f"{key}: resumed with 32 of 90 stored before, stored 58 episodes (")
    fresh = collect_summary(CollectReport(key, 90, stored=90), Path("e.duckdb"))
    assert fresh.startswith(f"{key}: stored 90 episodes (") and "resumed" not in fresh
