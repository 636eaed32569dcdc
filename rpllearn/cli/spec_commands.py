"""The commands over specs alone: `validate`, `schema`, `docs`, `explain` and `compile`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import ExitCode, OutputFormat, SpecsArg, _help, _run, app
from rpllearn.errors import SpecError

if TYPE_CHECKING:
    pass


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
    from rpllearn.spec.check import InvalidProject, load_project

    def go() -> int:
        try:
            project = load_project(paths)
        except SpecError as exc:
            n = exc.n_documents if isinstance(exc, InvalidProject) else 0
            typer.echo(render(exc.diagnostics, fmt.value, n))
            return ExitCode.ERROR
        typer.echo(render([], fmt.value, project.n_documents))
        return ExitCode.OK

    raise typer.Exit(_run(go))


@app.command()
def schema(
    out: Annotated[Path, typer.Option("--out", "-o", help="Directory to write to.")] = Path(
        "schemas"
    ),
    check: Annotated[
        bool, typer.Option("--check", help="Exit 1 if the files on disk are stale.")
    ] = False,
) -> None:
    """Write the JSON Schema of every document kind (for editor completion and CI)."""
    from rpllearn.schema import write_schemas

    _written_or_stale(out, check, _run(lambda: write_schemas(out, check=check)))


@app.command()
def docs(
    out: Annotated[Path, typer.Option("--out", "-o", help="Directory to write to.")] = Path("docs"),
    check: Annotated[
        bool, typer.Option("--check", help="Exit 1 if the pages on disk are stale.")
    ] = False,
) -> None:
    """Write the reference pages generated from the code: the spec language
    (docs/reference.md), the diagnostics (docs/diagnostics.md), the expression functions
    (docs/expressions.md) and what the simulator simulates (docs/simulator.md)."""
    from rpllearn.docs import write_docs

    _written_or_stale(out, check, _run(lambda: write_docs(out, check=check)))


def _written_or_stale(out: Path, check: bool, names: list[str]) -> None:
    """Name the files written, or with `check` the stale ones (exit 1 if there are any)."""
    for name in names:
        typer.echo(f"{'stale' if check else 'wrote'}: {out / name}")
    if check and names:
        raise typer.Exit(ExitCode.DIFF)


@app.command()
def explain(
    code: Annotated[
        str, typer.Argument(help="A diagnostic code, such as E108.", show_default=False)
    ],
) -> None:
    """Explain a diagnostic code: what it means, a spec that fails with it, and the fix.

    Example: rpllearn explain E108
    """
    from rpllearn.explain import EXPLANATIONS, explain, normalise_code

    found = normalise_code(code)
    if found is None:
        codes = ", ".join(EXPLANATIONS)
        typer.echo(f"error: no diagnostic code {code!r} (codes: {codes})", err=True)
        raise typer.Exit(ExitCode.ERROR)
    typer.echo(explain(found), nl=False)


@app.command("compile")
def compile_(
    paths: SpecsArg,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help=_help("Output directory.", default="build/<project>")),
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
    if not check_package(compiled):  # nothing to write (the directory may be read-only)
        typer.echo(f"{compiled.out} is up to date")
        return
    _run(lambda: write_package(compiled.files, compiled.out))
    typer.echo(f"wrote {len(compiled.files)} files to {compiled.out}")
