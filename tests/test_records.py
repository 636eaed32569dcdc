"""Parameter classes built from the IR by field name: every field carried, none made up."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.records import same_named
from rpllearn.runtime.binding import pioneer_params

DATA = Path(__file__).resolve().parent / "data"


@dataclasses.dataclass(frozen=True)
class _Pair:
    a: int
    b: str = "default"


@dataclasses.dataclass(frozen=True)
class _Source:
    a: int
    b: str


def test_fields_come_from_given_values_then_the_first_source_that_has_them() -> None:
    first, second = _Source(1, "one"), _Source(2, "two")
    assert same_named(_Pair, first, second) == _Pair(1, "one")
    assert same_named(_Pair, first, b="given") == _Pair(1, "given")

    class OnlyB:
        b = "b"

    assert same_named(_Pair, OnlyB(), second) == _Pair(2, "b")


def test_a_field_no_source_has_is_an_error_not_a_default() -> None:
    class OnlyA:
        a = 3

    with pytest.raises(TypeError, match=r"_Pair\.b: no source has a field of that name"):
        same_named(_Pair, OnlyA())


@pytest.mark.parametrize("project", ["kick_skill", "spin_skill"])
def test_the_simulator_takes_every_robot_and_ball_parameter_of_the_ir(
    project: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    ir = ensure_compiled([DATA / project]).ir
    robot, params = ir.robot, pioneer_params(ir)
    for f in dataclasses.fields(params):
        if f.name != "ball":
            assert getattr(params, f.name) == getattr(robot, f.name), f.name
    assert (params.ball is None) == (robot.ball is None)
    if params.ball is not None and robot.ball is not None:
        assert params.ball.radius == robot.ball.radius
        assert params.ball.perception_noise == robot.ball.perception_noise
        # the kick is the robot's: its reach, angle and speed come from the Robot document
        assert params.ball.kick_reach == robot.kick_reach
        assert params.ball.max_kick_speed == robot.max_kick_speed
