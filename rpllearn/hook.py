"""`rpllearn-validate-hook`: validate the spec projects that hold the given files.

A pre-commit hook gets the changed files, not the projects, and one project's files only
make sense together (a task names the variables another file declares). So each file is
mapped to its project directory and every project found runs through `rpllearn validate`
once, with its output and exit code (0 valid, 2 invalid, 3 internal error; the worst
counts).

The project of a YAML file: its directory, if that directory holds an rpllearn document
(a YAML file with a top-level ``kind:`` of a document kind), extended upwards while the
parent directory holds one too, since a project reads its subdirectories with it. A YAML
file whose directory holds no rpllearn document is not part of a project and is skipped
(a CI workflow, a ``.pre-commit-config.yaml``). A directory given is a project as it is.
The documents are found by a plain text scan, so a file YAML cannot parse still leads to
its project, whose validation then locates the error.
"""

from __future__ import annotations

import enum
import functools
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated

import typer

from rpllearn.cli import ExitCode
from rpllearn.cli import app as cli_app
from rpllearn.spec.models import DOCUMENT_KINDS

__all__ = ["holds_documents", "main", "project_of", "projects"]

_YAML_SUFFIXES = (".yaml", ".yml")
_KIND = re.compile(r"""^kind:[ \t]*["']?(\w+)["']?[ \t]*(?:#.*)?$""", re.MULTILINE)


def holds_documents(directory: Path) -> bool:
    """Whether a YAML file directly in `directory` has a top-level ``kind:`` of an
    rpllearn document kind. A text scan, not a YAML parse: a file with a syntax error
    still counts, so that its project's validation reports the error."""
    try:
        files = sorted(p for p in directory.iterdir() if p.name.endswith(_YAML_SUFFIXES))
    except OSError:
        return False
    for path in files:
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        if any(kind in DOCUMENT_KINDS for kind in _KIND.findall(text)):
            return True
    return False


def project_of(path: Path, holds: Callable[[Path], bool] = holds_documents) -> Path | None:
    """The spec project directory `path` belongs to (see the module's docstring), or None
    for a file outside every project. Inside the working directory (the repository a hook
    runs in) the search stops there, and the project is named relative to it."""
    if path.is_dir():
        return path
    here = path.absolute().parent.resolve()
    if not holds(here):
        return None
    top = Path.cwd().resolve()
    while here != top and here.parent != here and holds(here.parent):
        here = here.parent
    return here.relative_to(top) if here.is_relative_to(top) else here


def projects(paths: Iterable[Path]) -> list[Path]:
    """The distinct projects of `paths`, in the order they are first met; each directory
    is scanned once however many of the files share it."""
    holds = functools.cache(holds_documents)
    found: dict[Path, Path] = {}
    for path in paths:
        project = project_of(path, holds)
        if project is not None:
            found.setdefault(project.resolve(), project)
    return list(found.values())


class HookFormat(enum.StrEnum):
    """The output formats of the hook: those of `rpllearn validate` that can follow one
    another, one project after the other."""

    text = "text"
    github = "github"


def _validate(project: Path, fmt: HookFormat) -> int:
    """`rpllearn validate PROJECT --format FMT` in this process: its output and exit code,
    so the hook reports exactly what the command does."""
    code = cli_app(
        ["validate", str(project), "--format", fmt.value],
        prog_name="rpllearn",
        standalone_mode=False,
    )
    return int(code or ExitCode.OK)


hook_app = typer.Typer(add_completion=False, pretty_exceptions_enable=False)


@hook_app.command()
def validate_changed(
    files: Annotated[
        list[Path] | None,
        typer.Argument(
            help="Changed files (as pre-commit passes them) or spec project directories.",
            show_default=False,
        ),
    ] = None,
    fmt: Annotated[
        HookFormat,
        typer.Option("--format", "-f", help="text, or github (Actions annotations)."),
    ] = HookFormat.text,
) -> None:
    """Validate the spec projects that hold FILES, each once.

    Exit 0 when every project is valid, 2 when one is not, 3 on an internal error.
    """
    codes = []
    for project in projects(files or []):
        if fmt is HookFormat.text:
            typer.echo(f"rpllearn validate {project}")
        codes.append(_validate(project, fmt))
    raise typer.Exit(max(codes, default=ExitCode.OK))


def main() -> None:
    """Console entry point of the pre-commit hook."""
    hook_app(prog_name="rpllearn-validate-hook")
