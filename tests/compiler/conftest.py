"""Shared fixtures of the compiler tests: each spec project compiled once and imported.

Projects are compiled with the repository root as the working directory, because the header
of every generated file names the spec files relative to it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest

from rpllearn.compiler.codegen import write_package
from rpllearn.compiler.pipeline import Compiled, compile_project, import_generated

REPO = Path(__file__).resolve().parents[2]

# project name -> spec directory, relative to the repository root
PROJECTS: dict[str, str] = {
    "agilo": "specs/agilo",
    "spin_skill": "tests/data/spin_skill",
    "kitchen_sink": "tests/compiler/data/kitchen_sink",
}


@contextlib.contextmanager
def in_repo() -> Iterator[None]:
    """Run with the repository root as the working directory."""
    old = Path.cwd()
    os.chdir(REPO)
    try:
        yield
    finally:
        os.chdir(old)


def compile_in_repo(project: str, out: Path | None = None) -> Compiled:
    with in_repo():
        return compile_project([Path(PROJECTS[project])], out)


@pytest.fixture(scope="session")
def packages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Compiled]:
    """Every project compiled and written once, to `<tmp>/<project>/`."""
    root = tmp_path_factory.mktemp("plans")
    out: dict[str, Compiled] = {}
    for name in PROJECTS:
        compiled = compile_in_repo(name, root / name)
        write_package(compiled.files, compiled.out)
        out[name] = compiled
    return out


@pytest.fixture(scope="session")
def agilo(packages: dict[str, Compiled]) -> dict[str, ModuleType]:
    """The imported modules of the AGILO plan package."""
    return import_generated(packages["agilo"].out, packages["agilo"].ir)


@pytest.fixture(scope="session")
def spin(packages: dict[str, Compiled]) -> dict[str, ModuleType]:
    """The imported modules of the spin-skill plan package."""
    return import_generated(packages["spin_skill"].out, packages["spin_skill"].ir)


@pytest.fixture(scope="session")
def sink(packages: dict[str, Compiled]) -> dict[str, ModuleType]:
    """The imported modules of the kitchen-sink plan package."""
    return import_generated(packages["kitchen_sink"].out, packages["kitchen_sink"].ir)


@pytest.fixture(scope="session")
def repo_compile() -> type[_RepoCompile]:
    """`repo_compile.run(project, out)` compiles a project from the repository root."""
    return _RepoCompile


class _RepoCompile:
    root = REPO
    projects = PROJECTS
    run = staticmethod(compile_in_repo)
    cwd = staticmethod(in_repo)
