"""Logs for passive mode: the paper's format read as the stream of s-expressions it is (the
paper's own excerpt included), numbers written without round-off artefacts, detect
parameters taken from the log, and a passive run that finds nothing says why and stores
nothing."""

from __future__ import annotations

import contextlib
import json
import math
import shutil
from pathlib import Path
from types import SimpleNamespace

import duckdb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled, compile_project, ensure_compiled
from rpllearn.errors import TrainError
from rpllearn.evaluate.report import _write_logs
from rpllearn.fit import read_logs, synth
from rpllearn.learn.problem import select_training_set
from rpllearn.logio import (
    LogFormatError,
    LogKeys,
    RawExperience,
    RawStep,
    log_number,
    parse_jsonl,
    parse_paper,
    write_jsonl,
    write_paper,
)
from rpllearn.runtime.binding import pioneer_params
from rpllearn.runtime.executor import collect_passive
from rpllearn.runtime.passive import detect_episodes

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
EXCERPT = REPO / "tests" / "data" / "logs" / "paper_section_3_2.log"
# specs/agilo's percept and control signal vectors
KEYS = LogKeys.of(("x", "y", "theta", "v_trans", "v_rot"), ("c_trans", "c_rot"))
# The values the excerpt gives the detect parameters of nav_experience: its start pose and
# its last heading.
EXCERPT_PARAMS = {"x_s": -4.3, "y_s": -2.4, "theta_s": 0.85, "theta_end": 2.19}
PERCEPT = "(Percept :T {t} :X 1 :Y 2 :THETA 3 :V-TRANS 4 :V-ROT 5)"
COMMAND = "(Command :C-TRANS 0.5 :C-ROT -10)"
STEP = '{"t": %s, "x": 1, "y": 2, "theta": 3, "v_trans": 4, "v_rot": 5%s}'
WITH_COMMAND = ', "c_trans": 6, "c_rot": 7'


@pytest.fixture(scope="module")
def agilo() -> Compiled:
    return ensure_compiled([AGILO])


def excerpt() -> RawExperience:
    (exp,) = parse_paper(EXCERPT.read_text(encoding="utf-8"), KEYS)
    return exp


def count(db: Path, sql: str) -> object:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        row = con.execute(sql).fetchone()
        assert row is not None
        return row[0]


# --- the paper's format -------------------------------------------------------------------


def test_the_keys_are_the_agilo_specs(agilo: Compiled) -> None:
    assert LogKeys.of(agilo.ir.percept, agilo.ir.control) == KEYS


def test_the_papers_excerpt_reads_as_printed() -> None:
    exp = excerpt()
    assert (exp.exp_class, exp.exp_id, exp.status, exp.params) == (
        "nav-experience",
        5,
        "success",
        {},
    )
    assert [s.t for s in exp.steps] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    printed = {
        1: (-4.3, -2.4, 0.85, 0.73, 0.07),
        2: (-4.25, -2.49, 0.96, 0.72, 2.17),
        8: (-3.83, -2.48, 2.19, 0.72, 2.04),
    }
    for t, values in printed.items():
        assert tuple(exp.steps[t - 1].percept.values()) == values
    assert all(s.command == {"c_trans": 0.75, "c_rot": 17.0} for s in exp.steps[:-1])
    assert exp.steps[-1].command == {}  # the last Percept, right before (end-raw-exp ...)
    # several forms on a line, a Command over three lines: each step knows its line
    assert [s.line for s in exp.steps] == [8, 10, 12, 13, 14, 15, 16, 21]


@pytest.mark.parametrize(
    "layout",
    [
        lambda text: text,
        lambda text: " ".join(text.split()),  # all on one line
        lambda text: "\n".join(text.split()),  # every token on a line of its own
        lambda text: text.replace(")", ") ; a comment\n"),
        lambda text: text.lower(),  # as a Lisp reader reads names, in any case
        lambda text: text.replace(" ", "\t\t").replace("\n", "\r\n\n"),
    ],
    ids=["one-form-a-line", "one-line", "token-a-line", "comments", "lower-case", "whitespace"],
)
def test_any_layout_reads_the_same(layout: object) -> None:
    exp = excerpt()
    text = write_paper(exp, KEYS)
    assert callable(layout)
    assert parse_paper(layout(text), KEYS) == [exp]


def test_a_final_percept_without_command_is_written_and_read_back() -> None:
    exp = excerpt()
    paper = write_paper(exp, KEYS).splitlines()
    assert paper[-2:] == [
        "(Percept :T 8.0 :X -3.83 :Y -2.48 :THETA 2.19 :V-TRANS 0.72 :V-ROT 2.04)",
        "(end-raw-exp :SUCCESS)",
    ]
    jsonl = write_jsonl(exp, KEYS)
    last = json.loads(jsonl.splitlines()[-2])
    assert "c_trans" not in last and "c_rot" not in last and last["t"] == 8.0
    assert parse_jsonl(jsonl, KEYS) == [exp]


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        (
            f"(start-raw-exp :EXP-ID 1)\n{PERCEPT.format(t=0)}\n{PERCEPT.format(t=1)} {COMMAND}\n"
            "(end-raw-exp)",
            2,
            "a Percept without its Command",
        ),
        (f"{PERCEPT.format(t=0)} {COMMAND}\n{PERCEPT.format(t=1)}\n", 2, "without its Command"),
        (
            f"(start-raw-exp :EXP-ID 1) {PERCEPT.format(t=0)} {COMMAND}\n\n"
            "  (Percept :T 1 :X 1 :Y 2\n    :THETA three :V-TRANS 4 :V-ROT 5)",
            4,
            ":THETA is not a number: 'three' (column 12)",
        ),
        (f"{PERCEPT.format(t=0)} {COMMAND})", 1, "a ')' that closes nothing (column 88)"),
        ("\n(start-raw-exp :EXP-ID 1\n\n(end-raw-exp)", 2, "a '(' that is never closed (column 1)"),
        ('(start-raw-exp :EXP-CLASS "nav', 1, "a string that never ends (column 27)"),
        ("(start-raw-exp :EXP-CLASS)", 1, ":EXP-CLASS has no value"),
        ("(start-raw-exp :PARAMS (:X-S near))", 1, ":X-S is not a number: 'near'"),
        (f"(start-raw-exp :EXP-ID 1) {COMMAND}", 1, "Command without a Percept"),
    ],
    ids=[
        "percept-percept",
        "stream-ends-in-percept",
        "form-over-lines",
        "stray-close",
        "never-closed",
        "string",
        "no-value",
        "params",
        "command-first",
    ],
)
def test_errors_name_the_line_in_any_layout(text: str, line: int, message: str) -> None:
    with pytest.raises(LogFormatError) as info:
        parse_paper(text, KEYS)
    assert info.value.line == line
    assert message in str(info.value)
    assert str(info.value).startswith(f"line {line}: ")


@pytest.mark.parametrize(
    ("lines", "line"),
    [
        ([STEP % (0, ""), STEP % (1, WITH_COMMAND)], 1),  # a step without command, then one
        ([STEP % (0, WITH_COMMAND), STEP % (1, "")], 2),  # a stream that ends in one
        (['{"record": "start", "exp_id": 1}', STEP % (0, ""), '{"record": "start"}'], 2),
    ],
)
def test_a_json_lines_step_without_command_must_end_its_experience(
    lines: list[str], line: int
) -> None:
    with pytest.raises(LogFormatError, match=f"^line {line}: a step without its command"):
        parse_jsonl("\n".join(lines), KEYS)
    marked = ['{"record": "start", "exp_id": 1}', STEP % (0, WITH_COMMAND), STEP % (1, "")]
    (exp,) = parse_jsonl("\n".join([*marked, '{"record": "end"}']), KEYS)
    assert [bool(s.command) for s in exp.steps] == [True, False]


def test_only_an_experiences_last_step_may_be_written_without_command() -> None:
    step = excerpt().steps[-1]
    for exp in (RawExperience(exp_id=1, steps=[step, step]), RawExperience(steps=[step])):
        for write in (write_paper, write_jsonl):
            with pytest.raises(ValueError, match="has no command"):
                write(exp, KEYS)


def test_the_start_marker_carries_the_parameters() -> None:
    text = "(start-raw-exp :EXP-ID 1 :PARAMS (:X-S -4.3 :THETA-END 2.19)) (end-raw-exp)"
    (exp,) = parse_paper(text, KEYS)
    assert exp.params == {"x_s": -4.3, "theta_end": 2.19}
    assert write_paper(exp, KEYS).splitlines()[0] == (
        "(start-raw-exp :EXP-ID 1 :PARAMS (:X-S -4.3 :THETA-END 2.19))"
    )
    assert json.loads(write_jsonl(exp, KEYS).splitlines()[0])["params"] == exp.params
    assert parse_jsonl(write_jsonl(exp, KEYS), KEYS) == [exp]
    # a class name that is no plain symbol is written as a string
    named = RawExperience('a "b" (c)', 2, "succeeded", [excerpt().steps[0]])
    assert parse_paper(write_paper(named, KEYS), KEYS) == [named]


# --- numbers as written ---------------------------------------------------------------------


def test_numbers_are_written_without_round_off_artefacts() -> None:
    t = 0.1 + 0.2
    assert t == 0.30000000000000004
    step = RawStep(t, {n: 1 / 3 for n, _ in KEYS.percept}, {"c_trans": 0.7 + 0.1, "c_rot": 17.0})
    exp = RawExperience(exp_id=1, steps=[step])
    assert "(Percept :T 0.3 :X 0.333333333333 " in write_paper(exp, KEYS)
    assert "(Command :C-TRANS 0.8 :C-ROT 17.0)" in write_paper(exp, KEYS)
    record = json.loads(write_jsonl(exp, KEYS).splitlines()[1])
    assert (record["t"], record["c_trans"]) == (0.3, 0.8)


def test_an_hour_of_time_stamps_summed_cycle_by_cycle_reads_as_multiples_of_the_cycle() -> None:
    t, steps = 0.0, []
    for _ in range(36_000):  # 10 Hz
        steps.append(RawStep(t, {n: 0.0 for n, _ in KEYS.percept}, {"c_trans": 0, "c_rot": 0}))
        t += 0.1
    assert steps[-1].t != 3599.9  # the sum drifts
    for write, parse in ((write_paper, parse_paper), (write_jsonl, parse_jsonl)):
        (exp,) = parse(write(RawExperience(exp_id=0, steps=steps), KEYS), KEYS)
        assert [s.t for s in exp.steps] == [k / 10 for k in range(36_000)]


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(values=st.lists(finite, min_size=8, max_size=8))
def test_a_value_reads_back_within_the_documented_rounding(values: list[float]) -> None:
    percept = dict(zip(["x", "y", "theta", "v_trans", "v_rot"], values[1:6], strict=True))
    step = RawStep(values[0], percept, {"c_trans": values[6], "c_rot": values[7]})
    exp = RawExperience(exp_id=3, steps=[step])
    for write, parse in ((write_paper, parse_paper), (write_jsonl, parse_jsonl)):
        text = write(exp, KEYS)
        (back,) = parse(text, KEYS)
        got = [back.steps[0].t, *back.steps[0].percept.values(), *back.steps[0].command.values()]
        for x, y in zip(values, got, strict=True):
            assert abs(y - x) <= 5e-12 * abs(x)
            assert y == log_number(x)
        assert write(back, KEYS) == text  # rounding twice is rounding once


# --- passive mode ---------------------------------------------------------------------------


def test_the_papers_excerpt_is_one_episode_with_its_parameters(agilo: Compiled) -> None:
    found = detect_episodes(agilo, "nav_experience", [excerpt()], EXCERPT_PARAMS)
    assert found.n_episodes == 1 and found.batch is not None
    assert list(found.batch.episodes["status"]) == ["succeeded"]
    assert list(found.batch.episodes["n_steps"]) == [8]  # it ends at the last Percept
    # the last Percept's cycle is stored with the command in force, not with none
    assert found.batch.raw["c_trans"][-1] == 0.75
    assert found.batch.raw["c_rot"][-1] == pytest.approx(17.0)
    assert found.parameters() == (
        "x_s = -4.3 m, y_s = -2.4 m, theta_s = 0.85 deg, theta_end = 2.19 deg (given with --param)"
    )
    assert found.explain() is None and found.remarks() == []


def test_nothing_detected_is_explained(agilo: Compiled) -> None:
    found = detect_episodes(agilo, "nav_experience", [excerpt()])
    assert found.n_episodes == 0
    why = found.explain()
    assert why is not None
    assert why.startswith(
        "no nav_experience episode detected: the start condition `hypot(x - x_s, y - y_s) < "
        "0.05 m and abs(angle_diff(theta, theta_s)) < 2 deg` never held in its 8 steps "
        "(1 recording)\n"
        "  detect parameters: x_s = -5 m, y_s = -2.5 m, theta_s = 0 deg, theta_end = 170 deg "
        "(the spec's constants)\n"
        "  give their values with --param NAME=VALUE"
    )
    # started, but the recording ends first
    late = detect_episodes(
        agilo, "nav_experience", [excerpt()], {**EXCERPT_PARAMS, "theta_end": 90}
    )
    why = late.explain()
    assert why is not None
    assert "the start condition held at 1 of 8 cycles (1 recording), but none of the 1 " in why
    assert "`angle_diff(theta, theta_end) >= 0 deg`" in why
    empty = detect_episodes(agilo, "nav_experience", [])
    assert "the log holds no steps" in (empty.explain() or "")


def test_detect_parameters_come_from_the_log_unless_given(agilo: Compiled) -> None:
    exp = excerpt()
    exp.params = dict(EXCERPT_PARAMS)
    found = detect_episodes(agilo, "nav_experience", [exp])
    assert found.n_episodes == 1
    assert found.parameters().endswith("theta_end = 2.19 deg (recorded in the log)")
    assert found.batch is not None
    assert found.batch.episodes["param_theta_end"][0] == pytest.approx(2.19)
    # --param before the log, the log before the spec's constants
    exp.params = {"x_s": -4.3, "y_s": -2.4, "theta_end": 90.0}
    mixed = detect_episodes(agilo, "nav_experience", [exp], {"theta_end": 2.19})
    assert mixed.n_episodes == 1  # theta_s: the spec's 0 deg, within 2 deg of the start
    assert mixed.parameters() == (
        "x_s = -4.3 m (recorded in the log), y_s = -2.4 m (recorded in the log), "
        "theta_s = 0 deg (the spec's constant), theta_end = 2.19 deg (given with --param)"
    )


def test_a_log_with_nothing_to_detect_warns_and_stores_no_run(work: Path) -> None:
    turn = _course(1.0, 0.5, 31.0, 50, 50)  # SI; the log in declared units (deg)
    for name in ("theta", "v_rot", "c_rot"):
        turn[name] = np.degrees(turn[name])
    steps = [
        RawStep(0.1 * k, {n: float(turn[n][k]) for n, _ in KEYS.percept}, {}) for k in range(50)
    ]
    for k, step in enumerate(steps):
        step.command = {n: float(turn[n][k]) for n, _ in KEYS.command}
    log = work / "turn.jsonl"
    log.write_text(write_jsonl(RawExperience(exp_id=0, steps=steps), KEYS), encoding="utf-8")
    db = work / "p.duckdb"
    args = ["collect", str(AGILO), "-e", "nav_experience", "--passive", str(log), "--db", str(db)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f"warning: {log}: nothing stored; no nav_experience episode detected" in result.output
    assert "never held in its 50 steps (1 recording)" in result.output
    assert "(the spec's constants)" in result.output
    assert "stored 0 episodes" in result.output.strip().splitlines()[-1]
    assert count(db, "SELECT count(*) FROM runs") == 0

    params = {"x_s": 1.0, "y_s": 0.5, "theta_s": 31.0}  # where the turn starts
    result = CliRunner().invoke(app, [*args, *(f"--param={k}={v}" for k, v in params.items())])
    assert result.exit_code == 0, result.output
    assert (
        "detect parameters: x_s = 1 m (given with --param), y_s = 0.5 m (given with --param), "
        "theta_s = 31 deg (given with --param), theta_end = 170 deg (the spec's constant)\n"
    ) in result.output
    assert "stored 1 episodes" in result.output
    assert "warning" not in result.output
    assert count(db, "SELECT count(*) FROM runs") == 1


def _course(x: float, y: float, theta_deg: float, steps: int, n: int) -> dict[str, np.ndarray]:
    """A constant-command turn from a pose (SI), `steps` cycles long, NaN to `n`."""
    dt, v, omega = 0.1, 0.5, math.radians(40.0)
    th = math.radians(theta_deg) + omega * dt * np.arange(steps)
    xs = x + np.concatenate([[0.0], np.cumsum(v * dt * np.cos(th[:-1]))])
    ys = y + np.concatenate([[0.0], np.cumsum(v * dt * np.sin(th[:-1]))])
    cols = {"x": xs, "y": ys, "theta": th, "v_trans": np.full(steps, v)}
    cols |= {"v_rot": np.full(steps, omega), "c_trans": np.full(steps, v)}
    cols["c_rot"] = np.full(steps, omega)
    return {k: np.concatenate([a, np.full(n - steps, np.nan)]) for k, a in cols.items()}


def _two_courses(agilo: Compiled, tmp_path: Path) -> Path:
    """The log of two courses that turn from 31 and 45 deg past theta_end (170 deg) at
    40 deg/s, as an evaluation writes it."""
    a, b = _course(1.0, 0.5, 31.0, 50, 60), _course(-2.0, 1.0, 45.0, 60, 60)
    trace = {k: np.column_stack([a[k], b[k]]) for k in a}
    result = SimpleNamespace(episodes={"fake": SimpleNamespace(n_recorded=2, trace=trace, dt=0.1)})
    (path,) = _write_logs(agilo, result, tmp_path, 2)  # type: ignore[arg-type]
    return path


def test_course_logs_record_the_start_pose_and_passive_mode_uses_it(
    agilo: Compiled, tmp_path: Path
) -> None:
    path = _two_courses(agilo, tmp_path)
    records = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    starts = [r for r in records if r["record"] == "start"]
    assert [(r["exp_id"], r["params"]) for r in starts] == [
        (0, {"x_s": 1.0, "y_s": 0.5, "theta_s": 31.0}),
        (1, {"x_s": -2.0, "y_s": 1.0, "theta_s": 45.0}),
    ]
    assert [r["t"] for r in records if r["record"] == "step"][:4] == [0.0, 0.1, 0.2, 0.3]

    report = collect_passive(agilo, tmp_path / "p.duckdb", "nav_experience", path)
    assert report.stored == 2 and report.detection is not None
    assert report.detection.parameters() == (
        "x_s = -2 .. 1 m (recorded in the log, 2 recordings), y_s = 0.5 .. 1 m (recorded in "
        "the log, 2 recordings), theta_s = 31 .. 45 deg (recorded in the log, 2 recordings), "
        "theta_end = 170 deg (the spec's constant)"
    )
    # 139 deg at 4 deg a cycle, and 125 deg: the cycle that reaches theta_end ends each
    assert list(report.detection.batch.episodes["n_steps"]) == [36, 33]  # type: ignore[union-attr]

    # The same courses one after another without markers: each a recording of its own (its
    # time goes back where the next begins), at the spec's start pose: nothing detected.
    stream = tmp_path / "stream.jsonl"
    stream.write_text(
        "".join(json.dumps(r) + "\n" for r in records if r["record"] == "step"), encoding="utf-8"
    )
    again = collect_passive(agilo, tmp_path / "p.duckdb", "nav_experience", stream)
    assert again.stored == 0 and again.detection is not None
    assert "never held in its 110 steps (2 recordings)" in (again.detection.explain() or "")


def test_an_episode_whose_recording_ends_first_is_left_out_and_said_so(
    agilo: Compiled, tmp_path: Path
) -> None:
    path = _two_courses(agilo, tmp_path)
    lines = path.read_text(encoding="utf-8").splitlines()
    # the second course without its last 30 steps: it never turns as far as theta_end
    second = max(i for i, line in enumerate(lines) if json.loads(line)["record"] == "start")
    steps = [i for i, line in enumerate(lines) if json.loads(line)["record"] == "step"]
    cut = [i for i in steps if i > second][-30:]
    path.write_text("\n".join(x for i, x in enumerate(lines) if i not in cut) + "\n", "utf-8")
    report = collect_passive(agilo, tmp_path / "p.duckdb", "nav_experience", path)
    assert report.stored == 1 and report.detection is not None
    assert report.detection.unfinished == 1
    assert report.detection.remarks() == [
        "1 more episode started but its recording ended before the end condition "
        "`angle_diff(theta, theta_end) >= 0 deg` or a failure held, so it is not stored (an "
        "active run ends such episodes as plan_finished or too_long)"
    ]


def test_fit_reads_any_layout_and_drops_steps_without_command(tmp_path: Path) -> None:
    ir = compile_project([AGILO]).ir
    rng = np.random.default_rng(0)
    c_v, c_w = synth.random_commands(rng, 60, 2, 1.2, 7.0)
    exps = synth.experiences(ir, synth.simulate_pioneer(pioneer_params(ir), c_v, c_w, rng))
    keys = LogKeys.of(ir.percept, ir.control)
    complete = tmp_path / "complete.jsonl"
    complete.write_text(
        "".join(
            write_jsonl(RawExperience(e.exp_class, e.exp_id, e.status, e.steps[:-1]), keys)
            for e in exps
        )
    )
    for e in exps:
        e.steps[-1].command = {}  # the last Percept of each experience, as the paper prints it
    one_line = tmp_path / "one_line.log"
    one_line.write_text(" ".join("".join(write_paper(e, keys) for e in exps).split()))
    a, b = read_logs(ir, [complete]), read_logs(ir, [one_line])
    assert [e.n for e in b.episodes] == [59, 59] and [e.line for e in b.episodes] == [1, 1]
    for ea, eb in zip(a.episodes, b.episodes, strict=True):
        assert np.array_equal(ea.x, eb.x) and np.array_equal(ea.cmd_v, eb.cmd_v)


def test_learning_from_passive_runs_only_says_they_are_not_selected(
    agilo: Compiled, tmp_path: Path
) -> None:
    path = _two_courses(agilo, tmp_path)
    db = tmp_path / "p.duckdb"
    assert collect_passive(agilo, db, "nav_experience", path).stored == 2
    with pytest.raises(TrainError) as info:
        select_training_set(agilo, db, "variant_1")
    message = str(info.value)
    assert message.startswith("no experiences selected for learning problem 'variant_1'")
    assert (
        "(2 episodes of the class are stored from passive runs, which are of no distribution: "
        "set `passive: true` in the problem's experiences to learn from them too)"
    ) in message


def test_a_problem_with_passive_true_learns_from_the_passive_runs_too(
    agilo: Compiled, tmp_path: Path
) -> None:
    specs = tmp_path / "agilo"
    shutil.copytree(AGILO, specs)
    learning = specs / "learning.yaml"
    text = learning.read_text(encoding="utf-8")
    own = "  distribution: medium_curves\n  selection:"
    assert text.count(own) == 2  # variant_1 first, variant_2 (variant_3 uses another)
    learning.write_text(text.replace(own, own.replace("  sel", "  passive: true\n  sel"), 1))
    passive = ensure_compiled([specs], tmp_path / "build")
    assert passive.ir.problem("variant_1").passive and not passive.ir.problem("variant_2").passive
    db = tmp_path / "p.duckdb"
    assert collect_passive(passive, db, "nav_experience", _two_courses(agilo, tmp_path)).stored == 2
    x, y, sql = select_training_set(passive, db, "variant_1")
    assert "r.distribution IN (?, ?)" in sql
    # the rows of the two passive episodes that the selection keeps: some, and only theirs
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        rows = con.execute(
            'SELECT count(*) FROM "abstract_nav_experience__plain" a JOIN episodes e '
            "USING (episode_id) JOIN runs r USING (run_id) WHERE r.mode = 'passive' AND a.d >= 0.1"
        ).fetchone()
    assert rows is not None and 0 < x.shape[0] <= rows[0]
    assert x.shape == (x.shape[0], 2) and y.shape == (x.shape[0], 2)
    with pytest.raises(TrainError, match="set `passive: true`"):
        select_training_set(passive, db, "variant_2")  # the others still select none
