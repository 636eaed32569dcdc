"""Raw experience logs: the paper's format and JSON Lines round-trip; errors name the line."""

from __future__ import annotations

import re
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpllearn.logio import log_number, log_numbers

SETTINGS = settings(max_examples=80, deadline=None)
finite = st.floats(allow_nan=False, allow_infinity=False)


@pytest.fixture(scope="module", params=["agilo", "spin"])
def log(request: pytest.FixtureRequest) -> ModuleType:
    modules: dict[str, ModuleType] = request.getfixturevalue(request.param)
    return modules["log"]


@st.composite
def experiences(draw: st.DrawFn, log: ModuleType, passive: bool | None = None) -> Any:
    steps = [
        log.RawStep(
            draw(finite),
            {n: draw(finite) for n, _ in log.PERCEPT_KEYS},
            {n: draw(finite) for n, _ in log.COMMAND_KEYS},
        )
        for _ in range(draw(st.integers(0, 4)))
    ]
    if passive if passive is not None else draw(st.booleans()):
        return log.RawExperience(steps=steps)
    exp = log.RawExperience(
        exp_class=draw(st.none() | st.sampled_from(["nav_experience", "spin_experience"])),
        exp_id=draw(st.none() | st.integers(-(2**63), 2**63)),
        status=draw(st.none() | st.sampled_from(["succeeded", "aborted", "failed"])),
        steps=steps,
    )
    if exp.exp_class is None and exp.exp_id is None and exp.status is None:
        exp.exp_id = 0  # with no class, id or status it would be a passive stream
    return exp


def written(exp: Any) -> Any:
    """`exp` as a written log holds it: every number rounded as the writer rounds it."""
    return type(exp)(
        exp_class=exp.exp_class,
        exp_id=exp.exp_id,
        status=exp.status,
        steps=[
            type(s)(
                log_number(s.t),
                {k: log_number(v) for k, v in s.percept.items()},
                {k: log_number(v) for k, v in s.command.items()},
            )
            for s in exp.steps
        ],
        params={k: log_number(v) for k, v in exp.params.items()},
    )


@given(
    st.lists(
        st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.1, 0.3])),
        max_size=60,
    )
)
def test_log_numbers_round_every_value_as_log_number(values: list[float]) -> None:
    # Repeated values (a grid's parameters) are formatted once; every value, NaN and the
    # infinities included, ends up as log_number gives it.
    arr = np.array(values + values[:5], np.float64)
    got = log_numbers(arr)
    want = np.array([log_number(v) for v in arr.tolist()], np.float64)
    assert got.shape == arr.shape
    np.testing.assert_array_equal(got, want)


@SETTINGS
@given(data=st.data())
def test_paper_round_trip(log: ModuleType, data: st.DataObject) -> None:
    exps = data.draw(st.lists(experiences(log, passive=False), max_size=3))
    text = "".join(log.write_paper(e) for e in exps)
    assert log.parse_paper(text) == [written(e) for e in exps]


@SETTINGS
@given(data=st.data())
def test_jsonl_round_trip(log: ModuleType, data: st.DataObject) -> None:
    exps = data.draw(st.lists(experiences(log, passive=False), max_size=3))
    text = "".join(log.write_jsonl(e) for e in exps)
    assert log.parse_jsonl(text) == [written(e) for e in exps]


@SETTINGS
@given(data=st.data())
def test_passive_stream_round_trip(log: ModuleType, data: st.DataObject) -> None:
    exp = data.draw(experiences(log, passive=True))
    if not exp.steps:
        return
    for write, parse in ((log.write_paper, log.parse_paper), (log.write_jsonl, log.parse_jsonl)):
        text = write(exp)
        assert "start" not in text
        (parsed,) = parse(text)
        assert parsed == written(exp) and parsed.exp_class is None and parsed.status is None


def test_paper_format_as_in_the_paper(agilo: dict[str, ModuleType]) -> None:
    log = agilo["log"]
    step = log.RawStep(
        0.1,
        {"x": -5.0, "y": -2.5, "theta": 0.0, "v_trans": 0.0, "v_rot": 0.0},
        {"c_trans": 0.5, "c_rot": 30.0},
    )
    exp = log.RawExperience("nav_experience", 5, "succeeded", [step])
    assert log.write_paper(exp) == (
        "(start-raw-exp :EXP-CLASS nav_experience :EXP-ID 5)\n"
        "(Percept :T 0.1 :X -5.0 :Y -2.5 :THETA 0.0 :V-TRANS 0.0 :V-ROT 0.0)\n"
        "(Command :C-TRANS 0.5 :C-ROT 30.0)\n"
        "(end-raw-exp :SUCCEEDED)\n"
    )


def test_passive_stream_without_markers(agilo: dict[str, ModuleType]) -> None:
    log = agilo["log"]
    text = "\n".join(
        [
            "; recorded while a person drove the robot",
            "(Percept :T 0.0 :X 1 :Y 2 :THETA 3 :V-TRANS 4 :V-ROT 5)",
            "(Command :C-TRANS 0.5 :C-ROT -10)",
            "",
            "(Percept :T 0.1 :X 1.1 :Y 2 :THETA 3 :V-TRANS 4 :V-ROT 5)",
            "(Command :C-TRANS 0.5 :C-ROT -10)",
        ]
    )
    (exp,) = log.parse_paper(text)
    assert exp.exp_class is None and exp.exp_id is None and exp.status is None
    assert [s.t for s in exp.steps] == [0.0, 0.1]
    assert exp.steps[1].percept["x"] == 1.1 and exp.steps[0].command["c_rot"] == -10.0
    jsonl = (
        '{"t": 0.0, "x": 1, "y": 2, "theta": 3, "v_trans": 4, "v_rot": 5, '
        '"c_trans": 0.5, "c_rot": -10}\n'
    )
    (passive,) = log.parse_jsonl(jsonl)
    assert passive.exp_class is None and passive.steps[0].percept["v_rot"] == 5.0


PERCEPT = "(Percept :T 0.0 :X 1 :Y 2 :THETA 3 :V-TRANS 4 :V-ROT 5)"
COMMAND = "(Command :C-TRANS 0.5 :C-ROT -10)"


@pytest.mark.parametrize(
    ("lines", "line", "message"),
    [
        (["(start-raw-exp :EXP-CLASS a :EXP-ID 1)", "garbage"], 2, "not a log form"),
        (["(Percept :T 0.0 :X 1)", COMMAND], 1, "missing :Y"),
        ([PERCEPT.replace(":X 1", ":X one"), COMMAND], 1, ":X is not a number"),
        ([PERCEPT.replace(":T 0.0", ":T soon"), COMMAND], 1, ":T is not a number"),
        (["(Percept :X 1 :Y 2 :THETA 3 :V-TRANS 4 :V-ROT 5)", COMMAND], 1, "missing :T"),
        ([PERCEPT.replace(")", " :Z 9)"), COMMAND], 1, "unknown key :Z"),
        ([PERCEPT, "(Command :C-TRANS 0.5)"], 2, "missing :C-ROT"),
        ([COMMAND], 1, "Command without a Percept"),
        (["", PERCEPT, PERCEPT, COMMAND], 2, "a Percept without its Command"),
        ([PERCEPT], 1, "a Percept without its Command"),
        (["(end-raw-exp :SUCCEEDED)"], 1, "end-raw-exp without start-raw-exp"),
        ([PERCEPT, COMMAND, "(end-raw-exp :SUCCEEDED)"], 3, "without start-raw-exp"),
        (["(start-raw-exp :EXP-ID five)"], 1, ":EXP-ID is not an integer"),
        (["(start-raw-exp :EXP-ID 1)", "(start-raw-exp :EXP-ID 2)"], 2, "has not ended"),
        (["(start-raw-exp)", "(end-raw-exp :A :B)"], 2, "expected '(end-raw-exp :STATUS)'"),
        (["(Observe :T 1)"], 1, "unknown form 'Observe'"),
        ([PERCEPT.replace(":X 1", ":X 1 :X 2"), COMMAND], 1, ":X given twice"),
    ],
)
def test_paper_errors_name_the_line(
    agilo: dict[str, ModuleType], lines: list[str], line: int, message: str
) -> None:
    log = agilo["log"]
    with pytest.raises(log.LogFormatError, match=f"^line {line}: .*{re.escape(message)}") as info:
        log.parse_paper("\n".join(lines))
    assert info.value.line == line
    assert isinstance(info.value, ValueError)


STEP = '{"t": 0, "x": 1, "y": 2, "theta": 3, "v_trans": 4, "v_rot": 5, "c_trans": 6, "c_rot": 7}'


@pytest.mark.parametrize(
    ("lines", "line", "message"),
    [
        ([STEP, "{not json"], 2, "invalid JSON"),
        (["[1, 2]"], 1, "must be a JSON object"),
        ([STEP.replace('"x": 1', '"x": "1"')], 1, "'x' must be a number"),
        ([STEP.replace('"x": 1', '"x": true')], 1, "'x' must be a number"),
        ([STEP.replace(', "c_rot": 7', "")], 1, "'c_rot' must be a number"),
        ([STEP.replace('"t": 0', '"t": 0, "z": 1')], 1, "unknown key 'z'"),
        (['{"record": "end", "status": "succeeded"}'], 1, "end record without start"),
        (['{"record": "start"}', '{"record": "start"}'], 2, "has not ended"),
        (['{"record": "start", "exp_id": "7"}'], 1, "'exp_id' must be an integer"),
        (['{"record": "pause"}'], 1, "unknown record 'pause'"),
    ],
)
def test_jsonl_errors_name_the_line(
    agilo: dict[str, ModuleType], lines: list[str], line: int, message: str
) -> None:
    log = agilo["log"]
    with pytest.raises(log.LogFormatError, match=f"^line {line}: .*{re.escape(message)}"):
        log.parse_jsonl("\n".join(lines))
