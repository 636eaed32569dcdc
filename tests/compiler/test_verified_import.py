"""The generated plan package runs from the compiler's own text, never from the build directory.

The import system would prefer a `build/<project>/__pycache__/*.pyc` whose header matches the
source over the source itself, and would import any other module found there; neither was
checked. Every test compiles a private copy of a spec project whose text carries a marker of
its own, so each gets a spec hash (and package name) no other test has imported.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled, check_package, compile_project, ensure_compiled
from tests.planting import plant_pyc

REPO = Path(__file__).resolve().parents[2]
SPECS = {"spin_skill": REPO / "tests/data/spin_skill", "agilo": REPO / "specs/agilo"}

runner = CliRunner()


def _spec_copy(work: Path, project: str, version: str = "") -> Path:
    """A copy of `project`'s specs under `work`, made unique to this test (and `version`)."""
    dest = work / "specs" / (f"{project}_{version}" if version else project) / project
    shutil.copytree(SPECS[project], dest)
    first = sorted(dest.glob("*.yaml"))[0]
    with first.open("a", encoding="utf-8") as fh:
        fh.write(f"\n# unique to {work} {version}\n")
    return dest.relative_to(work)


def _planted(text: str, marker: Path) -> str:
    return f"{text}\nPLANTED = True\nopen({str(marker)!r}, 'w').close()\n"


def _module_names(compiled: Compiled) -> list[str]:
    names = ["__init__", "state", "features", "distributions", "tasks", "log"]
    return names + [f"experience_{c.name}" for c in compiled.ir.classes]


def _state_works(compiled: Compiled) -> None:
    state = compiled.module("state")
    values = {v: np.arange(3, dtype=np.float64) for v in state.VARIABLES}
    s = state.state_from_mapping(values)
    assert isinstance(s, state.State)
    assert np.array_equal(getattr(s, state.VARIABLES[0]), np.arange(3.0))


def test_planted_bytecode_in_the_package_does_not_run(work: Path) -> None:
    compiled = ensure_compiled([_spec_copy(work, "spin_skill")])
    out = compiled.out
    markers = {}
    for name in compiled.files:
        if name.endswith(".py"):
            markers[name] = work / f"ran_{name}"
            plant_pyc(out / name, _planted(compiled.files[name], markers[name]))
    for name in _module_names(compiled):
        assert not hasattr(compiled.module(name), "PLANTED"), name
    assert [m.name for m in markers.values() if m.exists()] == []
    _state_works(compiled)


def test_files_on_disk_never_run(work: Path) -> None:
    compiled = ensure_compiled([_spec_copy(work, "spin_skill")])
    out = compiled.out
    marker = work / "ran"
    # an edited module (after the check), and a module the compiler never wrote
    (out / "state.py").write_text(_planted(compiled.files["state.py"], marker), "utf-8")
    (out / "evil.py").write_text(_planted("", marker), encoding="utf-8")
    assert not hasattr(compiled.module("state"), "PLANTED")
    pkg = compiled.module("__init__").__name__
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(f"{pkg}.evil")
    assert not marker.exists()


def test_importing_writes_nothing_and_the_package_stays_up_to_date(
    work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "dont_write_bytecode", False)  # as a user's Python would
    compiled = ensure_compiled([_spec_copy(work, "spin_skill")])
    for name in _module_names(compiled):
        compiled.module(name)
    assert not (compiled.out / "__pycache__").exists()
    assert sorted(p.name for p in compiled.out.iterdir()) == sorted(compiled.files)
    assert check_package(compiled) == []


def test_check_reports_every_file_the_compiler_did_not_write(work: Path) -> None:
    spec = _spec_copy(work, "spin_skill")
    compiled = ensure_compiled([spec])
    out = compiled.out
    pyc = plant_pyc(out / "state.py", _planted(compiled.files["state.py"], work / "ran"))
    (out / "notes.txt").write_text("", encoding="utf-8")
    (out / "extra").mkdir()
    (out / "extra" / "x.py").write_text("", encoding="utf-8")
    assert check_package(compiled) == [
        "__pycache__/",
        f"__pycache__/{pyc.name}",
        "extra/",
        "extra/x.py",
        "notes.txt",
    ]
    result = runner.invoke(app, ["compile", str(spec), "--check"])
    assert result.exit_code == 1, result.output
    assert f"stale: {out / '__pycache__'}" in result.output
    assert f"stale: {out / '__pycache__' / pyc.name}" in result.output
    assert "up to date" not in result.output
    # writing replaces the whole directory: the stale bytecode is gone
    assert runner.invoke(app, ["compile", str(spec)]).exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(compiled.files)
    assert runner.invoke(app, ["compile", str(spec), "--check"]).exit_code == 0
    # and so does the on-demand compile of later commands
    plant_pyc(out / "state.py", _planted(compiled.files["state.py"], work / "ran"))
    ensure_compiled([spec])
    assert sorted(p.name for p in out.iterdir()) == sorted(compiled.files)


def test_the_package_imports_from_memory_and_works(work: Path) -> None:
    compiled = ensure_compiled([_spec_copy(work, "agilo")])
    mods = {name: compiled.module(name) for name in _module_names(compiled)}
    pkg = mods["__init__"].__name__
    assert pkg.startswith(f"rpllearn_plan_agilo_{compiled.ir.sha256[:12]}")
    assert compiled.ir.sha256 == mods["__init__"].SPEC_SHA256
    assert mods["__init__"].__path__ == []  # nothing is found on disk
    for name, mod in mods.items():
        assert sys.modules[mod.__name__] is mod
        assert not isinstance(mod.__spec__.loader, importlib.abc.FileLoader)
        assert mod.__file__ == str((compiled.out / f"{name}.py").resolve())
    # relative imports inside the package resolve to its own modules
    exp = mods["experience_nav_experience"]
    assert exp.State is mods["state"].State
    assert mods["features"].State is mods["state"].State
    assert mods["tasks"].TASKS
    _state_works(compiled)


def test_the_package_runs_without_files_on_disk(work: Path) -> None:
    # Ray workers compile (without writing) and import: nothing needs to be on their disk.
    compiled = compile_project([_spec_copy(work, "spin_skill")], work / "nowhere")
    _state_works(compiled)
    assert not (work / "nowhere").exists()


def test_projects_and_spec_versions_get_distinct_modules(work: Path) -> None:
    spin_1 = ensure_compiled([_spec_copy(work, "spin_skill", "v1")], work / "b1")
    spin_2 = ensure_compiled([_spec_copy(work, "spin_skill", "v2")], work / "b2")
    agilo_spec = _spec_copy(work, "agilo")
    agilo = ensure_compiled([agilo_spec])
    assert len({c.ir.sha256 for c in (spin_1, spin_2, agilo)}) == 3
    inits = [c.module("__init__") for c in (spin_1, spin_2, agilo)]
    assert len({m.__name__ for m in inits}) == 3
    for c, init in zip((spin_1, spin_2, agilo), inits, strict=True):
        assert c.ir.sha256 == init.SPEC_SHA256
        assert c.module("state").__name__ == f"{init.__name__}.state"
        _state_works(c)
    assert spin_1.module("state") is not spin_2.module("state")
    # the same specs written elsewhere share the modules run from the same text
    again = ensure_compiled([agilo_spec], work / "elsewhere")
    assert again.module("state") is agilo.module("state")
