"""The catalog is one fact: what it declares the checker accepts and the runtime binds.

Every quantity of :data:`rpllearn.catalog.QUANTITIES` (in every `dim` that denotes it, and
for the commands with a mode in acceleration mode too) is validated, compiled and bound in a
minimal project of its own; meanings the catalog does not declare are refused with E030; and
the binder's roles are the simulator's percept fields and `step` arguments.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rpllearn import catalog
from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import SpecError
from rpllearn.runtime import binding as binding_mod
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.sim import Percept, PioneerSim
from rpllearn.sim.spaces import SI_UNITS
from rpllearn.spec.check import load_project

REPO = Path(__file__).resolve().parents[2]
KICK = REPO / "tests" / "data" / "kick_skill"

BALL_WORLD = """\
---
kind: World
name: pitch
x_range: [-12 m, 12 m]
y_range: [-8 m, 8 m]
ball: {radius: 0.11 m, rolling_friction: 0.4 m/s**2, wall_restitution: 0.6}
"""


def _variable(name: str, meaning: str, dim: str | None, unit: str, *, command: bool) -> str:
    lines = [f"  - name: {name}", f"    meaning: {meaning}"]
    if dim is not None:
        lines.append(f"    dim: {dim}")
    lines.append(f"    unit: {unit}")
    lines.append("    controllable: true" if command else "    observable: true")
    return "\n".join(lines) + "\n"


def _project(
    root: Path,
    var: str,
    meaning: str,
    dim: str | None,
    unit: str,
    *,
    command: bool,
    ball: bool = False,
    robot: Mapping[str, str] | None = None,
) -> Path:
    """A project with `var` of this meaning plus the partner a project needs: a percept
    `partner` (position along x) for a command, a command `partner` (translational, m/s)
    for a percept; a World with a ball and a Robot document if asked."""
    partner = (
        _variable("partner", "position(robot)", "x", "m", command=False)
        if command
        else _variable("partner", "command(robot)", "translational", "m/s", command=True)
    )
    percepts, controls = (["partner"], [var]) if command else ([var], ["partner"])
    text = (
        "kind: StateVariables\nname: probe_state\nvariables:\n"
        + _variable(var, meaning, dim, unit, command=command)
        + partner
        + f"percept_vector: [{', '.join(percepts)}]\n"
        + f"control_vector: [{', '.join(controls)}]\n"
    )
    if robot:
        text += "---\nkind: Robot\nname: probe_robot\n"
        text += "".join(f"{key}: {value}\n" for key, value in robot.items())
    if ball:
        text += BALL_WORLD
    root.mkdir(parents=True, exist_ok=True)
    (root / "probe.yaml").write_text(text, encoding="utf-8")
    return root


def _cases() -> list[Any]:
    cases = []
    for q in catalog.QUANTITIES:
        for dim in q.dims:
            label = f"{q.role}-{dim or 'nodim'}"
            cases.append(pytest.param(q, dim, False, id=f"{label}-velocity"))
            if q.role in catalog.COMMAND_MODES:
                cases.append(pytest.param(q, dim, True, id=f"{label}-acceleration"))
    return cases


def _compile(root: Path, out: Path) -> Compiled:
    assert load_project([root]).n_documents >= 1
    return ensure_compiled([root], out)


@pytest.mark.parametrize(("q", "dim", "accelerating"), _cases())
def test_every_declared_quantity_is_accepted_and_bound(
    tmp_path: Path, q: catalog.Quantity, dim: str | None, accelerating: bool
) -> None:
    dimension = q.accel_dimension if accelerating else q.dimension
    assert dimension is not None, f"{q.role} has a mode field but no acceleration dimension"
    robot = {catalog.COMMAND_MODES[q.role]: "acceleration"} if accelerating else None
    var = f"probe_{q.role}"
    root = _project(
        tmp_path / "probe",
        var,
        f"{q.quantity}({q.entity})",
        dim,
        SI_UNITS[dimension],
        command=q.command,
        ball=q.entity == "ball",
        robot=robot,
    )
    compiled = _compile(root, tmp_path / "out")
    state = compiled.module("state")
    assert state.ROLES[var] == q.role

    b = Binding(compiled.ir, state)
    if q.command:
        assert b.commanded == {var: q.role}
        assert b.observed == {"partner": "x"}
    else:
        assert b.observed == {var: q.role}
        assert b.commanded == {"partner": "cmd_v"}

    # The runtime does it too: the bound variable reads its quantity, the step takes it.
    sim = PioneerSim(3, pioneer_params(compiled.ir), np.random.default_rng(0))
    lanes = np.ones(3, dtype=bool)
    extra = {"ball_x": 1.0, "ball_y": 0.5, "ball_vx": 0.2, "ball_vy": -0.1} if sim.has_ball else {}
    sim.reset(lanes, np.array([0.0, 1.0, -1.0]), 0.5, 0.3, v=0.4, omega=0.1, **extra)
    commands = {name: np.array([0.1, 0.2, 0.3]) for name in b.commanded}
    truth = sim.truth()
    s = b.state(truth, commands)
    if q.command:
        np.testing.assert_array_equal(getattr(s, var), commands[var])
        assert b.commands_si(commands)[q.role] is commands[var]
    else:
        np.testing.assert_array_equal(getattr(s, var), getattr(truth, q.role))
    b.step(sim, commands)
    assert not sim.failed.any()


# (meaning, dim, the key of the variable the error points at)
UNDECLARED = [
    pytest.param("acceleration(robot)", None, "meaning", id="acceleration-robot"),
    pytest.param("time(robot)", None, "meaning", id="time-robot"),
    pytest.param("distance(wall)", None, "meaning", id="distance-wall"),
    pytest.param("position(ball)", "z", "dim", id="position-ball-z"),
    pytest.param("position(robot)", None, "meaning", id="position-robot-nodim"),
    pytest.param("velocity(robot)", "x", "dim", id="velocity-robot-x"),
    pytest.param("bearing(robot)", None, "meaning", id="bearing-robot"),
    pytest.param("orientation(ball)", None, "meaning", id="orientation-ball"),
    pytest.param("command(robot)", "dribble", "dim", id="command-robot-dribble"),
    pytest.param("command(ball)", "kick", "dim", id="command-ball-kick"),
    pytest.param("position", None, "meaning", id="no-entity"),
]


@pytest.mark.parametrize(("meaning", "dim", "culprit"), UNDECLARED)
def test_an_undeclared_meaning_is_e030_at_its_line(
    tmp_path: Path, meaning: str, dim: str | None, culprit: str
) -> None:
    assert all(
        (q.quantity, q.entity) != tuple(meaning.rstrip(")").split("(")) or dim not in q.dims
        for q in catalog.QUANTITIES
    ), "the case is declared"
    # A ball in the world, so that a ball meaning fails for what it is, not for the ball.
    root = _project(tmp_path / "probe", "odd", meaning, dim, "m", command=False, ball=True)
    with pytest.raises(SpecError) as info:
        load_project([root])
    diags = info.value.diagnostics
    assert [d.code for d in diags] == ["E030"], [d.render_short() for d in diags]
    pos = diags[0].pos
    assert pos is not None
    lines = (root / "probe.yaml").read_text(encoding="utf-8").splitlines()
    line = lines.index(f"    {culprit}: {meaning if culprit == 'meaning' else dim}") + 1
    assert Path(pos.file).name == "probe.yaml"
    assert (pos.line, pos.col) == (line, len(f"    {culprit}: ") + 1)


def test_binder_roles_are_the_simulators_percepts_and_commands() -> None:
    percept_roles = {q.role for q in catalog.QUANTITIES if not q.command}
    assert percept_roles <= set(Percept._fields), percept_roles - set(Percept._fields)
    assert binding_mod.COMMAND_ROLES == ("cmd_v", "cmd_omega", "kick")
    step = inspect.signature(PioneerSim.step)
    assert list(step.parameters) == ["self", "c_trans", "c_rot", "kick"]


def test_binder_hands_every_command_to_its_step_argument(tmp_path: Path) -> None:
    text = (
        "kind: StateVariables\nname: all_commands\nvariables:\n"
        + _variable("px", "position(robot)", "x", "m", command=False)
        + _variable("cv", "command(robot)", "translational", "m/s", command=True)
        + _variable("cw", "command(robot)", "rotational", "rad/s", command=True)
        + _variable("ck", "command(robot)", "kick", "m/s", command=True)
        + "percept_vector: [px]\ncontrol_vector: [cv, cw, ck]\n"
    )
    root = tmp_path / "all_commands"
    root.mkdir()
    (root / "spec.yaml").write_text(text, encoding="utf-8")
    compiled = _compile(root, tmp_path / "out")
    b = Binding(compiled.ir, compiled.state())
    assert b.commanded == {"cv": "cmd_v", "cw": "cmd_omega", "ck": "kick"}
    commands = {"cv": np.array([0.5]), "cw": np.array([0.25]), "ck": np.array([2.0])}

    calls: list[inspect.BoundArguments] = []

    class Recorder:
        def step(self, *args: Any, **kwargs: Any) -> None:
            calls.append(inspect.signature(PioneerSim.step).bind(None, *args, **kwargs))

    b.step(Recorder(), commands)  # type: ignore[arg-type]
    (call,) = calls
    assert call.arguments["c_trans"] is commands["cv"]
    assert call.arguments["c_rot"] is commands["cw"]
    assert call.arguments["kick"] is commands["ck"]


def test_a_control_vector_of_some_commands_defaults_the_others(tmp_path: Path) -> None:
    compiled = ensure_compiled([KICK], tmp_path / "kick")
    b = Binding(compiled.ir, compiled.state())
    assert b.commanded == {"kick": "kick"}
    assert b.has_kick
    kick = np.array([0.0, 1.5, 3.0])
    out = b.commands_si({"kick": kick})
    assert set(out) == {q.role for q in catalog.QUANTITIES if q.command}
    assert out["kick"] is kick
    for role in ("cmd_v", "cmd_omega"):
        assert out[role] == catalog.BY_ROLE[role].default
    # and the simulator runs on them: the robot stands, the ball is kicked
    sim = PioneerSim(3, pioneer_params(compiled.ir), np.random.default_rng(1))
    sim.reset(np.ones(3, dtype=bool), 0.0, 0.0, 0.0, ball_x=0.41, ball_y=0.0)
    for _ in range(5):
        b.step(sim, {"kick": kick})
    truth = sim.truth()
    np.testing.assert_allclose(truth.v, 0.0)
    assert truth.ball_vx is not None
    assert truth.ball_vx[0] == 0.0 and truth.ball_vx[2] > truth.ball_vx[1] > 0.0
