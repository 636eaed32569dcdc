"""The compile pipeline and the on-demand, hash-cached compile used by later commands."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import CodeType, ModuleType
from typing import Generic, Self, TypeVar, cast, overload

from rpllearn.compiler.codegen import render, write_package
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.lower import lower, project_name
from rpllearn.compiler.plan_package import (
    MODULES,
    DistributionsModule,
    ExperienceModule,
    FeaturesModule,
    LogModule,
    PackageModule,
    StateModule,
    TasksModule,
    experience_module,
)
from rpllearn.errors import CompileError
from rpllearn.spec.check import SpecProject, load_project

__all__ = ["Compiled", "check_package", "compile_project", "default_out", "ensure_compiled"]


M = TypeVar("M")


class _Generated(Generic[M]):
    """The typed accessor of a generated module, a method of `Compiled` without arguments."""

    def __init__(self, module: str) -> None:
        self.module = module

    @overload
    def __get__(self, compiled: None, owner: type[Compiled]) -> Self: ...
    @overload
    def __get__(self, compiled: Compiled, owner: type[Compiled]) -> Callable[[], M]: ...
    def __get__(self, compiled: Compiled | None, owner: type[Compiled]) -> Self | Callable[[], M]:
        if compiled is None:  # read on the class
            return self
        return lambda: cast(M, compiled.module(self.module))


@dataclass(frozen=True)
class Compiled:
    """A compiled project: its checked spec, IR, generated files and their location."""

    spec: SpecProject
    ir: ProjectIR
    files: dict[str, str]
    out: Path

    def module(self, name: str) -> ModuleType:
        """Import a generated module (e.g. `state`, `experience_nav_experience`).

        The module runs from `files`, the compiler's own output, never from the files on disk.
        """
        return import_generated(self.out, self.ir, self.files)[name]

    # Typed access to the generated modules, e.g. `compiled.state()`: each module as its
    # protocol in `rpllearn.compiler.plan_package`, which the templates implement.
    package = _Generated[PackageModule]("__init__")
    state = _Generated[StateModule]("state")
    features = _Generated[FeaturesModule]("features")
    distributions = _Generated[DistributionsModule]("distributions")
    tasks = _Generated[TasksModule]("tasks")
    log = _Generated[LogModule]("log")

    def experience(self, experience_class: str) -> ExperienceModule:
        """The module of an experience class: its critic, collect plan and abstractions."""
        return cast(ExperienceModule, self.module(experience_module(experience_class)))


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
    """Files on disk that differ from (or are missing against) what the specs give, then every
    file or directory in the package directory that the compiler did not write.

    Nothing is exempt: a `__pycache__/` (and each file in it) is reported like any stray
    file. rpllearn never creates one there, since it runs the package from `Compiled.files`
    rather than importing it from disk (see `import_generated`); one that exists was made by
    someone importing the directory themselves, or planted, and `rpllearn compile` (which
    replaces the whole directory) removes it.
    """
    stale = []
    for name, text in compiled.files.items():
        path = compiled.out / name
        try:
            same = path.is_file() and path.read_text(encoding="utf-8") == text
        except (OSError, UnicodeDecodeError):
            same = False
        if not same:
            stale.append(name)
    if compiled.out.is_dir():
        stale.extend(sorted(_unexpected(compiled.out, set(compiled.files))))
    return stale


def _unexpected(out: Path, expected: set[str]) -> list[str]:
    """Relative names (POSIX; directories end in `/`) under `out` that are not `expected`."""
    found: list[str] = []
    # os.walk neither follows symlinked directories nor hides dot files: a symlinked directory
    # is reported by its name, a symlinked file like any file.
    for dirpath, dirnames, filenames in os.walk(out):
        rel = Path(dirpath).relative_to(out)
        found.extend(f"{(rel / d).as_posix()}/" for d in dirnames)
        found.extend(n for f in filenames if (n := (rel / f).as_posix()) not in expected)
    return found


def ensure_compiled(paths: Sequence[Path], out: Path | None = None) -> Compiled:
    """Compile and write only when the package on disk is stale, so no stale plan ever runs.

    Any file the compiler did not write (a `__pycache__/` included) makes it stale, so the
    rewrite, which replaces the whole directory, leaves exactly the compiler's files.
    """
    compiled = compile_project(paths, out)
    if check_package(compiled):
        write_package(compiled.files, compiled.out)
    return compiled


class _PlanLoader(importlib.abc.InspectLoader):
    """Serves the modules of one generated package from verified text, never from disk.

    `files` maps file names relative to the package (`state.py`, `__init__.py`) to their text;
    a module is compiled from that text (its file name on disk kept for tracebacks), so no
    bytecode is read or written and no file the compiler did not produce can be imported as a
    submodule: the package's `__path__` is empty.
    """

    def __init__(self, package: str, out: Path, files: Mapping[str, str]) -> None:
        self.package = package
        self.out = out
        self.files = dict(files)

    def file_of(self, fullname: str) -> str | None:
        """The file that holds module `fullname`, if it belongs to this package."""
        if fullname == self.package:
            return "__init__.py"
        prefix, dot, rest = fullname.partition(".")
        if prefix != self.package or not dot or not rest:
            return None
        rel = rest.replace(".", "/")
        if rel.rsplit("/", 1)[-1] == "__init__":
            return None
        for name in (f"{rel}.py", f"{rel}/__init__.py"):
            if name in self.files:
                return name
        return None

    def _file(self, fullname: str) -> str:
        name = self.file_of(fullname)
        if name is None:
            raise ImportError(f"{fullname} is not a module of {self.package}", name=fullname)
        return name

    def spec(self, fullname: str) -> importlib.machinery.ModuleSpec | None:
        name = self.file_of(fullname)
        if name is None:
            return None
        return importlib.util.spec_from_loader(
            fullname, self, origin=str(self.out / name), is_package=self._is_init(name)
        )

    @staticmethod
    def _is_init(name: str) -> bool:
        return name.rsplit("/", 1)[-1] == "__init__.py"

    def is_package(self, fullname: str) -> bool:
        return self._is_init(self._file(fullname))

    def get_source(self, fullname: str) -> str:
        return self.files[self._file(fullname)]

    def get_code(self, fullname: str) -> CodeType:
        name = self._file(fullname)
        # dont_inherit: this module's `from __future__` flags must not leak into the plan's.
        return compile(self.files[name], str(self.out / name), "exec", dont_inherit=True)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        name = self._file(module.__name__)
        module.__file__ = str(self.out / name)
        exec(self.get_code(module.__name__), module.__dict__)


class _PlanFinder(importlib.abc.MetaPathFinder):
    """First on `sys.meta_path`: answers only for the generated packages registered in it."""

    def __init__(self) -> None:
        self.packages: dict[str, _PlanLoader] = {}

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None,
        target: ModuleType | None = None,
        /,
    ) -> importlib.machinery.ModuleSpec | None:
        loader = self.packages.get(fullname.partition(".")[0])
        return None if loader is None else loader.spec(fullname)


_FINDER = _PlanFinder()
_imported: dict[tuple[str, str], dict[str, ModuleType]] = {}


def _loaded(package: str) -> list[str]:
    return [n for n in sys.modules if n == package or n.startswith(f"{package}.")]


def _served_by(loader: _PlanLoader) -> bool:
    """Whether every loaded module of `loader`'s package was run by `loader`."""
    return all(
        getattr(getattr(sys.modules[n], "__spec__", None), "loader", None) is loader
        for n in _loaded(loader.package)
    )


def import_generated(
    out: Path, ir: ProjectIR, files: Mapping[str, str] | None = None
) -> dict[str, ModuleType]:
    """Import every module of a generated package under a name unique to its spec hash.

    The modules are compiled from `files` (default: `render(ir)`), the compiler's output that
    `ensure_compiled` compares with the disk, and never imported from `out`: neither a
    `__pycache__/*.pyc` nor any other file there can run, and nothing is written there.
    `out` only names the modules' files (for tracebacks) and keys the cache.
    """
    key = (str(out.resolve()), ir.sha256)
    if key in _imported:
        return _imported[key]
    texts = dict(render(ir) if files is None else files)
    pkg_name = f"rpllearn_plan_{ir.name}_{ir.sha256[:12]}"
    loader = _FINDER.packages.get(pkg_name)
    if loader is None or loader.files != texts or not _served_by(loader):
        # Never reuse a module run from other text (or by anyone else) under this name.
        for name in _loaded(pkg_name):
            del sys.modules[name]
        _FINDER.packages[pkg_name] = _PlanLoader(pkg_name, out.resolve(), texts)
    if sys.meta_path[:1] != [_FINDER]:  # ahead of every finder that searches the disk
        if _FINDER in sys.meta_path:
            sys.meta_path.remove(_FINDER)
        sys.meta_path.insert(0, _FINDER)
    package = importlib.import_module(pkg_name)
    modules: dict[str, ModuleType] = {"__init__": package}
    names = [*MODULES, *(experience_module(c.name) for c in ir.classes)]
    for name in names:
        modules[name] = importlib.import_module(f"{pkg_name}.{name}")
    if getattr(package, "SPEC_SHA256", None) != ir.sha256:
        raise CompileError(f"the package in {out} was not generated from these specs")
    _imported[key] = modules
    return modules
