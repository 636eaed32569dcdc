"""The pre-commit hook: its definition, how it finds spec projects, and the light install
it relies on (`validate` and `compile` without torch, DuckDB, matplotlib, ...; every other
command naming the extra it lacks)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from rpllearn.hook import hook_app, project_of, projects

ROOT = Path(__file__).resolve().parent.parent
AGILO = ROOT / "specs" / "agilo"
HEAVY = ("torch", "duckdb", "pyarrow", "matplotlib", "gymnasium", "ray")

# Run in a fresh interpreter in which the heavy packages cannot be imported, as in the core
# install; records every attempt to import one.
_BLOCKER = """
import importlib.abc, sys
HEAVY = {heavy!r}
tried = []
class Blocker(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in HEAVY:
            tried.append(name)
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None
sys.meta_path.insert(0, Blocker())
"""


def _without_heavy(code: str, cwd: Path) -> dict[str, object]:
    """Run `code` (which fills the dict `out`) where no heavy package can be imported."""
    script = _BLOCKER.format(heavy=HEAVY) + "out = {}\n" + code + "\nprint(json.dumps(out))\n"
    done = subprocess.run(
        [sys.executable, "-c", "import json\n" + script],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def _pyproject() -> dict[str, object]:
    project: dict[str, object] = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return project


def _names(requirements: object) -> set[str]:
    assert isinstance(requirements, list)
    return {re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0].lower() for r in requirements}


def test_the_core_install_is_light_and_the_extras_cover_every_command() -> None:
    project = _pyproject()
    assert not _names(project["dependencies"]) & set(HEAVY)
    extras = project["optional-dependencies"]
    assert isinstance(extras, dict)
    assert {"duckdb", "pyarrow"} <= _names(extras["db"])
    assert {"torch", "rpllearn"} <= _names(extras["learn"])
    assert "rpllearn[db]" in extras["learn"]
    assert "matplotlib" in _names(extras["plots"])
    assert "gymnasium" in _names(extras["gym"])
    assert "ray" in _names(extras["ray"])
    assert extras["all"] == ["rpllearn[db,learn,plots,gym]"]
    assert "rpllearn[all]" in extras["dev"]  # the README's test command installs everything


def test_validate_and_compile_import_no_heavy_package(tmp_path: Path) -> None:
    code = f"""
from rpllearn.cli import app
out["validate"] = app(["validate", {str(AGILO)!r}], standalone_mode=False)
out["compile"] = app(["compile", {str(AGILO)!r}, "--out", "build"], standalone_mode=False)
out["check"] = app(["compile", {str(AGILO)!r}, "--out", "build", "--check"], standalone_mode=False)
out["tried"] = tried
"""
    result = _without_heavy(code, tmp_path)
    assert result == {"validate": 0, "compile": None, "check": None, "tried": []}


def test_a_missing_extra_is_named(tmp_path: Path) -> None:
    shutil.copytree(AGILO, tmp_path / "agilo")
    code = """
import contextlib, io
from rpllearn.cli import app
from rpllearn.errors import RpllearnError

def cli(*args):
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = app(list(args), standalone_mode=False)
    return [code, err.getvalue().strip().splitlines()[-1]]

out["collect"] = cli("collect", "agilo", "-e", "nav_experience", "-d", "medium_curves")
out["learn"] = cli("learn", "agilo", "--problem", "variant_2")

def error(call):
    try:
        call()
    except (RpllearnError, ImportError) as exc:
        return str(exc)
    return None

from rpllearn import figure
from rpllearn.fit import report
from rpllearn.runtime import ray_executor
out["plots"] = error(figure.pyplot)
out["fit"] = error(lambda: report._plot(None, None, None))
out["gym"] = error(lambda: __import__("rpllearn.sim.gym"))
out["ray"] = error(lambda: next(ray_executor.ray_batches(None, [], None)))
"""
    result = _without_heavy(code, tmp_path)
    assert result["collect"] == [
        2,
        "error: the episode database needs duckdb and pyarrow: pip install 'rpllearn[db]'",
    ]
    assert result["learn"] == [2, "error: learning needs torch: pip install 'rpllearn[learn]'"]
    plots = "plots need matplotlib: pip install 'rpllearn[plots]'"
    assert result["plots"] == result["fit"] == plots
    assert result["gym"] == "the Gymnasium environments need gymnasium: pip install 'rpllearn[gym]'"
    assert result["ray"] == "the Ray executor needs Ray: pip install 'rpllearn[ray]'"
    extras = _pyproject()["optional-dependencies"]
    assert isinstance(extras, dict)
    named = re.findall(r"rpllearn\[(\w+)\]", json.dumps(result))
    assert set(named) <= set(extras)


def test_the_hook_definition_runs_the_hook_script() -> None:
    (hook,) = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())
    scripts = _pyproject()["scripts"]
    assert isinstance(scripts, dict)
    assert hook["id"] == "rpllearn-validate"
    assert hook["language"] == "python"
    assert scripts[hook["entry"]] == "rpllearn.hook:main"
    assert hook["pass_filenames"] is True
    assert hook["require_serial"] is True  # one run: each project validated once
    files = re.compile(hook["files"])
    assert files.search("specs/agilo/tasks.yaml") and files.search("a/b.yml")
    assert not files.search("README.md")


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_files_are_mapped_to_their_projects(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _write(tmp_path / "specs/a/state.yaml", "kind: StateVariables\nname: s\n")
    _write(tmp_path / "specs/a/sub/tasks.yaml", "---\nkind: 'ControlTask'  # one\nname: t\n")
    _write(tmp_path / "specs/a/notes.yaml", "title: [not closed\n")  # no kind; in a project
    _write(tmp_path / "specs/a/sub/deeper/more.yml", "kind: Robot\n")
    _write(tmp_path / "specs/b/robot.yml", "kind: Robot\nname: r\n")
    _write(tmp_path / ".github/workflows/ci.yml", "name: ci\non: [push]\n")
    _write(tmp_path / "other/config.yaml", "kind: Deployment\n")  # not an rpllearn kind
    _write(tmp_path / "nested/list.yaml", "items:\n  - kind: Robot\n")  # not top-level
    monkeypatch.chdir(tmp_path)
    a, b = Path("specs/a"), Path("specs/b")
    assert project_of(Path("specs/a/state.yaml")) == a
    assert project_of(Path("specs/a/sub/tasks.yaml")) == a
    assert project_of(Path("specs/a/notes.yaml")) == a
    assert project_of(Path("specs/a/sub/deeper/more.yml")) == a
    assert project_of(tmp_path / "specs/b/robot.yml") == b
    assert project_of(Path("specs/a/sub")) == Path("specs/a/sub")  # a directory is as given
    for outside in (".github/workflows/ci.yml", "other/config.yaml", "nested/list.yaml"):
        assert project_of(Path(outside)) is None, outside
    changed = [Path(p) for p in ("specs/b/robot.yml", "specs/a/state.yaml", "specs/a/notes.yaml")]
    assert projects([*changed, Path(".github/workflows/ci.yml")]) == [b, a]


def test_the_hook_validates_each_project_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(AGILO, tmp_path / "specs/agilo")
    shutil.copytree(AGILO, tmp_path / "specs/broken")
    tasks = tmp_path / "specs/broken/tasks.yaml"
    text = tasks.read_text()
    assert "< 0.15 m\n" in text
    tasks.write_text(text.replace("< 0.15 m\n", "< 0.15 deg\n", 1))
    line, shown = next(
        (n, ln) for n, ln in enumerate(tasks.read_text().splitlines(), 1) if "0.15 deg" in ln
    )
    where = f"specs/broken/tasks.yaml:{line}:{shown.index('0.15 deg') + 1}"
    _write(tmp_path / ".github/workflows/ci.yml", "name: ci\n")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()

    files = sorted(str(p.relative_to(tmp_path)) for p in (tmp_path / "specs/agilo").glob("*.yaml"))
    valid = runner.invoke(hook_app, files)
    assert valid.exit_code == 0, valid.output
    assert valid.output.count("rpllearn validate specs/agilo\n") == 1
    assert "documents, 0 errors" in valid.output

    both = runner.invoke(hook_app, ["specs/agilo/robot.yaml", "specs/broken/robot.yaml"])
    assert both.exit_code == 2, both.output
    assert "rpllearn validate specs/agilo\n" in both.output
    assert f"{where}: error[E108]: unit 'deg' (angle)" in both.output

    github = runner.invoke(hook_app, ["--format", "github", "specs/broken/tasks.yaml"])
    assert github.exit_code == 2
    file, row, col = where.split(":")
    assert f"::error file={file},line={row},col={col},title=E108::" in github.output

    nothing = runner.invoke(hook_app, [".github/workflows/ci.yml"])
    assert (nothing.exit_code, nothing.output) == (0, "")


def test_the_installed_hook_script_runs(tmp_path: Path) -> None:
    script = shutil.which("rpllearn-validate-hook", path=str(Path(sys.executable).parent))
    assert script is not None, "rpllearn-validate-hook is not installed; pip install -e ."
    shutil.copytree(AGILO, tmp_path / "specs/agilo")
    done = subprocess.run(
        [script, "specs/agilo/state.yaml", "specs/agilo/tasks.yaml"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("rpllearn validate specs/agilo\n")


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, timeout=60)


@pytest.mark.slow
def test_pre_commit_try_repo_validates_the_changed_projects(tmp_path: Path) -> None:
    """The hook as another repository uses it: `pre-commit try-repo` installs it from this
    repository into an environment of its own (the core install: pre-commit ignores
    constraints.txt, which is why nothing heavy may be a core dependency) and runs it on the
    files of a scratch repository holding a valid and an invalid spec project."""
    pre_commit = shutil.which("pre-commit", path=str(Path(sys.executable).parent))
    assert pre_commit is not None, "pre-commit is not installed; pip install -e '.[dev]'"
    repo = tmp_path / "user"
    shutil.copytree(AGILO, repo / "specs/agilo")
    bad = repo / "specs/broken"
    shutil.copytree(ROOT / "tests/data/specs/invalid/E108_incompatible_units", bad)
    (bad / "expected.txt").unlink()
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    env = {
        "PATH": str(Path(sys.executable).parent) + ":/usr/bin:/bin",
        "HOME": str(tmp_path),
        "PRE_COMMIT_HOME": str(tmp_path / "cache"),
        "GIT_AUTHOR_NAME": "t",
        "GIT_AUTHOR_EMAIL": "t@example.org",
        "GIT_COMMITTER_NAME": "t",
        "GIT_COMMITTER_EMAIL": "t@example.org",
    }

    def try_repo(*files: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [pre_commit, "try-repo", str(ROOT), "rpllearn-validate", "--files", *files],
            cwd=repo,
            env=env,
            capture_output=True,
            text=True,
            timeout=900,
            check=False,
        )

    good = try_repo("specs/agilo/state.yaml", "specs/agilo/tasks.yaml")
    assert good.returncode == 0, good.stdout + good.stderr
    assert "rpllearn validate" in good.stdout and "Passed" in good.stdout
    broken = try_repo("specs/agilo/state.yaml", "specs/broken/tasks.yaml")
    assert broken.returncode == 1, broken.stdout + broken.stderr
    assert "error[E108]" in broken.stdout and "specs/broken/tasks.yaml:" in broken.stdout
