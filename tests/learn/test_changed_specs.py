"""A model learned from other specs is refused with what changed and the command to relearn.

The spin project of `tests/data/spin_skill`, with its `paired_spins` distribution moved to a
file of its own (so that a file can be removed and the project stay valid), is collected and
learned once; every test works on its own copy of the specs and models, in a working
directory of its own, and changes the specs before loading the model.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import StorageError, TrainError
from rpllearn.learn.artifact import load_artifact, save_artifact
from rpllearn.learn.problem import learn_problem, load_routine
from rpllearn.runtime.executor import collect
from rpllearn.spec.check import load_project
from rpllearn.spec.check.digest import (
    SpecDigests,
    describe_changes,
    document_digest,
    spec_digests,
)
from tests.specs import edit

SPIN = Path(__file__).resolve().parents[2] / "tests" / "data" / "spin_skill"
PROBLEM = "spin_problem"
EXTRA = """\
kind: Distribution
name: one_spin
of: spin_parameters
values:
  spin: {list: [1.0]}
  run_time: {list: [1.5]}
"""


@dataclass(frozen=True)
class Learned:
    specs: Path
    db: Path
    models: Path


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> Learned:
    """The spin specs in three files (model.yaml, spin.yaml, paired.yaml), learned once."""
    root = tmp_path_factory.mktemp("changed_specs")
    specs = root / "spin"
    shutil.copytree(SPIN, specs)
    spin = specs / "spin.yaml"
    docs = spin.read_text(encoding="utf-8").split("\n---\n")
    paired = next(d for d in docs if "name: paired_spins" in d)
    spin.write_text("\n---\n".join(d for d in docs if d is not paired), encoding="utf-8")
    (specs / "paired.yaml").write_text(paired + "\n", encoding="utf-8")
    db = root / "spin.duckdb"
    with contextlib.chdir(root):
        compiled = ensure_compiled([specs])
        collect(compiled, db, "spin_experience", "spins")
        learn_problem(compiled, db, PROBLEM, root / "models")
    return Learned(specs, db, root / "models")


@pytest.fixture
def project(learned: Learned, work: Path) -> Learned:
    """A private copy of the specs and the models, in the test's working directory."""
    shutil.copytree(learned.specs, work / "spin")
    shutil.copytree(learned.models, work / "models")
    return Learned(Path("spin"), learned.db, Path("models"))


def _compile(project: Learned) -> Compiled:
    return ensure_compiled([project.specs])


def _refusal(project: Learned) -> str:
    with pytest.raises(TrainError) as info:
        load_routine(_compile(project), PROBLEM, project.models)
    return str(info.value)


def _changes(message: str) -> list[str]:
    """The items of what changed that a refusal names, in order."""
    _, sep, rest = message.partition(" was learned from other specs: ")
    assert sep, message
    what, sep, _ = rest.partition(". Learn it again: ")
    assert sep, message
    return what.split("; ")


def _command(message: str) -> list[str]:
    """The command a refusal advises, split as a shell would."""
    _, _, advice = message.lower().rpartition("learn it again: ")
    assert advice, message
    return shlex.split(advice)


def test_the_learned_model_loads_from_its_own_specs_from_another_directory(
    project: Learned, work: Path
) -> None:
    assert load_routine(_compile(project), PROBLEM, project.models).problem == PROBLEM
    elsewhere = work / "elsewhere"
    elsewhere.mkdir()
    with contextlib.chdir(elsewhere):
        compiled = ensure_compiled([Path("..") / "spin"])
        assert load_routine(compiled, PROBLEM, Path("../models")).problem == PROBLEM


def test_a_changed_document_is_named_with_its_file_and_nothing_else(project: Learned) -> None:
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    message = _refusal(project)
    assert message.startswith("models/spin_problem.npz was learned from other specs: ")
    assert _changes(message) == [
        "spin/spin.yaml: LearningElement 'spin_net' changed",
        "spin/model.yaml, spin/paired.yaml unchanged",
    ]
    for other in ("LearningProblem", "ControlTask", "Distribution", "StateVariables", "Robot"):
        assert other not in message


def test_the_advised_command_runs_as_printed_and_learns_a_model_that_loads(
    project: Learned,
) -> None:
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    command = _command(_refusal(project))
    assert command == [
        "rpllearn", "learn", "spin", "--problem", PROBLEM, "--models", "models", "--db",
        str(project.db),
    ]  # fmt: skip
    result = CliRunner().invoke(app, command[1:])
    assert result.exit_code == 0, result.output
    routine = load_routine(_compile(project), PROBLEM, project.models)
    assert routine.metadata["cycles"] == 150


def _described(project: Learned) -> tuple[list[str], Compiled]:
    """What changed since the model was learned, as a refusal would name it, and the specs."""
    compiled = _compile(project)
    old = SpecDigests.from_json(load_artifact(project.models / f"{PROBLEM}.npz")[1]["spec_digests"])
    assert old is not None and compiled.spec.digests is not None
    return describe_changes(old, compiled.spec.digests), compiled


def test_an_added_file_is_named_with_its_documents_and_the_model_still_loads(
    project: Learned,
) -> None:
    (project.specs / "extra.yaml").write_text(EXTRA, encoding="utf-8")
    described, compiled = _described(project)
    assert described == [
        "spin/extra.yaml added (Distribution 'one_spin')",
        "spin/model.yaml, spin/paired.yaml, spin/spin.yaml unchanged",
    ]
    assert load_routine(compiled, PROBLEM, project.models).problem == PROBLEM  # not its own


def test_a_removed_file_is_named_with_its_documents_and_the_model_still_loads(
    project: Learned,
) -> None:
    (project.specs / "paired.yaml").unlink()
    described, compiled = _described(project)
    assert described == [
        "spin/paired.yaml removed (Distribution 'paired_spins')",
        "spin/model.yaml, spin/spin.yaml unchanged",
    ]
    assert load_routine(compiled, PROBLEM, project.models).problem == PROBLEM


def test_documents_added_and_removed_in_a_file_are_named(project: Learned) -> None:
    paired = project.specs / "paired.yaml"
    paired.write_text(EXTRA, encoding="utf-8")
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    assert _changes(_refusal(project)) == [
        "spin/paired.yaml: Distribution 'one_spin' added, Distribution 'paired_spins' removed",
        "spin/spin.yaml: LearningElement 'spin_net' changed",
        "spin/model.yaml unchanged",
    ]


def test_a_comment_changes_the_hash_but_no_document_and_the_model_still_loads(
    project: Learned,
) -> None:
    edit(project.specs / "spin.yaml", "# the programmed turn", "# the programmed turn,")
    described, compiled = _described(project)
    assert described == [
        "spin/spin.yaml changed in comments or layout only (no document changed)",
        "spin/model.yaml, spin/paired.yaml unchanged",
    ]
    routine = load_routine(compiled, PROBLEM, project.models)
    assert routine.module_path.read_text(encoding="utf-8") == routine.source  # not rewritten


def test_the_model_loads_after_what_it_does_not_depend_on_changed(project: Learned) -> None:
    """The control task's evaluation and another learning problem are not what the model was
    learned from; its routine module on disk still matches the artifact."""
    module = project.models / f"routine_{PROBLEM}.py"
    before = module.read_text(encoding="utf-8")
    edit(project.specs / "spin.yaml", "  tasks: 50", "  tasks: 20")
    other = (project.specs / "spin.yaml").read_text(encoding="utf-8").split("\n---\n")
    problem = next(d for d in other if f"name: {PROBLEM}" in d)
    (project.specs / "other.yaml").write_text(
        problem.replace(f"name: {PROBLEM}", "name: another_problem") + "\n", encoding="utf-8"
    )
    compiled = _compile(project)
    routine = load_routine(compiled, PROBLEM, project.models)
    assert routine.problem == PROBLEM
    assert module.read_text(encoding="utf-8") == before


def test_descriptions_are_no_part_of_what_runs_and_models_follow_from(
    project: Learned, work: Path
) -> None:
    """Free text added to the feature language, a feature, a state variable and the
    experience class: the model loads, the run resumes complete and is learned from."""
    model = project.specs / "model.yaml"
    edit(model, "name: spin_features\n", "name: spin_features\ndescription: how a turn went\n")
    edit(
        model,
        "unit: cm}\n  - {name: duration",
        "unit: cm, description: off the spot}\n  - {name: duration",
    )
    edit(model, "unit: rad, observable: true}", "unit: rad, observable: true, description: yaw}")
    edit(
        project.specs / "spin.yaml",
        "name: spin_experience\n",
        "name: spin_experience\ndescription: a spin\n",
    )
    compiled = _compile(project)
    assert load_routine(compiled, PROBLEM, project.models).problem == PROBLEM
    db = work / "copy.duckdb"
    shutil.copy(project.db, db)
    report = collect(compiled, db, "spin_experience", "spins")
    assert report.stored == 0 and report.skipped == report.total > 0
    learn_problem(compiled, db, PROBLEM, work / "relearned")
    # what a feature computes is part of what the model follows from
    edit(model, "unit: cm, description: off the spot}", "unit: mm, description: off the spot}")
    assert "FeatureLanguage 'spin_features' changed" in _refusal(project)


def test_the_model_is_refused_after_its_features_changed_saying_to_learn_it_again(
    project: Learned,
) -> None:
    edit(
        project.specs / "model.yaml",
        'expr: "t - t_start", unit: ms',
        'expr: "t - t_start", unit: s',
    )
    message = _refusal(project)
    assert message.startswith(
        f"models/{PROBLEM}.npz was learned from other specs: "
        "spin/model.yaml: FeatureLanguage 'spin_features' changed"
    )
    assert ". Learn it again: rpllearn learn spin" in message
    assert "collect them again" not in message  # the raw steps do not follow from features


def test_a_complete_run_resumes_after_what_its_experiences_do_not_follow_from_changed(
    project: Learned, work: Path
) -> None:
    """The learning element, the control task, another distribution and an added
    experience class: the complete run stays complete, and is learned from."""
    db = work / "copy.duckdb"
    shutil.copy(project.db, db)
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    edit(project.specs / "spin.yaml", "  tasks: 50", "  tasks: 20")
    spin = (project.specs / "spin.yaml").read_text(encoding="utf-8").split("\n---\n")
    cls = next(d for d in spin if "kind: ExperienceClass" in d)
    (project.specs / "more.yaml").write_text(
        cls.replace("name: spin_experience", "name: other_experience") + "\n", encoding="utf-8"
    )
    edit(project.specs / "paired.yaml", "[-2.0, ", "[-2.5, ")
    compiled = _compile(project)
    report = collect(compiled, db, "spin_experience", "spins")
    assert report.stored == 0 and report.skipped == report.total > 0
    routine = learn_problem(compiled, db, PROBLEM, work / "relearned")
    assert routine.metadata["cycles"] == 150


def test_a_run_is_resumed_and_learned_from_after_its_features_changed(
    project: Learned, work: Path
) -> None:
    """The raw steps do not follow from the features: the complete run stays complete, and
    learning again abstracts it by the edited features."""
    from rpllearn.compiler.ddl import tables

    db = work / "copy.duckdb"
    shutil.copy(project.db, db)
    table = "abstract_spin_experience__mirrored"
    with EpisodeStore(db, _compile(project).ir, read_only=True) as store:
        (in_ms,) = store.query(f"SELECT max(duration) FROM {table}")[0]
    edit(
        project.specs / "model.yaml",
        'expr: "t - t_start", unit: ms',
        'expr: "t - t_start", unit: s',
    )
    compiled = _compile(project)
    report = collect(compiled, db, "spin_experience", "spins")
    assert report.stored == 0 and report.skipped == report.total > 0
    routine = learn_problem(compiled, db, PROBLEM, work / "new_models")
    assert (work / "new_models" / f"{PROBLEM}.npz").exists() and routine.problem == PROBLEM
    edited = next(t for t in tables(compiled.ir) if t.name == table).source
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        (in_s, view) = store.query(
            f"SELECT (SELECT max(duration) FROM {edited}), (SELECT max(duration) FROM {table})"
        )[0]
    # the edited features: durations in s, not ms; the resumed run brought the view along
    assert in_s == pytest.approx(in_ms / 1000) and view == in_s


ADDED_ABSTRACTION = """\
  - name: mirrored_too
    inputs: [turned]
    outputs: [cmd_turn]
    keep: [duration, drift]
detect:"""


def _edit_abstractions(spin: Path) -> None:
    """One abstraction edited (mirrored keeps drift too) and one added (mirrored_too)."""
    edit(spin, "    keep: [duration]\n    reflect:", "    keep: [duration, drift]\n    reflect:")
    edit(spin, "detect:", ADDED_ABSTRACTION)


def test_a_run_is_resumed_and_learned_from_after_its_abstractions_changed(
    project: Learned, work: Path
) -> None:
    """The raw steps do not follow from the class's abstractions either: an abstraction
    edited and one added keep the complete run complete and learnable; an edit of the
    class's detect method does not."""
    db = work / "copy.duckdb"
    shutil.copy(project.db, db)
    spin = project.specs / "spin.yaml"
    _edit_abstractions(spin)
    compiled = _compile(project)
    report = collect(compiled, db, "spin_experience", "spins")
    assert report.stored == 0 and report.skipped == report.total > 0
    routine = learn_problem(compiled, db, PROBLEM, work / "new_models")
    assert routine.problem == PROBLEM
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        (rows, added, drift) = store.query(
            "SELECT (SELECT count(*) FROM abstract_spin_experience__by_turn), "
            "(SELECT count(*) FROM abstract_spin_experience__mirrored_too), "
            "(SELECT count(drift) FROM abstract_spin_experience__mirrored)"
        )[0]
    assert rows == added == drift > 0  # the resumed run brought the views along
    # The detect method is what the raw steps follow from: the run is refused.
    edit(spin, 'end: "t - t_start >= run_time"', 'end: "t - t_start >= run_time + 0.1 s"')
    edited = _compile(project)
    with pytest.raises(StorageError, match=r"ExperienceClass 'spin_experience' changed"):
        collect(edited, db, "spin_experience", "spins")
    with pytest.raises(TrainError, match=r"ExperienceClass 'spin_experience' changed since"):
        learn_problem(edited, db, PROBLEM, work / "refused")


def test_runs_recorded_without_run_parts_are_compared_whole(project: Learned, work: Path) -> None:
    """Digests stored before there were run parts cannot tell an abstraction edit from a
    detect edit: the run is refused after either, as it was."""
    import json

    db = work / "copy.duckdb"
    shutil.copy(project.db, db)
    with EpisodeStore(db, _compile(project).ir) as store:
        (run_id, stored) = store.query("SELECT run_id, digests FROM run_specs")[0]
        old = json.loads(stored)
        assert "parts" in old
        del old["parts"]
        store.con.execute(
            "UPDATE run_specs SET digests = ? WHERE run_id = ?", [json.dumps(old), run_id]
        )
    _edit_abstractions(project.specs / "spin.yaml")
    with pytest.raises(StorageError, match=r"ExperienceClass 'spin_experience' changed"):
        collect(_compile(project), db, "spin_experience", "spins")


def test_the_run_part_leaves_out_only_what_raw_steps_do_not_follow_from() -> None:
    cls = {
        "kind": "ExperienceClass",
        "name": "c",
        "description": "d",
        "learning_tasks": ["t"],
        "feature_language": "f",
        "parameters": "p",
        "distribution": "x",
        "abstractions": [{"name": "a"}],
        "detect": {"start": "t > 0 s"},
        "collect": {"plan": {"seq": []}},
    }

    def part(doc: dict[str, object]) -> str:
        digests = spec_digests(
            "", [], [("s.yaml", b"")], [], [("s.yaml", "ExperienceClass", "c", doc)]
        )
        return digests.parts["ExperienceClass 'c'"]

    same = {**cls, "description": "e", "learning_tasks": ["u"], "feature_language": "g"}
    same |= {"distribution": "y", "abstractions": [{"name": "b"}]}
    assert part(same) == part(cls)
    for key, value in (("parameters", "q"), ("detect", {"start": "t > 1 s"}), ("collect", {})):
        assert part({**cls, key: value}) != part(cls), key
    assert part({**cls, "new_field": 1}) != part(cls)  # what it does not name counts


def test_learning_from_another_projects_run_of_the_same_class_is_refused(
    learned: Learned, work: Path
) -> None:
    """A database collected from other specs whose experience class has the same name."""
    shutil.copytree(learned.specs, work / "other")
    edit(
        work / "other" / "model.yaml", "unit: cm, observable: true}", "unit: mm, observable: true}"
    )
    compiled = ensure_compiled([Path("other")])
    with pytest.raises(
        TrainError,
        match=r"was collected from other specs \(StateVariables 'turtle_state' changed since\)",
    ):
        learn_problem(compiled, learned.db, PROBLEM, work / "models")


def test_the_evaluate_command_prints_what_changed_and_exits_2(project: Learned) -> None:
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    result = CliRunner().invoke(
        app, ["evaluate", "spin", "--models", "models", "--tasks", "2", "--out", "report"]
    )
    assert result.exit_code == 2, result.output
    assert "spin/spin.yaml: LearningElement 'spin_net' changed" in result.output
    assert "rpllearn learn spin --problem spin_problem --models models" in result.output
    assert "Traceback" not in result.output
    assert not Path("report/report.md").exists()


def test_a_model_without_file_digests_loads_and_is_refused_as_before(project: Learned) -> None:
    artifact = project.models / f"{PROBLEM}.npz"
    net, metadata = load_artifact(artifact)
    del metadata["spec_digests"]
    save_artifact(artifact, net, metadata)  # as rpllearn wrote it before it recorded them
    assert load_routine(_compile(project), PROBLEM, project.models).problem == PROBLEM
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    assert _refusal(project) == (
        f"{artifact} was learned from other specs; learn '{PROBLEM}' again"
    )


def test_malformed_file_digests_give_the_old_refusal(project: Learned) -> None:
    artifact = project.models / f"{PROBLEM}.npz"
    net, metadata = load_artifact(artifact)
    metadata["spec_digests"] = {"files": ["spin.yaml"], "documents": {}}
    save_artifact(artifact, net, metadata)
    edit(project.specs / "spin.yaml", "cycles: 200", "cycles: 150")
    assert _refusal(project) == (
        f"{artifact} was learned from other specs; learn '{PROBLEM}' again"
    )


def test_an_edited_routine_is_refused_naming_it_and_the_command(project: Learned) -> None:
    module = project.models / f"routine_{PROBLEM}.py"
    module.write_text(module.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    message = _refusal(project)
    assert message.startswith(f"{module} does not match {project.models / PROBLEM}.npz")
    assert "(edited, or from another learning run)" in message
    assert _command(message)[:5] == ["rpllearn", "learn", "spin", "--problem", PROBLEM]


def test_a_routine_that_is_not_utf8_is_refused_as_not_matching(project: Learned) -> None:
    module = project.models / f"routine_{PROBLEM}.py"
    module.write_bytes(b"\xff\xfe" + module.read_bytes())
    assert f"{module} does not match" in _refusal(project)


def test_a_routine_path_that_is_a_directory_is_refused_naming_it(project: Learned) -> None:
    module = project.models / f"routine_{PROBLEM}.py"
    module.unlink()
    module.mkdir()
    message = _refusal(project)
    assert message.startswith(f"cannot read the routine {module}: Is a directory;")
    result = CliRunner().invoke(
        app, ["evaluate", "spin", "--models", "models", "--tasks", "2", "--out", "report"]
    )
    assert result.exit_code == 2, result.output
    assert f"cannot read the routine {module}" in result.output


@contextlib.contextmanager
def _unwritable(directory: Path) -> Iterator[None]:
    """A directory no file can be created in, for root too (immutable), while it lasts."""
    if os.geteuid() != 0:
        directory.chmod(0o555)
        try:
            yield
        finally:
            directory.chmod(0o755)
        return
    if subprocess.run(["chattr", "+i", str(directory)], capture_output=True).returncode != 0:
        pytest.skip("root writes anywhere, and this file system has no immutable directories")
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(directory)], check=True)


def test_a_routine_that_cannot_be_written_is_refused_naming_it(project: Learned) -> None:
    module = project.models / f"routine_{PROBLEM}.py"
    module.unlink()
    with _unwritable(project.models):  # the routine is written beside where it goes
        message = _refusal(project)
    assert message.startswith(f"cannot write the routine {module}: "), message
    assert not module.exists()
    assert [p.name for p in project.models.iterdir() if p.name.startswith(".")] == []
    assert load_routine(_compile(project), PROBLEM, project.models).module_path == module
    assert module.is_file()


def test_a_damaged_artifact_is_refused_naming_the_file_and_why(project: Learned) -> None:
    artifact = project.models / f"{PROBLEM}.npz"
    data = bytearray(artifact.read_bytes())
    data[len(data) // 2] ^= 0xFF
    artifact.write_bytes(bytes(data))
    with pytest.raises(StorageError) as info:
        load_routine(_compile(project), PROBLEM, project.models)
    message = str(info.value)
    assert message.startswith(f"{artifact}: ")
    assert any(
        why in message for why in ("digest mismatch", "corrupted or truncated", "unreadable")
    ), message


def test_a_missing_model_names_the_runnable_learn_command(project: Learned) -> None:
    (project.models / f"{PROBLEM}.npz").unlink()
    message = _refusal(project)
    assert message.endswith(f"run: rpllearn learn spin --problem {PROBLEM} --models models")


def test_file_digests_name_files_relative_to_the_project_root(work: Path) -> None:
    a = load_project([SPIN]).digests
    with contextlib.chdir(SPIN):
        b = load_project([Path(".")]).digests
    assert a is not None and b is not None
    assert list(a.files) == list(b.files) == ["model.yaml", "spin.yaml"]
    assert a.to_json() == b.to_json()
    back = SpecDigests(a.files, a.documents, parts=a.parts, meanings=a.meanings)
    assert SpecDigests.from_json(a.to_json()) == back
    assert list(a.parts) == ["ExperienceClass 'spin_experience'"]
    assert describe_changes(a, b) == []


def test_a_document_digest_is_of_its_content_not_its_writing() -> None:
    doc = {"kind": "Distribution", "name": "d", "values": {"a": [1, 2.5], "b": None}}
    reordered = {"values": {"b": None, "a": [1, 2.5]}, "name": "d", "kind": "Distribution"}
    assert document_digest(doc) == document_digest(reordered)
    assert document_digest(doc) != document_digest({**doc, "values": {"a": [1, 2.6]}})
    assert document_digest({"kind": "K", "name": "n", 1: "x"}) != document_digest(
        {"kind": "K", "name": "n", "1": "x"}
    )
