"""`rpllearn fit-robot`: the Robot document and the report; misfits warn, bad logs exit 2."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import compile_project
from rpllearn.sim import PioneerParams

from .conftest import AGILO, MakeLog


@pytest.mark.slow
def test_fit_robot_writes_a_robot_document_in_the_projects_units(
    agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    truth = dataclasses.replace(
        agilo_params, max_trans_accel=1.1, max_rot_accel=4.0, latency_cycles=2
    )
    logs = [make_log(tmp_path / f"run{i}.jsonl", truth, seed=i, episodes=6) for i in (1, 2)]
    out = tmp_path / "fitted" / "robot.yaml"
    args = ["fit-robot", str(AGILO), "--log", str(logs[0]), "--log", str(logs[1])]
    result = CliRunner().invoke(app, [*args, "--out", str(out), "--boot", "50"])
    assert result.exit_code == 0, result.output
    assert "max_trans_accel: 1.09" in result.output or "max_trans_accel: 1.1" in result.output
    assert "warning" not in result.output
    text = out.read_text()
    assert "run1.jsonl (6 episodes, 900 steps)" in text
    assert "Model check: the simulator's model fits the logs" in text
    doc = yaml.safe_load(text)
    value, unit = doc["max_trans_accel"].split()
    assert (float(value), unit) == (pytest.approx(1.1, rel=0.02), "m/s**2")
    assert f"#   max_trans_accel: {float(value):.4g} ± " in text
    assert doc["kind"] == "Robot" and doc["name"] == "pioneer1"
    assert doc["command_latency"] == "0.2 s"
    assert doc["perception_noise_theta"].endswith(" deg")  # as specs/agilo writes it
    assert doc["perception_noise_omega"].endswith(" deg/s")
    # The report beside it.
    report = json.loads(out.with_suffix(".fit.json").read_text())
    assert report["model_fits"] is True
    accel = report["parameters"]["max_trans_accel"]
    assert accel["low"] <= 1.1 <= accel["high"]
    assert accel["unit"] == "m/s**2" and accel["current"] == 1.5
    assert [r["quantity"] for r in report["residuals"]] == ["v", "omega", "x", "y", "theta"]
    assert "| max_rot_accel | 4." in out.with_suffix(".fit.md").read_text()
    assert out.with_suffix(".fit.png").stat().st_size > 10_000
    # The document is a valid Robot for the project: swap it in.
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    world = (spec / "robot.yaml").read_text().split("---", 1)[1]
    (spec / "robot.yaml").write_text(text + "---" + world)
    robot = compile_project([spec]).ir.robot
    assert robot.latency_cycles == 2
    assert robot.max_trans_accel == pytest.approx(1.1, rel=0.01)


@pytest.mark.slow
def test_a_misfit_warns_and_says_so_in_the_document(
    agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "lag.jsonl", agilo_params, seed=3, lag=True)
    out = tmp_path / "robot.yaml"
    result = CliRunner().invoke(
        app, ["fit-robot", str(AGILO), "--log", str(log), "--out", str(out), "--boot", "5"]
    )
    assert result.exit_code == 0, result.output
    assert "warning: THE SIMULATOR'S MODEL DOES NOT FIT THE LOGS" in result.output
    assert "# WARNING: THE SIMULATOR'S MODEL DOES NOT FIT THE LOGS" in out.read_text()
    assert "**WARNING" in out.with_suffix(".fit.md").read_text()


def test_a_bad_log_exits_2_naming_the_file_and_line(
    agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "a.jsonl", agilo_params, seed=0, episodes=2, steps=40)
    lines = log.read_text().splitlines()
    lines[4] = "{not json"
    log.write_text("\n".join(lines) + "\n")
    result = CliRunner().invoke(
        app, ["fit-robot", str(AGILO), "--log", str(log), "--out", str(tmp_path / "r.yaml")]
    )
    assert result.exit_code == 2, result.output
    assert f"error: {log}:5: invalid JSON" in result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "r.yaml").exists()


def test_an_unknown_command_timing_is_a_usage_error(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app,
        ["fit-robot", str(AGILO), "--log", str(tmp_path / "x.jsonl"), "--commands", "late"],
        env={"COLUMNS": "300"},
    )
    assert result.exit_code == 2, result.output
    assert "'late' is not one of 'issued', 'in-force'" in result.output


def test_the_projects_own_robot_yaml_is_not_overwritten(tmp_path: Path) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    before = (spec / "robot.yaml").read_text()
    result = CliRunner().invoke(
        app,
        ["fit-robot", str(spec), "--log", "x.jsonl", "--out", str(spec / "robot.yaml")],
    )
    assert result.exit_code == 2, result.output
    assert "is a file of the project" in result.output
    assert (spec / "robot.yaml").read_text() == before
