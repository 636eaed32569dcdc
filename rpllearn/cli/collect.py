"""`rpllearn collect`: experiences into the episode database, actively or from a log."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import SpecsArg, _run, app
from rpllearn.cli.options import (
    DbOpt,
    DistributionOpt,
    ParamOpt,
    PassiveOpt,
    _collection,
    _parse_params,
    options_of,
)
from rpllearn.defaults import DEFAULT_DB, StorageLayout

if TYPE_CHECKING:
    from rpllearn.compiler.pipeline import Compiled
    from rpllearn.pipeline import RunOptions
    from rpllearn.runtime.executor import CollectReport


@app.command()
@options_of(collection=_collection)
def collect(
    paths: SpecsArg,
    experience_class: Annotated[
        str, typer.Option("--experience-class", "-e", help="The experience class to collect.")
    ],
    distribution: DistributionOpt = None,
    db: DbOpt = DEFAULT_DB,
    passive: PassiveOpt = None,
    param: ParamOpt = [],  # noqa: B006 - typer reads the default
    *,
    collection: RunOptions,  # --seed to --data-dir, declared once in cli.options
) -> None:
    """Collect experiences into the episode database (active or passive), resumably.

    A collection that was interrupted resumes where it stopped (whole shards are stored); one
    that is complete stores nothing. Example: rpllearn collect specs/agilo -e nav_experience
    -d medium_curves
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.progress import collect_summary

    compiled = _run(lambda: ensure_compiled(paths))
    overrides = _parse_params(param)  # a usage error, reported by typer (exit 2)
    if passive is not None:
        storage = (collection.layout, collection.data_dir)
        report = _collect_passive(compiled, db, experience_class, passive, overrides, storage)
        typer.echo(collect_summary(report, db))
        return
    from rpllearn.pipeline import collect_stage
    from rpllearn.progress import RunDisplay

    ir = compiled.ir
    dist = distribution or _run(lambda: ir.experience_class(experience_class).distribution)
    display = RunDisplay(db, typer.echo)  # the progress bar, then the summary line
    _run(lambda: collect_stage(compiled, db, experience_class, dist, collection, display))


def _collect_passive(
    compiled: Compiled,
    db: Path,
    experience_class: str,
    log: Path,
    overrides: dict[str, float],
    storage: tuple[StorageLayout | None, Path | None],
) -> CollectReport:
    from rpllearn.runtime.executor import collect_passive

    layout, data_dir = storage
    found = _run(
        lambda: collect_passive(
            compiled, db, experience_class, log, overrides, layout=layout, data_dir=data_dir
        )
    )
    why = found.detection.explain() if found.detection is not None else None
    if why is not None:  # not an error: a stream may hold no experience
        typer.echo(f"warning: {log}: nothing stored; {why}", err=True)
    elif found.detection is not None:  # None: the log was stored before
        typer.echo(f"detect parameters: {found.detection.parameters()}")
        for remark in found.detection.remarks():
            typer.echo(f"note: {remark}")
    return found
