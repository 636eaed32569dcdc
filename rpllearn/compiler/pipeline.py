"""The compile pipeline and the on-demand, hash-cached compile used by later commands."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from rpllearn.compiler.codegen import render, write_package
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.lower import lower, project_name
from rpllearn.errors import CompileError
from rpllearn.spec.check import SpecProject, load_project

__all__ = ["Compiled", "check_package", "compile_project", "default_out", "ensure_compiled"]


@dataclass(frozen=True)
class Compiled:
    """A compiled project: its checked spec, IR, generated files and their location."""

    spec: SpecProject
    ir: ProjectIR
    files: dict[str, str]
    out: Path

    def module(self, name: str) -> ModuleType:
        """Import a generated module (e.g. `state`, `experience_nav_experience`)."""
        return import_generated(self.out, self.ir)[name]


def default_out(paths: Sequence[Path]) -> Path:
    return Path("build") / project_name(paths)


def compile_project(paths: Sequence[Path], out: Path | None = None) -> Compiled:
    """Load, check, lower and render; nothing is written."""
    spec = load_project(paths)
    ir = lower(spec, project_name(paths))
    try:
        files = render(ir)
    except CompileError:
        raise
    except Exception as exc:  # a template bug must still be reported, never half-written
        raise CompileError(f"cannot render the plan package: {type(exc).__name__}: {exc}") from exc
    return Compiled(spec, ir, files, out or default_out(paths))


def check_package(compiled: Compiled) -> list[str]:
    """Files on disk that differ from (or are missing against) what the specs give."""
    stale = []
    for name, text in compiled.files.items():
        path = compiled.out / name
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(name)
    if compiled.out.is_dir():
        extra = {p.name for p in compiled.out.iterdir() if p.is_file()} - set(compiled.files)
        stale.extend(sorted(n for n in extra if not n.endswith(".pyc")))
    return stale


def ensure_compiled(paths: Sequence[Path], out: Path | None = None) -> Compiled:
    """Compile and write only when the package on disk is stale, so no stale plan ever runs."""
    compiled = compile_project(paths, out)
    if check_package(compiled):
        write_package(compiled.files, compiled.out)
    return compiled


_imported: dict[tuple[str, str], dict[str, ModuleType]] = {}


def import_generated(out: Path, ir: ProjectIR) -> dict[str, ModuleType]:
    """Import every module of a generated package under a name unique to its spec hash."""
    key = (str(out.resolve()), ir.sha256)
    if key in _imported:
        return _imported[key]
    pkg_name = f"rpllearn_plan_{ir.name}_{ir.sha256[:12]}"
    # Absolute: a relative search location would be resolved against whatever the working
    # directory is at import time, and Python caches path finders by that string.
    out = out.resolve()
    init = out / "__init__.py"
    spec = importlib.util.spec_from_file_location(
        pkg_name, init, submodule_search_locations=[str(out)]
    )
    if spec is None or spec.loader is None:
        raise CompileError(f"cannot import the generated package in {out}")
    package = importlib.util.module_from_spec(spec)
    sys.modules[pkg_name] = package
    spec.loader.exec_module(package)
    modules: dict[str, ModuleType] = {"__init__": package}
    names = ["state", "features", "distributions", "tasks", "log"]
    names += [f"experience_{c.name}" for c in ir.classes]
    for name in names:
        modules[name] = importlib.import_module(f"{pkg_name}.{name}")
    if getattr(package, "SPEC_SHA256", None) != ir.sha256:
        raise CompileError(f"the package in {out} was not generated from these specs")
    _imported[key] = modules
    return modules
