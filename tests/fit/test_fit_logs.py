"""Reading logs for the fit: bound by meaning, in declared units; bad logs are located."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.ir import ProjectIR
from rpllearn.fit import FitError, FitLogError, fit_robot, read_logs, synth
from rpllearn.logio import LogKeys, parse_jsonl, write_paper
from rpllearn.sim import PioneerParams

from .conftest import MakeLog


def test_declared_units_are_converted_to_si(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "a.jsonl", agilo_params, seed=0, episodes=2, steps=40)
    first = json.loads(log.read_text().splitlines()[1])
    logs = read_logs(agilo_ir, [log])
    ep = logs.episodes[0]
    assert ep.line == 2  # the start record is line 1
    assert ep.theta[0] == pytest.approx(np.deg2rad(first["theta"]))  # agilo logs degrees
    assert ep.cmd_omega[0] == pytest.approx(np.deg2rad(first["c_rot"]))
    assert ep.v[0] == pytest.approx(first["v_trans"])
    assert logs.dt == pytest.approx(0.1)
    assert logs.files == ((str(log), 2, 80),)


def test_the_papers_format_reads_like_json_lines(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    jsonl = make_log(tmp_path / "a.jsonl", agilo_params, seed=1, episodes=2, steps=40)
    keys = LogKeys.of(agilo_ir.percept, agilo_ir.control)
    paper = tmp_path / "a.log"
    paper.write_text("".join(write_paper(e, keys) for e in parse_jsonl(jsonl.read_text(), keys)))
    a, b = read_logs(agilo_ir, [jsonl]), read_logs(agilo_ir, [paper])
    assert [e.line for e in b.episodes] == [2, 84]
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        assert np.array_equal(ea.x, eb.x)
        assert np.array_equal(ea.cmd_v, eb.cmd_v)


def test_a_malformed_line_is_an_error_at_its_line(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "a.jsonl", agilo_params, seed=0, episodes=2, steps=40)
    lines = log.read_text().splitlines()
    lines[6] = lines[6][:-5]  # cut off the end of line 7
    log.write_text("\n".join(lines) + "\n")
    with pytest.raises(FitLogError, match="invalid JSON") as info:
        read_logs(agilo_ir, [log])
    assert (info.value.path, info.value.line) == (str(log), 7)
    assert str(info.value).startswith(f"{log}:7: ")


def test_a_missing_value_is_an_error_at_its_line(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "a.jsonl", agilo_params, seed=0, episodes=2, steps=40)
    lines = log.read_text().splitlines()
    rec = json.loads(lines[9])
    del rec["v_rot"]
    lines[9] = json.dumps(rec)
    log.write_text("\n".join(lines) + "\n")
    with pytest.raises(FitLogError, match=r":10: 'v_rot' must be a number"):
        read_logs(agilo_ir, [log])


def test_a_too_short_log_is_an_error_naming_it(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "short.jsonl", agilo_params, seed=0, episodes=1, steps=30)
    with pytest.raises(FitLogError, match="too short: 24 usable cycles") as info:
        read_logs(agilo_ir, [log])
    assert info.value.line == 32  # the end record
    # A too-short episode among long ones is skipped and reported.
    ok = make_log(tmp_path / "ok.jsonl", agilo_params, seed=0, episodes=1, steps=100)
    text = ok.read_text() + "\n".join(log.read_text().splitlines()[:6]) + "\n"
    text += json.dumps({"record": "end", "status": None}) + "\n"
    ok.write_text(text)
    logs = read_logs(agilo_ir, [ok])
    assert logs.skipped == ((str(ok), 104, 5),)


def test_irregular_time_stamps_are_an_error_at_their_line(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    log = make_log(tmp_path / "a.jsonl", agilo_params, seed=0, episodes=2, steps=40)
    lines = log.read_text().splitlines()
    for i in range(20, 41):  # a dropped cycle: every later step of the episode shifts
        rec = json.loads(lines[i])
        rec["t"] += 0.1
        lines[i] = json.dumps(rec)
    log.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        FitLogError,
        match=r":21: irregular time stamps: t = 2 s comes 0.2 s after",
    ):
        read_logs(agilo_ir, [log])


def test_a_project_without_velocity_commands_cannot_be_fitted(agilo_ir: ProjectIR) -> None:
    import dataclasses

    ir = dataclasses.replace(agilo_ir, control=("c_trans",))
    with pytest.raises(FitError, match=r"command\(robot\), dim rotational \('c_rot' is not in"):
        read_logs(ir, [Path("nothing.jsonl")])


def test_commands_in_force_are_shifted_back(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, tmp_path: Path
) -> None:
    # Written as rpllearn collect records: each step's command is the one in force while its
    # percept was taken, i.e. the one given a cycle before.
    rng = np.random.default_rng(4)
    c_v, c_w = synth.random_commands(rng, 150, 12, 1.2, 7.0)
    trace = synth.simulate_pioneer(agilo_params, c_v, c_w, rng)
    late = np.vstack([np.zeros((1, 12)), c_v[:-1]]), np.vstack([np.zeros((1, 12)), c_w[:-1]])
    shifted = synth.Trace(**{**trace.__dict__, "cmd_v": late[0], "cmd_omega": late[1]})
    log = synth.write_log(tmp_path / "c.jsonl", agilo_ir, synth.experiences(agilo_ir, shifted))
    issued = fit_robot(agilo_ir, [log], n_boot=0)
    in_force = fit_robot(agilo_ir, [log], n_boot=0, command_timing="in-force")
    assert in_force.parameters["latency_cycles"].value == agilo_params.latency_cycles
    assert issued.parameters["latency_cycles"].value == agilo_params.latency_cycles - 1


def test_a_stream_of_courses_is_cut_where_its_time_goes_back(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    marked = make_log(tmp_path / "a.jsonl", agilo_params, seed=2, episodes=3, steps=40)
    steps = [
        line
        for line in marked.read_text().splitlines()
        if json.loads(line).get("record", "step") == "step"
    ]
    stream = tmp_path / "stream.jsonl"  # no start or end records, as evaluate writes courses
    stream.write_text("\n".join(steps) + "\n")
    a, b = read_logs(agilo_ir, [marked]), read_logs(agilo_ir, [stream])
    assert [e.line for e in b.episodes] == [1, 41, 81]
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        assert np.array_equal(ea.t, eb.t)
        assert np.array_equal(ea.v, eb.v)
    # a jump forward within a course is still irregular
    rows = [json.loads(line) for line in steps]
    rows[10]["t"] += 0.5
    stream.write_text("".join(json.dumps(r) + "\n" for r in rows))
    with pytest.raises(FitLogError, match="irregular time stamps") as info:
        read_logs(agilo_ir, [stream])
    assert info.value.line == 11
