"""`rpllearn experiences`: list, show, delete, export stored experiences, upgrade a database."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypedDict

import typer

from rpllearn.cli.common import ExitCode, SpecsArg, SubGroup, _output_dir, _run, app
from rpllearn.cli.options import DbOpt, options_of
from rpllearn.defaults import DEFAULT_DB, ExportFormat

if TYPE_CHECKING:
    from rpllearn.compiler.pipeline import Compiled
    from rpllearn.db.store import EpisodeStore

experiences_app = typer.Typer(help="Inspect, delete and export stored experiences.", cls=SubGroup)
app.add_typer(experiences_app, name="experiences")


def _store(paths: list[Path], db: Path, read_only: bool = True) -> tuple[Compiled, EpisodeStore]:
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.db.store import EpisodeStore

    compiled = _run(lambda: ensure_compiled(paths))
    return compiled, _run(lambda: EpisodeStore(db, compiled.ir, read_only=read_only))


RunOpt = Annotated[
    str | None,
    typer.Option("--run", help="Run key, or run number as 'experiences list' shows it."),
]
StatusOpt = Annotated[
    str | None, typer.Option("--status", help="Episode status: succeeded, aborted or failed.")
]
ClassOpt = Annotated[str | None, typer.Option("--experience-class", "-e", help="Experience class.")]


class EpisodeFilter(TypedDict):
    """Which episodes `delete` and `export` take: every one that matches all that is given."""

    run: str | None
    status: str | None
    experience_class: str | None


def _episodes(
    run: RunOpt = None, status: StatusOpt = None, experience_class: ClassOpt = None
) -> EpisodeFilter:
    """The episode filter options (`--run`, `--status`, `--experience-class`)."""
    return EpisodeFilter(run=run, status=status, experience_class=experience_class)


@experiences_app.command("list")
def experiences_list(paths: SpecsArg, db: DbOpt = DEFAULT_DB) -> None:
    """List collection runs: their episode ids (RUN:INDEX) and counts by status."""
    from rpllearn.db.export import format_runs, list_runs

    _, store = _store(paths, db)
    for line in format_runs(_run(lambda: list_runs(store)), db):
        typer.echo(line)


@experiences_app.command("show")
def experiences_show(
    paths: SpecsArg,
    episode: Annotated[
        str | None,
        typer.Option(
            "--episode", help="Episode as RUN:INDEX (e.g. 1:0, see 'experiences list') or its id."
        ),
    ] = None,
    run: RunOpt = None,
    index: Annotated[
        int | None, typer.Option("--index", min=0, help="Episode index in --run.")
    ] = None,
    db: DbOpt = DEFAULT_DB,
    steps: Annotated[int, typer.Option("--steps", min=0, help="Raw steps to print.")] = 10,
) -> None:
    """Show one episode: parameters, status and its first raw steps, with their units."""
    from rpllearn.db.export import format_episode, resolve_episode, show_episode

    _, store = _store(paths, db)
    ep = _run(lambda: show_episode(store, resolve_episode(store, episode, run=run, index=index)))
    import shutil

    for line in format_episode(ep, steps, shutil.get_terminal_size().columns):
        typer.echo(line)


@experiences_app.command("delete")
@options_of(where=_episodes)
def experiences_delete(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    *,
    where: EpisodeFilter,  # --run, --status, --experience-class
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Say what would be deleted; delete nothing.")
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", "-y", help="Delete without asking.")] = False,
) -> None:
    """Delete episodes (with their raw and abstract rows) that match every filter given (by
    run, status and class), and the runs left without episodes. Asks first unless --yes."""
    from rpllearn.db.export import Deleted, delete_episodes, format_deleted

    _, store = _store(paths, db, read_only=False)

    def delete(dry: bool) -> Deleted:
        return delete_episodes(store, **where, dry_run=dry)

    if not (dry_run or yes):
        plan = _run(lambda: delete(True))
        if plan.episodes == 0 and not plan.runs:
            typer.echo("nothing to delete: no episode matches")
            return
        what = format_deleted(plan, db)[:-1]  # without "nothing deleted (dry run)"
        if not sys.stdin.isatty():
            typer.echo(
                f"error: {what[0]}, but stdin is not a terminal to confirm it: add --yes to "
                "delete, or --dry-run to only see what would be deleted",
                err=True,
            )
            raise typer.Exit(ExitCode.ERROR)
        for line in what:
            typer.echo(line)
        if not typer.confirm("delete them?", default=False):
            typer.echo("nothing deleted")
            return
    done = _run(lambda: delete(dry_run))
    if done.episodes == 0 and not done.runs:
        typer.echo("nothing to delete: no episode matches")
        return
    for line in format_deleted(done, db):
        typer.echo(line)


@experiences_app.command("export")
@options_of(where=_episodes)
def experiences_export(
    paths: SpecsArg,
    out: Annotated[
        Path, typer.Option("--out", "-o", callback=_output_dir, help="Output directory.")
    ],
    fmt: Annotated[
        ExportFormat,
        typer.Option(
            "--format",
            "-f",
            help="parquet (a <table>.parquet per table), jsonl (experiences.jsonl) or paper "
            "(experiences.log, the paper's log format).",
        ),
    ] = ExportFormat.parquet,
    db: DbOpt = DEFAULT_DB,
    *,
    where: EpisodeFilter,  # --run, --status, --experience-class
) -> None:
    """Export episodes to Parquet (with units as field metadata), JSON Lines or the paper's
    log format: those matching every filter given (all without one). Files of the same name
    in --out are replaced; a filter that matches nothing is an error and writes nothing."""
    from rpllearn.db.export import count_matching, export

    compiled, store = _store(paths, db)
    files = _run(lambda: export(compiled, store, out, fmt, **where))
    n = count_matching(store, **where)
    typer.echo(f"exported {n} episode{'s' * (n != 1)} ({fmt.value}):")
    for f in files:
        typer.echo(f"wrote {f}")


@experiences_app.command("upgrade")
def experiences_upgrade(paths: SpecsArg, db: DbOpt = DEFAULT_DB) -> None:
    """Upgrade an episode database of an earlier schema version in place: version 1 stored
    the abstract experiences as rows, which are dropped; views compute them from the raw
    steps. Episodes, raw steps and runs stay as they are."""
    from rpllearn.compiler.ddl import SCHEMA_VERSION
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.db.upgrade import upgrade

    compiled = _run(lambda: ensure_compiled(paths))
    done = _run(lambda: upgrade(db, compiled.ir))
    if done.version == SCHEMA_VERSION:
        typer.echo(f"{db} has schema version {SCHEMA_VERSION} already: nothing to upgrade")
        return
    files = f" and {done.files} Parquet files" if done.files else ""
    typer.echo(
        f"upgraded {db} from schema version {done.version} to {SCHEMA_VERSION}: dropped "
        f"{done.rows} stored abstract rows{files} of {', '.join(done.tables) or 'no table'}; "
        "they are views now"
    )
