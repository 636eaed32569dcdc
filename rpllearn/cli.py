"""The `rpllearn` command line: thin commands over the library.

Heavy dependencies (torch, duckdb, ray, matplotlib) are imported inside the commands that
need them, so `rpllearn --help` and `rpllearn validate` start fast.
"""

from __future__ import annotations

import enum
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, TypeVar

import typer

from rpllearn import __version__
from rpllearn.errors import RpllearnError, SpecError

__all__ = ["ExitCode", "app", "main"]


class ExitCode(enum.IntEnum):
    """Process exit codes of every command."""

    OK = 0
    DIFF = 1  # `--check` found stale output
    ERROR = 2  # the input is wrong: a spec error, a missing database, ...
    INTERNAL = 3  # a bug in rpllearn


class OutputFormat(enum.StrEnum):
    text = "text"
    json = "json"
    github = "github"


app = typer.Typer(
    name="rpllearn",
    help=(
        "Declarative, executable robot learning problems.\n\n"
        "Write the learning problem as YAML documents (state variables, feature languages, "
        "experience classes, distributions, control tasks, learning elements and problems); "
        "rpllearn validates, compiles, collects experiences in a simulator, learns routines "
        "and evaluates them."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

_state = {"debug": False}
R = TypeVar("R")

SpecsArg = Annotated[
    list[Path],
    typer.Argument(help="Spec project directories or YAML files.", show_default=False),
]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"rpllearn {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks on errors.")] = False,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    _state["debug"] = debug


def _run(fn: Callable[[], R]) -> R:
    """Call the library; map rpllearn errors to exit codes and messages."""
    try:
        return fn()
    except SpecError as exc:
        from rpllearn.diagnostics import render

        typer.echo(render(exc.diagnostics, "text", 0), err=True)
        raise typer.Exit(ExitCode.ERROR) from None
    except RpllearnError as exc:
        if _state["debug"]:
            traceback.print_exc()
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(ExitCode.ERROR) from None
    except (typer.Exit, typer.Abort, KeyboardInterrupt):
        raise
    except Exception as exc:
        if _state["debug"]:
            traceback.print_exc()
        typer.echo(f"internal error: {type(exc).__name__}: {exc} (rerun with --debug)", err=True)
        raise typer.Exit(ExitCode.INTERNAL) from None


@app.command()
def validate(
    paths: SpecsArg,
    fmt: Annotated[
        OutputFormat,
        typer.Option("--format", "-f", help="text, json, or github (Actions annotations)."),
    ] = OutputFormat.text,
) -> None:
    """Check spec projects: every error with file:line:col. Exit 0 valid, 2 invalid.

    Example: rpllearn validate specs/agilo --format github
    """
    from rpllearn.diagnostics import render
    from rpllearn.spec.check import load_project

    def go() -> int:
        try:
            project = load_project(paths)
        except SpecError as exc:
            typer.echo(render(exc.diagnostics, fmt.value, 0))
            return ExitCode.ERROR
        typer.echo(render([], fmt.value, project.n_documents))
        return ExitCode.OK

    raise typer.Exit(_run(go))


@app.command()
def schema(
    out: Annotated[Path, typer.Option("--out", help="Directory to write to.")] = Path("schemas"),
    check: Annotated[
        bool, typer.Option("--check", help="Exit 1 if the files on disk are stale.")
    ] = False,
) -> None:
    """Write the JSON Schema of every document kind (for editor completion and CI)."""
    from rpllearn.schema import write_schemas

    stale = _run(lambda: write_schemas(out, check=check))
    for name in stale:
        typer.echo(f"{'stale' if check else 'wrote'}: {out / name}")
    if check and stale:
        raise typer.Exit(ExitCode.DIFF)


@app.command("compile")
def compile_(
    paths: SpecsArg,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Output directory [default: build/<project>]."),
    ] = None,
    check: Annotated[
        bool, typer.Option("--check", help="Write nothing; exit 1 if the output on disk is stale.")
    ] = False,
) -> None:
    """Compile specs into a typed Python plan package and the DuckDB schema.

    Example: rpllearn compile specs/agilo --out build/agilo
    """
    from rpllearn.compiler.codegen import write_package
    from rpllearn.compiler.pipeline import check_package, compile_project

    compiled = _run(lambda: compile_project(paths, out))
    if check:
        stale = check_package(compiled)
        for name in stale:
            typer.echo(f"stale: {compiled.out / name}")
        if stale:
            raise typer.Exit(ExitCode.DIFF)
        typer.echo(f"{compiled.out} is up to date")
        return
    _run(lambda: write_package(compiled.files, compiled.out))
    typer.echo(f"wrote {len(compiled.files)} files to {compiled.out}")


def main() -> None:
    """Console entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)


if __name__ == "__main__":
    main()
