"""One flag convention across the commands: the same option names and short flags for the
same thing, `run` taking the options of the stages it runs, and a report directory per
evaluation."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Annotated, Any

import pytest
import typer
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.cli.options import options_of
from tests.test_cli_help import COMMANDS, WIDE

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"


def _options(cmd: Any) -> dict[str, Any]:
    """Visible options by their long name."""
    return {
        next(o for o in p.opts if o.startswith("--")): p
        for p in cmd.params
        if p.param_type_name == "option" and not p.hidden
    }


def test_an_option_name_has_the_same_short_flag_in_every_command() -> None:
    shorts: dict[str, set[tuple[str, ...]]] = defaultdict(set)
    for cmd in COMMANDS.values():
        for name, p in _options(cmd).items():
            shorts[name].add(tuple(sorted(o for o in p.opts if not o.startswith("--"))))
    differing = {name: s for name, s in shorts.items() if len(s) > 1}
    assert differing == {}
    assert shorts["--out"] == {("-o",)}
    assert shorts["--problem"] == {("-p",)}
    assert shorts["--experience-class"] == {("-e",)}


# The options the stages share are one definition each: the same help wherever they appear.
SHARED = ["--db", "--lanes", "--shard-size", "--shard-steps", "--executor", "--address"]
SHARED += ["--problem", "--tasks", "--task-seed", "--baseline"]


@pytest.mark.parametrize("name", SHARED)
def test_a_shared_option_means_the_same_everywhere(name: str) -> None:
    helps = {
        command: _options(cmd)[name].help
        for command, cmd in COMMANDS.items()
        if name in _options(cmd) and not (name == "--db" and command == "evaluate")
    }
    assert len(helps) >= 2, helps
    assert len(set(helps.values())) == 1, helps


def test_run_takes_the_options_of_the_stages_it_runs() -> None:
    run = set(_options(COMMANDS["run"]))
    collect = set(_options(COMMANDS["collect"])) - {"--experience-class", "--distribution"}
    collect -= {"--passive", "--param"}  # passive mode reads a log; run collects actively
    learn = set(_options(COMMANDS["learn"]))
    evaluate = set(_options(COMMANDS["evaluate"])) - {"--control-task", "--out"}
    assert collect | learn | evaluate <= run


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _fails(*args: str) -> str:
    result = CliRunner().invoke(app, list(args), env=WIDE)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    return result.output


@pytest.mark.parametrize(
    "problems",
    [["-p", "variant_1,nope"], ["-p", "variant_1", "--problem", "nope"], ["--problems", "nope"]],
    ids=["comma-separated", "repeated", "the former --problems"],
)
def test_evaluate_takes_problems_as_learn_does(problems: list[str], work: Path) -> None:
    assert "no learning problem named 'nope'" in _fails("evaluate", str(AGILO), *problems)


def test_learn_takes_comma_separated_problems(work: Path) -> None:
    output = _fails("learn", str(AGILO), "-p", "nope,variant_1", "--db", "missing.duckdb")
    assert "no learning problem named 'nope'" in output


def _invoke(*args: str) -> str:
    result = CliRunner().invoke(app, list(args), env=WIDE)
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.slow
def test_each_evaluation_writes_its_own_report_directory(work: Path) -> None:
    _invoke("run", str(SPIN), "--tasks", "4", "--lanes", "64")
    run_report = work / "runs" / "spin_skill" / "report" / "report.json"
    written_by_run = run_report.read_text(encoding="utf-8")
    assert json.loads(written_by_run)["n_tasks"] == 4

    models = work / "runs" / "spin_skill" / "models"
    first = _invoke("evaluate", str(SPIN), "--tasks", "3", "--models", str(models))
    again = _invoke("evaluate", str(SPIN), "--tasks", "3", "--task-seed", "5")
    evaluations = work / "runs" / "spin_skill" / "evaluations" / "face_heading"
    # the declared seed of face_heading is 3
    declared = evaluations / "spin_problem-seed3-tasks3" / "report.json"
    other = evaluations / "spin_problem-seed5-tasks3" / "report.json"
    assert f"report: {declared.relative_to(work).parent / 'report.md'}" in first
    assert f"report: {other.relative_to(work).parent / 'report.md'}" in again
    assert (json.loads(declared.read_text(encoding="utf-8"))["seed"]) == 3
    assert (json.loads(other.read_text(encoding="utf-8"))["seed"]) == 5
    assert run_report.read_text(encoding="utf-8") == written_by_run  # run's report stays

    chosen = work / "mine"
    _invoke("evaluate", str(SPIN), "--tasks", "2", "--models", str(models), "-o", str(chosen))
    assert json.loads((chosen / "report.json").read_text(encoding="utf-8"))["n_tasks"] == 2


def _pair(lo: int = 1, hi: Annotated[int, typer.Option("--hi", min=2)] = 9) -> tuple[int, int]:
    return (lo, hi)


def test_a_command_gets_what_its_option_group_makes_of_its_options() -> None:
    got: list[Any] = []
    demo = typer.Typer()

    @demo.command()
    @options_of(bounds=_pair)
    def show(name: str, *, bounds: tuple[int, int], loud: bool = False) -> None:
        got.append((name, bounds, loud))

    runner = CliRunner()
    assert runner.invoke(demo, ["x", "--lo", "3", "--loud"]).exit_code == 0
    assert got == [("x", (3, 9), True)]
    # the group's options stand where its parameter does, with their own declarations
    help_text = runner.invoke(demo, ["--help"], env=WIDE).output
    assert help_text.index("--lo") < help_text.index("--hi") < help_text.index("--loud")
    assert runner.invoke(demo, ["x", "--hi", "1"]).exit_code == 2  # min=2 holds
    assert "bounds" not in help_text
