"""`rpllearn fit-robot`: the Robot's dynamics fitted to recorded logs."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import CommandTiming, ExitCode, SpecsArg, _run, app

if TYPE_CHECKING:
    pass


@app.command("fit-robot")
def fit_robot(
    paths: SpecsArg,
    log: Annotated[
        list[Path],
        typer.Option("--log", help="A recorded log (.jsonl, or the paper's format); repeatable."),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out", "-o", help="The fitted Robot document; the fit report is written beside it."
        ),
    ] = Path("robot.yaml"),
    commands: Annotated[
        CommandTiming,
        typer.Option(
            "--commands",
            help="issued: a step's command was given after its percept (the paper's order); "
            "in-force: it was in force while the percept was taken (rpllearn collect).",
        ),
    ] = CommandTiming.issued,
    boot: Annotated[
        int, typer.Option("--boot", min=0, help="Bootstrap resamples for the uncertainties.")
    ] = 200,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the bootstrap.")] = 0,
) -> None:
    """Fit the Robot's dynamics to recorded logs: acceleration limits, wheel-speed saturation,
    command latency, actuation and perception noise, each with a bootstrap uncertainty.

    Writes the Robot document (in the project's units) and robot.fit.md/.json/.png beside
    it. When the logs show dynamics the simulator cannot express, it warns (exit 0).
    Example: rpllearn fit-robot specs/agilo --log run1.jsonl --log run2.jsonl --out fitted.yaml
    """
    from rpllearn.compiler.pipeline import compile_project
    from rpllearn.fit import fit_robot as fit
    from rpllearn.fit.logs import COMMAND_TIMINGS
    from rpllearn.fit.report import summary_lines, write_fit
    from rpllearn.runtime.binding import pioneer_params
    from rpllearn.spec import models as m

    timing = COMMAND_TIMINGS[commands.value]
    compiled = _run(lambda: compile_project(paths))
    if out.resolve() in {Path(f).resolve() for f in compiled.spec.files}:
        typer.echo(
            f"error: {out} is a file of the project; write the fitted Robot elsewhere (--out) "
            "and swap it in",
            err=True,
        )
        raise typer.Exit(ExitCode.ERROR)
    result = _run(lambda: fit(compiled.ir, log, command_timing=timing, n_boot=boot, seed=seed))
    doc = compiled.spec.one(m.Robot)
    robot = doc.model if doc is not None else None
    files = _run(lambda: write_fit(result, robot, pioneer_params(compiled.ir), out))
    for line in summary_lines(result, robot):
        typer.echo(line)
    for f in files:
        typer.echo(f"wrote {f}")
    if not result.check.fits:
        typer.echo(f"warning: {result.check.summary()}; see {files[1]}", err=True)
