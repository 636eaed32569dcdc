"""load_project: located semantic errors, carets into expressions, never another exception."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpllearn.diagnostics import Diagnostic
from rpllearn.errors import SpecError
from rpllearn.spec import models as m
from rpllearn.spec.check import load_project
from tests.specs import edit

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"
ORIGINAL = "when: abs(x) > 6 m or abs(y) > 4 m"  # the first failure of navigate_without_orientation


def _errors(paths: list[Path]) -> list[Diagnostic]:
    with pytest.raises(SpecError) as info:
        load_project(paths)
    return info.value.diagnostics


def _agilo_with(tmp_path: Path, file: str, old: str, new: str) -> Path:
    project = tmp_path / "agilo"
    shutil.copytree(AGILO, project)
    edit(project / file, old, new)
    return project


@pytest.mark.parametrize("project", [AGILO, SPIN], ids=["agilo", "spin_skill"])
def test_valid_projects_load(project: Path) -> None:
    spec = load_project([project])
    assert spec.n_documents == len(spec.documents) > 0
    state = spec.one(m.StateVariables)
    assert state is not None
    for doc in spec.of_kind(m.FeatureLanguage).values():
        for i, _ in enumerate(doc.model.features):
            assert spec.expr(doc, ("features", i, "expr")) is not None


def test_project_digest_is_stable() -> None:
    assert load_project([AGILO]).sha256 == load_project([AGILO]).sha256


# --- carets: an expression error points at the offending token in the YAML source ------


@pytest.mark.parametrize(
    "written",
    [
        "when: abs(x) > 6 m or abs(y) > 4 s",
        "when: 'abs(x) > 6 m or abs(y) > 4 s'",
        'when: "abs(x) > 6 m or abs(y) > 4 s"',
        "when: {ref}".format(ref="'abs(x) > 6 m or abs(y) > 4 s'  # a comment"),
    ],
    ids=["plain", "single-quoted", "double-quoted", "commented"],
)
def test_caret_points_into_the_string(tmp_path: Path, written: str) -> None:
    project = _agilo_with(tmp_path, "tasks.yaml", ORIGINAL, written)
    (d,) = _errors([project])
    assert d.code == "E108"
    assert d.message == "unit 's' (time) is not compatible with 'm' (length) in 'abs(y) > 4 s'"
    assert d.pos is not None and d.source_line is not None
    assert d.pos.line == 18
    assert d.source_line[d.pos.col - 1 :].startswith("4 s")
    assert d.length == len("4 s")
    rendered = d.render_text().splitlines()
    assert rendered[2].index("^") - 2 == d.pos.col - 1


def test_caret_in_double_quoted_string_with_escapes(tmp_path: Path) -> None:
    written = 'when: "abs(x) > 6 m or\\tabs(y) > 4 s"'
    project = _agilo_with(tmp_path, "tasks.yaml", ORIGINAL, written)
    (d,) = _errors([project])
    assert d.code == "E108"
    assert d.pos is not None and d.source_line is not None
    # The escape `\t` is two characters in the source but one in the value.
    assert d.source_line[d.pos.col - 1 :].startswith("4 s")


def test_caret_in_block_scalar(tmp_path: Path) -> None:
    written = "when: >-\n      abs(x) > 6 m\n      or abs(y) > 4 s"
    project = _agilo_with(tmp_path, "tasks.yaml", ORIGINAL, written)
    (d,) = _errors([project])
    assert d.pos is not None and d.source_line is not None
    assert d.pos.line == 20
    assert d.source_line[d.pos.col - 1 :].startswith("4 s")


def test_dimension_error_x_greater_than_2_deg(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, "tasks.yaml", ORIGINAL, "when: x > 2 deg")
    (d,) = _errors([project])
    assert d.code == "E108"
    assert "unit 'deg' (angle) is not compatible with 'm' (length) in 'x > 2 deg'" in d.message
    assert d.source_line is not None and d.pos is not None
    assert d.source_line[d.pos.col - 1 : d.pos.col - 1 + d.length] == "2 deg"


def test_unknown_name_at_the_start_of_a_quoted_string(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, "tasks.yaml", ORIGINAL, "when: 'xx > 6 m'")
    (d,) = _errors([project])
    assert d.code == "E107"
    assert d.pos is not None and d.source_line is not None
    assert d.source_line[d.pos.col - 1 : d.pos.col + 1] == "xx"


def test_restricted_name_is_located_by_its_node_not_by_text_search(tmp_path: Path) -> None:
    # 'rot' also occurs inside 'rotation'; the caret must go to the name itself.
    project = _agilo_with(tmp_path, "experience.yaml", "c_rot: rotation}", "c_rot: rotation + rot}")
    (d,) = _errors([project])
    assert d.code == "E042"
    assert d.pos is not None and d.source_line is not None
    assert d.source_line[d.pos.col - 1 :].startswith("rot}")


# --- all errors, in order -------------------------------------------------------------


def test_errors_across_files_are_all_reported_in_definition_order(tmp_path: Path) -> None:
    project = tmp_path / "agilo"
    shutil.copytree(AGILO, project)
    edits = {
        "tasks.yaml": ("unit: m}", "unit: m, bind: x}"),
        "state.yaml": ("observable: true", "observable: yes please"),
        "learning.yaml": ("cycles: 50", "cycles: 0"),
    }
    for file, (old, new) in edits.items():
        path = project / file
        path.write_text(path.read_text(encoding="utf-8").replace(old, new), encoding="utf-8")
    diags = _errors([project])
    files = [Path(d.pos.file).name for d in diags if d.pos]
    # file by file in definition order: the state variables, then the control tasks, then the
    # learning elements and problems; within a file by position
    assert list(dict.fromkeys(files)) == ["state.yaml", "tasks.yaml", "learning.yaml"]
    for name in set(files):
        keys = [d.sort_key() for d in diags if d.pos and Path(d.pos.file).name == name]
        assert keys == sorted(keys), name
    assert len(diags) >= 3 + 4  # one per edited tasks.yaml goal, every 'observable: true'


def test_a_wrong_unit_of_a_state_variable_is_listed_before_the_errors_it_causes(
    tmp_path: Path,
) -> None:
    project = _agilo_with(
        tmp_path, "state.yaml", "    dim: x\n    unit: m\n", "    dim: x\n    unit: deg\n"
    )
    diags = _errors([project])
    assert len(diags) > 1  # the features and tasks that use x now mix angles and lengths
    first = diags[0]
    assert first.pos is not None and Path(first.pos.file).name == "state.yaml"
    assert first.code == "E031", first.render_short()


def test_semantic_errors_in_several_documents(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, "learning.yaml", "activation: logistic", "activation: relux")
    tasks = project / "tasks.yaml"
    tasks.write_text(
        tasks.read_text(encoding="utf-8").replace("programmed: bezier", "programmed: bezir"),
        encoding="utf-8",
    )
    diags = _errors([project])
    assert [(Path(d.pos.file).name, d.code) for d in diags if d.pos] == [
        ("tasks.yaml", "E063"),  # the control task comes before the learning element
        ("learning.yaml", "E061"),
    ]
    assert "did you mean 'bezier'?" in diags[0].message


def test_union_errors_are_merged(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, "learning.yaml", "hidden_units: 5", "hidden_units: [a]")
    (d,) = _errors([project])
    assert d.code == "E012"
    assert d.message.startswith("hidden_units")


def test_unresolved_feature_language_does_not_cascade(tmp_path: Path) -> None:
    project = _agilo_with(
        tmp_path, "experience.yaml", "feature_language: nav_features", "feature_language: nav"
    )
    assert [d.code for d in _errors([project])] == ["E021"]


def test_infinite_step_count_is_an_error_not_a_crash(tmp_path: Path) -> None:
    project = _agilo_with(tmp_path, "distributions.yaml", "step: 4.0}", "step: 1.0e-320}")
    assert "E051" in {d.code for d in _errors([project])}


def test_missing_path(tmp_path: Path) -> None:
    (d,) = _errors([tmp_path / "nowhere"])
    assert d.code == "E001"


def test_empty_directory(tmp_path: Path) -> None:
    (d,) = _errors([tmp_path])
    assert d.code == "E009"


# --- robustness: random text only ever gives SpecError ---------------------------------

YAML_TOKENS = [
    *"abkxyz019 .-_:,[]{}#&*!|>'\"%@?~\t\n\\",
    *("kind: ", "name: ", "StateVariables", "Robot", "\n  - ", "!!int ", "<<: ", "---\n"),
]
YAMLISH = st.lists(st.sampled_from(YAML_TOKENS), max_size=80).map("".join)
SOURCES = [p.read_text(encoding="utf-8") for p in sorted(AGILO.glob("*.yaml"))]


def _load_text(files: dict[str, str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in files.items():
            (Path(tmp) / name).write_text(text, encoding="utf-8")
        try:
            load_project([Path(tmp)])
        except SpecError as exc:
            assert exc.diagnostics
            for d in exc.diagnostics:
                d.render_text()


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(YAMLISH)
def test_random_text_only_raises_spec_error(text: str) -> None:
    _load_text({"random.yaml": text})


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(range(len(SOURCES))),
    st.lists(st.tuples(st.floats(0, 1), st.integers(0, 8), YAMLISH), min_size=1, max_size=4),
)
def test_mutated_specs_only_raise_spec_error(
    which: int, edits: list[tuple[float, int, str]]
) -> None:
    # Start from a real project so mutations get past YAML into the schema and the checks.
    text = SOURCES[which]
    for where, cut, insert in edits:
        at = int(where * len(text))
        text = text[:at] + insert + text[at + cut :]
    files = {p.name: p.read_text(encoding="utf-8") for p in sorted(AGILO.glob("*.yaml"))}
    files[sorted(files)[which]] = text
    _load_text(files)


# --- composites: a composite's name is taken like a state variable's --------------------


def _composite_errors(tmp_path: Path, file: str, old: str, new: str) -> list[str]:
    """The errors of agilo (composites pos = (x, y), pose = (x, y, theta)) after an edit."""
    return [d.render_short() for d in _errors([_agilo_with(tmp_path, file, old, new)])]


def test_a_feature_may_not_take_a_composites_name(tmp_path: Path) -> None:
    msgs = _composite_errors(tmp_path, "features.yaml", "  - name: d\n", "  - name: pose\n")
    shadows = [msg for msg in msgs if "features.yaml:7:" in msg]
    assert len(shadows) == 1, msgs
    assert "error[E020]: feature 'pose' shadows a composite of state variables" in shadows[0]


def test_a_parameter_may_not_take_a_composites_name(tmp_path: Path) -> None:
    msgs = _composite_errors(tmp_path, "distributions.yaml", "  x_s: {", "  pos: {")
    assert any(
        "distributions.yaml:6:" in msg
        and "error[E020]: parameter 'pos' shadows a composite of state variables" in msg
        for msg in msgs
    ), msgs


def test_a_composite_is_made_of_state_variables_each_once(tmp_path: Path) -> None:
    old = "    of: [x, y, theta]\n"
    (msg,) = _composite_errors(tmp_path, "state.yaml", old, "    of: [pos, theta]\n")
    assert (
        "error[E021]: no state variable named 'pos' ('pos' is a composite: name its parts, x, y)"
        in msg
    )
    (msg,) = _composite_errors(tmp_path / "again", "state.yaml", old, "    of: [x, y, x]\n")
    assert "error[E020]: 'x' is a part of composite 'pose' twice" in msg


@pytest.mark.parametrize(
    ("cycle", "latency", "whole"),
    [("0.1 s", "0.3 s", True), ("100 ms", "0.2 s", True), ("50 ms", "0 s", True),
     ("0.1 s", "0.15 s", False), ("0.5 s", "0.1 s", False), ("30 ms", "0.1 s", False)],
)  # fmt: skip
def test_the_command_latency_is_a_whole_number_of_cycles(
    tmp_path: Path, cycle: str, latency: str, whole: bool
) -> None:
    # 0.3 / 0.1 is 2.9999999999999996 in floating point: whole all the same.
    root = _agilo_with(tmp_path, "robot.yaml", "control_cycle: 0.1 s", f"control_cycle: {cycle}")
    edit(root / "robot.yaml", "command_latency: 0.1 s", f"command_latency: {latency}")
    try:
        load_project([root])
        errors: list[Diagnostic] = []
    except SpecError as exc:
        errors = [e for e in exc.diagnostics if e.code == "E046"]
    assert (errors == []) == whole, errors
    if not whole:
        assert errors[0].pos is not None and errors[0].pos.line == 10
        assert f"command_latency {latency} is" in errors[0].message


def test_the_default_latency_needs_a_cycle_that_divides_it(tmp_path: Path) -> None:
    root = _agilo_with(tmp_path, "robot.yaml", "control_cycle: 0.1 s", "control_cycle: 0.5 s")
    edit(root / "robot.yaml", "command_latency: 0.1 s\n", "")
    (error,) = [e for e in _errors([root]) if e.code == "E046"]
    assert error.message.startswith(
        "command_latency 0.1 s (the default) is 0.2 control cycles of 0.5 s: the simulator "
        "delays a command by whole cycles; write 0 or 1 cycles (e.g. 0 s or 0.5 s)"
    ), error.message
