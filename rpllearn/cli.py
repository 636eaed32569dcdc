"""The `rpllearn` command line: thin commands over the library.

Heavy dependencies (torch, duckdb, ray, matplotlib) are imported inside the commands that
need them, so `rpllearn --help` and `rpllearn validate` start fast.
"""

from __future__ import annotations

import contextlib
import enum
import errno
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TypeVar

import typer
from typer.core import TyperCommand, TyperGroup

from rpllearn import __version__
from rpllearn.defaults import DEFAULT_DB, LANES, SHARD_SIZE, Executor, ExportFormat
from rpllearn.errors import RpllearnError, SpecError

if TYPE_CHECKING:
    from rpllearn.compiler.pipeline import Compiled
    from rpllearn.db.store import EpisodeStore
    from rpllearn.evaluate import EvalReport
    from rpllearn.learn.problem import LearnedRoutine
    from rpllearn.pipeline import RunOptions
    from rpllearn.runtime.executor import CollectReport

__all__ = ["ExitCode", "app", "main"]


class ExitCode(enum.IntEnum):
    """Process exit codes of every command."""

    OK = 0
    DIFF = 1  # `--check` found stale output
    ERROR = 2  # the input is wrong: a spec error, a missing database, ...
    INTERNAL = 3  # a bug in rpllearn


class _Group(TyperGroup):
    """The command group: `--debug` is accepted anywhere before `--`, as after the command
    (`rpllearn run specs/agilo --debug`); it is handed to the root option."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        end = args.index("--") if "--" in args else len(args)
        if "--debug" in args[:end]:
            args = ["--debug", *(a for a in args[:end] if a != "--debug"), *args[end:]]
        return super().parse_args(ctx, args)


class _Command(TyperCommand):
    """A command whose usage line names its arguments in capitals, `SPECS...` (required) and
    `[NAME]` (optional), not `{specs}...`."""

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        return [
            (piece[1:].replace("}", "", 1) if piece.startswith("{") else piece).upper()
            for piece in super().collect_usage_pieces(ctx)
        ]


def _help(text: str, default: str | None = None) -> str:
    """Help text shown as written (the help renderer would read `[...]` as markup), ending
    in `[default: ...]` for a default that depends on the project or the specs."""
    if default is not None:
        text = f"{text} [default: {default}]"
    return text.replace("[", "\\[")


class CommandTiming(enum.StrEnum):
    """When a logged step's command was given: after its percept, or before it."""

    issued = "issued"
    in_force = "in-force"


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
    cls=_Group,
)

_state = {"debug": False}
R = TypeVar("R")

SpecsArg = Annotated[
    list[Path],
    typer.Argument(
        metavar="SPECS", help="Spec project directories or YAML files.", show_default=False
    ),
]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"rpllearn {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: Annotated[
        bool,
        typer.Option(
            "--debug", help="Show tracebacks on errors (accepted anywhere, also after COMMAND)."
        ),
    ] = False,
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    _state["debug"] = debug


def _run(fn: Callable[[], R]) -> R:
    """Call the library; map rpllearn errors to exit codes and messages.

    A failure removes what the command wrote to its output directory (see `_output_dir`).
    """
    try:
        result = fn()
    except SpecError as exc:
        from rpllearn.diagnostics import render

        _discard_output()
        typer.echo(render(exc.diagnostics, "text", 0), err=True)
        raise typer.Exit(ExitCode.ERROR) from None
    except RpllearnError as exc:
        _discard_output()
        if _state["debug"]:
            traceback.print_exc()
        typer.echo(f"error: {_io_error(exc) or exc}", err=True)
        raise typer.Exit(ExitCode.ERROR) from None
    except (typer.Exit, typer.Abort):
        raise
    except KeyboardInterrupt:
        _discard_output()
        raise
    except Exception as exc:
        _discard_output()
        if _state["debug"]:
            traceback.print_exc()
        io = _io_error(exc)
        if io is not None:  # the file system, not rpllearn: a full disk, a read-only directory
            typer.echo(f"error: {io}", err=True)
            raise typer.Exit(ExitCode.ERROR) from None
        typer.echo(f"internal error: {type(exc).__name__}: {exc} (rerun with --debug)", err=True)
        raise typer.Exit(ExitCode.INTERNAL) from None
    _keep_output()
    return result


def _io_error(exc: Exception) -> str | None:
    """What to tell of an error of the file system (an OSError, DuckDB's IOException when it
    writes Parquet, or an rpllearn error about the output directory), with what to do; None
    for any other error."""
    duckdb = sys.modules.get("duckdb")  # imported by rpllearn.db only, if at all
    text = str(exc)
    number = next((n for n, reason in _IO_REASONS.items() if reason in text), None)
    out = _output()
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if isinstance(exc.filename, str) else ""
        text, number = f"{where}{exc.strerror or exc}", exc.errno
    elif not (
        (duckdb is not None and isinstance(exc, duckdb.IOException))
        or (isinstance(exc, RpllearnError) and out and number and str(out[0]) in text)
    ):
        return None
    if number in (errno.ENOSPC, errno.EDQUOT):
        todo = "free some space" + (" or write elsewhere (--out)" if out else "")
    elif number in (errno.EROFS, errno.EACCES, errno.EPERM):
        todo = "write elsewhere (--out)" if out else "check the file's permissions"
    else:
        todo = "check the file and its disk"
    removed = f" (what this command wrote to {out[0]} was removed)" if out is not None else ""
    return f"{text}: {todo}{removed}"


_IO_REASONS = {
    errno.ENOSPC: "No space left",
    errno.EDQUOT: "quota exceeded",
    errno.EROFS: "Read-only file system",
    errno.EACCES: "Permission denied",
}
_MAX_TRACKED = 100_000  # entries of an output directory; a larger one is not cleaned up
_MIN_FREE_BYTES = 1 << 20  # less is a full disk: a report or an export needs more

# The output directory of the running command: (absolute path, the nearest directory that
# existed, the entries in it when the command started or its last step succeeded).
_Tracked = tuple[Path, Path, frozenset[str] | None]
_outputs: list[_Tracked] = []  # set by `_output_dir`, cleared when the command ends


def _entries(target: Path) -> frozenset[str] | None:
    found: set[str] = set()
    for root, dirs, files in os.walk(target):
        found.update(os.path.relpath(os.path.join(root, n), target) for n in (*dirs, *files))
        if len(found) > _MAX_TRACKED:
            return None
    return frozenset(found)


def _output() -> _Tracked | None:
    return _outputs[0] if _outputs else None


def _keep_output() -> None:
    """What is in the output directory now stays: a step of the command succeeded."""
    out = _output()
    if out is not None and out[0].is_dir():
        _outputs[:] = [(out[0], out[0], _entries(out[0]))]


def _discard_output() -> None:
    """Remove what the command wrote to its output directory since it started (or since its
    last step that succeeded): a failed command leaves nothing partial behind."""
    out = _output()
    if out is None:
        return
    target, existing, before = out
    if before is None:
        return
    for root, dirs, files in os.walk(target, topdown=False):
        for name in (*files, *dirs):
            path = os.path.join(root, name)
            if os.path.relpath(path, target) not in before:
                with contextlib.suppress(OSError):
                    if name in dirs and not os.path.islink(path):
                        os.rmdir(path)  # only if empty: what it held was kept
                    else:
                        os.unlink(path)
    created = target
    while existing in created.parents:  # the directories made up to the target, if empty
        with contextlib.suppress(OSError):
            created.rmdir()
        created = created.parent


def _output_dir(ctx: typer.Context, value: Path | None) -> Path | None:
    """Check an output directory before anything is written: a directory (or none yet) on a
    writable file system with space left; note what is in it (`_discard_output`)."""
    if value is None:
        return None
    target = Path(os.path.abspath(value))
    existing = target
    try:
        while not existing.exists() and existing.parent != existing:
            existing = existing.parent
        if not existing.is_dir():
            raise typer.BadParameter(f"{existing} is not a directory; choose another --out")
        st = os.statvfs(existing) if hasattr(os, "statvfs") else None
        if not os.access(existing, os.W_OK | os.X_OK):
            read_only = st is not None and bool(st.f_flag & os.ST_RDONLY)
            why = "is on a read-only file system" if read_only else "is not writable"
            raise typer.BadParameter(f"{existing} {why}; choose another --out")
        if st is not None and st.f_bavail * st.f_frsize < _MIN_FREE_BYTES:
            raise typer.BadParameter(
                f"{existing} has no space left ({st.f_bavail * st.f_frsize} bytes free); free "
                "some space or choose another --out"
            )
        _outputs[:] = [(target, existing, _entries(target))]
        ctx.call_on_close(_outputs.clear)
    except OSError as exc:
        raise typer.BadParameter(f"cannot use {value}: {exc.strerror or exc}") from None
    return value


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

    stale = _run(lambda: write_schemas(out, check=check))
    for name in stale:
        typer.echo(f"{'stale' if check else 'wrote'}: {out / name}")
    if check and stale:
        raise typer.Exit(ExitCode.DIFF)


@app.command()
def docs(
    out: Annotated[Path, typer.Option("--out", "-o", help="Directory to write to.")] = Path("docs"),
    check: Annotated[
        bool, typer.Option("--check", help="Exit 1 if the pages on disk are stale.")
    ] = False,
) -> None:
    """Write the reference pages generated from the code: the expression language's
    functions (docs/expressions.md) and what the simulator simulates (docs/simulator.md)."""
    from rpllearn.docs import write_docs

    stale = _run(lambda: write_docs(out, check=check))
    for name in stale:
        typer.echo(f"{'stale' if check else 'wrote'}: {out / name}")
    if check and stale:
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


DbOpt = Annotated[Path, typer.Option("--db", help="Episode database (DuckDB file).")]
MAX_SEED = 2**63 - 1  # seeds are stored as BIGINT
SeedOpt = Annotated[
    int,
    typer.Option(
        "--seed",
        min=0,
        max=MAX_SEED,
        help="Seed of the collection run (its parameterizations and noise): same seed, same "
        "episodes.",
    ),
]
LanesOpt = Annotated[int, typer.Option("--lanes", min=1, help="Robots simulated at once.")]
ShardSizeOpt = Annotated[
    int,
    typer.Option(
        "--shard-size",
        min=1,
        help="Parameterizations per shard: the unit of storage and of resuming (resume with "
        "the size a run started with).",
    ),
]
ShardStepsOpt = Annotated[
    int | None,
    typer.Option(
        "--shard-steps",
        min=1,
        help=_help(
            "Instead of --shard-size: shards of about this many robot-steps (for Ray).",
            default="--shard-size",
        ),
        show_default=False,
    ),
]
ExecutorOpt = Annotated[
    Executor,
    typer.Option(
        "--executor",
        help=_help(
            "Where shards are simulated: local (this process) or ray (a Ray cluster; "
            "pip install 'rpllearn[ray]')."
        ),
    ),
]
AddressOpt = Annotated[
    str | None,
    typer.Option(
        "--address",
        help=_help("Ray cluster address, with --executor ray.", default="start a local cluster"),
        show_default=False,
    ),
]
ModelsOpt = Annotated[
    Path | None,
    typer.Option(
        "--models",
        help=_help("Directory of learned routines.", default="runs/<project>/models"),
        show_default=False,
    ),
]
ProblemOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--problem",
        "-p",
        help=_help("Learning problem (repeatable, or comma-separated).", default="every problem"),
        show_default=False,
    ),
]
TasksOpt = Annotated[
    int | None,
    typer.Option(
        "--tasks",
        min=1,
        max=100_000,
        help=_help("Number of test tasks.", default="as each evaluation declares"),
        show_default=False,
    ),
]
TaskSeedOpt = Annotated[
    int | None,
    typer.Option(
        "--task-seed",
        min=0,
        max=MAX_SEED,
        help=_help("Seed of the test tasks.", default="as each evaluation declares"),
        show_default=False,
    ),
]
BaselineOpt = Annotated[
    bool,
    typer.Option("--baseline/--no-baseline", help="Also evaluate the programmed-only routines."),
]


def _parse_params(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise typer.BadParameter(f"expected NAME=NUMBER, got {item!r}") from None
    return out


def _problem_names(values: list[str] | None) -> list[str] | None:
    """The learning problems of repeated and comma-separated `--problem` values (None: all)."""
    names = [n.strip() for v in values or [] for n in v.split(",") if n.strip()]
    return list(dict.fromkeys(names)) or None


DistributionOpt = Annotated[
    str | None,
    typer.Option(
        "--distribution",
        "-d",
        help=_help(
            "The distribution of parameterizations to collect (active mode).",
            default="the class's distribution",
        ),
        show_default=False,
    ),
]
PassiveOpt = Annotated[
    Path | None,
    typer.Option(
        "--passive",
        help=_help(
            "Passive mode: run the critic over this recorded log (.jsonl or the paper's "
            "format) instead of the simulator.",
            default="active mode",
        ),
        show_default=False,
    ),
]
ParamOpt = Annotated[
    list[str],
    typer.Option(
        "--param",
        help=_help(
            "Passive mode: value of a detect parameter, NAME=VALUE (repeatable).",
            default="the values the log records, else the spec's",
        ),
        show_default=False,
    ),
]


@app.command()
def collect(
    paths: SpecsArg,
    experience_class: Annotated[
        str, typer.Option("--experience-class", "-e", help="The experience class to collect.")
    ],
    distribution: DistributionOpt = None,
    db: DbOpt = DEFAULT_DB,
    seed: SeedOpt = 0,
    passive: PassiveOpt = None,
    param: ParamOpt = [],  # noqa: B006 - typer reads the default
    executor: ExecutorOpt = Executor.local,
    address: AddressOpt = None,
    shard_size: ShardSizeOpt = SHARD_SIZE,
    shard_steps: ShardStepsOpt = None,
    lanes: LanesOpt = LANES,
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
        report = _collect_passive(compiled, db, experience_class, passive, overrides)
    else:
        from rpllearn.pipeline import RunOptions

        options = RunOptions(
            seed=seed,
            shard_size=shard_size,
            shard_steps=shard_steps,
            lanes=lanes,
            executor=executor,
            ray_address=address,
        )
        report = _collect_active(compiled, db, experience_class, distribution, options)
    typer.echo(collect_summary(report, db))


def _collect_passive(
    compiled: Compiled, db: Path, experience_class: str, log: Path, overrides: dict[str, float]
) -> CollectReport:
    from rpllearn.runtime.executor import collect_passive

    found = _run(lambda: collect_passive(compiled, db, experience_class, log, overrides))
    why = found.detection.explain() if found.detection is not None else None
    if why is not None:  # not an error: a stream may hold no experience
        typer.echo(f"warning: {log}: nothing stored; {why}", err=True)
    elif found.detection is not None:  # None: the log was stored before
        typer.echo(f"detect parameters: {found.detection.parameters()}")
        remark = found.detection.remark()
        if remark is not None:
            typer.echo(f"note: {remark}")
    return found


def _collect_active(
    compiled: Compiled,
    db: Path,
    experience_class: str,
    distribution: str | None,
    opts: RunOptions,
) -> CollectReport:
    from rpllearn.progress import collect_progress
    from rpllearn.runtime.collect import CollectOptions
    from rpllearn.runtime.executor import collect as run_collect
    from rpllearn.runtime.executor import shard_size_for_steps

    ir = compiled.ir
    dist = distribution or _run(lambda: ir.experience_class(experience_class).distribution)
    size = opts.shard_size
    if opts.shard_steps is not None:
        steps = opts.shard_steps
        size = _run(lambda: shard_size_for_steps(compiled, experience_class, steps))
    total = _run(lambda: ir.distribution(dist).size)
    with collect_progress(f"collect {experience_class} / {dist}", total) as progress:
        return _run(
            lambda: run_collect(
                compiled,
                db,
                experience_class,
                dist,
                seed=opts.seed,
                shard_size=size,
                options=CollectOptions(lanes=opts.lanes),
                executor=opts.executor,
                ray_address=opts.ray_address,
                progress=progress,
            )
        )


experiences_app = typer.Typer(help="Inspect, delete and export stored experiences.")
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
def experiences_delete(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    run: RunOpt = None,
    status: StatusOpt = None,
    experience_class: ClassOpt = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Say what would be deleted; delete nothing.")
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", "-y", help="Delete without asking.")] = False,
) -> None:
    """Delete episodes (with their raw and abstract rows) by run, status or class, and the
    runs left without episodes. Asks first unless --yes."""
    from rpllearn.db.export import Deleted, delete_episodes, format_deleted

    _, store = _store(paths, db, read_only=False)

    def delete(dry: bool) -> Deleted:
        return delete_episodes(
            store, run=run, status=status, experience_class=experience_class, dry_run=dry
        )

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
    for line in format_deleted(_run(lambda: delete(dry_run)), db):
        typer.echo(line)


@experiences_app.command("export")
def experiences_export(
    paths: SpecsArg,
    out: Annotated[
        Path, typer.Option("--out", "-o", callback=_output_dir, help="Output directory.")
    ],
    fmt: Annotated[
        ExportFormat, typer.Option("--format", "-f", help="parquet, jsonl or paper.")
    ] = ExportFormat.parquet,
    db: DbOpt = DEFAULT_DB,
    run: RunOpt = None,
    status: StatusOpt = None,
    experience_class: ClassOpt = None,
) -> None:
    """Export episodes to Parquet (with units as field metadata), JSON Lines or the paper's
    log format."""
    from rpllearn.db.export import export

    compiled, store = _store(paths, db)
    files = _run(
        lambda: export(
            compiled, store, out, fmt, run=run, status=status, experience_class=experience_class
        )
    )
    for f in files:
        typer.echo(f"wrote {f}")


@app.command()
def learn(
    paths: SpecsArg,
    problem: ProblemOpt = None,
    db: DbOpt = DEFAULT_DB,
    models: ModelsOpt = None,
) -> None:
    """Learn routines: select experiences, train the learning element (Rprop), export.

    Writes <problem>.npz (weights + metadata) and routine_<problem>.py (numpy only).
    Example: rpllearn learn specs/agilo --problem variant_2
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.learn.problem import learn_problem
    from rpllearn.progress import learn_progress, learn_summary

    _check_models_parent(models)
    compiled = _run(lambda: ensure_compiled(paths))
    names = _problem_names(problem) or [p.name for p in compiled.ir.problems]
    for name in names:

        def one(name: str = name) -> LearnedRoutine:
            lp = compiled.ir.problem(name)
            cycles = compiled.ir.element(lp.learning_element).cycles
            with learn_progress(name, cycles) as on_cycle:
                return learn_problem(compiled, db, name, models, progress=on_cycle)

        typer.echo(learn_summary(_run(one)))


def _check_models_parent(models: Path | None) -> None:
    if models is not None and not models.parent.is_dir():
        # The directory itself is made; a missing parent is more likely a typo than a wish.
        raise typer.BadParameter(
            f"{models.parent} does not exist: create it, or give another directory",
            param_hint="--models",
        )


ControlTaskOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--control-task",
        "-t",
        help=_help(
            "Control task to evaluate (repeatable).",
            default="every task that declares an evaluation and uses a --problem",
        ),
        show_default=False,
    ),
]
EVALUATIONS = "runs/<project>/evaluations/<task>/<problems>-seed<k>-tasks<n>"
ReportOutOpt = Annotated[
    Path | None,
    typer.Option(
        "--out",
        "-o",
        callback=_output_dir,
        help=_help(
            "Report directory (with several control tasks, one directory per task in it).",
            default=EVALUATIONS,
        ),
        show_default=False,
    ),
]


@app.command("evaluate")
def evaluate_(
    paths: SpecsArg,
    problem: ProblemOpt = None,
    control_task: ControlTaskOpt = None,
    tasks: TasksOpt = None,
    task_seed: TaskSeedOpt = None,
    models: ModelsOpt = None,
    out: ReportOutOpt = None,
    baseline: BaselineOpt = True,
    db: Annotated[
        Path,
        typer.Option("--db", help="Episode database, for the plots of the selected experiences."),
    ] = DEFAULT_DB,
    # The former names of --problem, --control-task and --task-seed, still understood:
    problems: Annotated[list[str] | None, typer.Option("--problems", hidden=True)] = None,
    task: Annotated[list[str] | None, typer.Option("--task", hidden=True)] = None,
    seed: Annotated[int | None, typer.Option("--seed", min=0, max=MAX_SEED, hidden=True)] = None,
) -> None:
    """Compare the routines of control tasks on the test tasks their specs declare.

    Every routine (learned variants and programmed baselines) meets the same test tasks and
    the same simulator noise. Writes report.md, report.json, PNG plots and the first courses
    as logs (and, when the episode database is there, the selected experiences of each
    problem). Each evaluation has its own report directory, named after what it evaluated
    (the report of `rpllearn run` stays as it is). Example: rpllearn evaluate specs/agilo
    --problem variant_2 --problem variant_3 --task-seed 1
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.pipeline import RunOptions
    from rpllearn.progress import report_lines

    compiled = _run(lambda: ensure_compiled(paths))
    ir = compiled.ir
    names = _problem_names([*(problem or []), *(problems or [])])
    _run(lambda: [ir.problem(name) for name in names or []])  # an unknown name is an error
    chosen = _evaluated_tasks(compiled, [*(control_task or []), *(task or [])], names)
    seed = task_seed if task_seed is not None else seed
    opts = RunOptions(problems=names, models=models, n_tasks=tasks, task_seed=seed)
    for task_name in chosen:
        if out is None:
            target = _evaluation_dir(compiled, task_name, names, tasks, seed, baseline)
        else:
            target = out / task_name if len(chosen) > 1 else out

        def one(task_name: str = task_name, target: Path = target) -> EvalReport:
            return _evaluate_one(compiled, task_name, target, opts, baseline, db)

        for line in report_lines(_run(one), target):
            typer.echo(line)


def _evaluated_tasks(compiled: Compiled, given: list[str], names: list[str] | None) -> list[str]:
    from rpllearn.evaluate import evaluable_tasks

    chosen = given or _run(lambda: evaluable_tasks(compiled.ir, names))
    if not chosen:
        typer.echo(
            "error: no control task declares an evaluation"
            + (f" that uses {', '.join(names)}" if names else "")
            + "; add 'evaluation:' to a ControlTask",
            err=True,
        )
        raise typer.Exit(ExitCode.ERROR)
    return list(dict.fromkeys(chosen))


def _evaluation_dir(
    compiled: Compiled,
    task_name: str,
    names: list[str] | None,
    n_tasks: int | None,
    seed: int | None,
    baseline: bool,
) -> Path:
    """runs/<project>/evaluations/<task>/<problems>-seed<k>-tasks<n>: one directory per
    evaluation, so that no evaluation overwrites another's report (or the one of `run`)."""
    from rpllearn.evaluate import problems_of

    ir = compiled.ir
    control_task = _run(lambda: ir.task(task_name))
    declared = control_task.evaluation  # None: evaluate() says that it declares none
    uses = problems_of(ir, control_task)
    used = [p for p in names or [q.name for q in ir.problems] if p in uses]
    seed = seed if seed is not None else (declared.seed if declared is not None else 0)
    n_tasks = n_tasks if n_tasks is not None else (declared.tasks if declared else 0)
    label = f"{'+'.join(used) or 'programmed'}-seed{seed}-tasks{n_tasks}"
    label += "" if baseline else "-no-baseline"
    return Path("runs") / ir.name / "evaluations" / task_name / label


def _evaluate_one(
    compiled: Compiled, task_name: str, target: Path, opts: RunOptions, baseline: bool, db: Path
) -> EvalReport:
    from rpllearn.evaluate import evaluate, problems_of
    from rpllearn.pipeline import plot_training_sets
    from rpllearn.progress import evaluate_progress

    ir = compiled.ir
    with evaluate_progress(task_name) as on_step:
        report = evaluate(
            compiled,
            task_name,
            target,
            problems=opts.problems,
            n_tasks=opts.n_tasks,
            seed=opts.task_seed,
            models_dir=opts.models,
            baseline=baseline,
            progress=on_step,
        )
        if db.exists():
            uses = problems_of(ir, ir.task(task_name))
            used = [p for p in opts.problems or [q.name for q in ir.problems] if p in uses]
            plot_training_sets(compiled, db, used, target)
    return report


RunOutOpt = Annotated[
    Path | None,
    typer.Option(
        "--out",
        "-o",
        help=_help(
            "Output directory: the learned routines in models/ (unless --models), the report "
            "in report/.",
            default="runs/<project>",
        ),
        show_default=False,
    ),
]
RunModelsOpt = Annotated[
    Path | None,
    typer.Option(
        "--models",
        help=_help("Directory of learned routines.", default="<out>/models"),
        show_default=False,
    ),
]


@app.command("run")
def run_(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    out: RunOutOpt = None,
    problem: ProblemOpt = None,
    seed: SeedOpt = 0,
    lanes: LanesOpt = LANES,
    shard_size: ShardSizeOpt = SHARD_SIZE,
    shard_steps: ShardStepsOpt = None,
    executor: ExecutorOpt = Executor.local,
    address: AddressOpt = None,
    models: RunModelsOpt = None,
    tasks: TasksOpt = None,
    task_seed: TaskSeedOpt = None,
    baseline: BaselineOpt = True,
) -> None:
    """The whole pipeline: validate, compile, collect, learn every problem, evaluate, report.

    Takes the options of the stages it runs (collect: --seed, --lanes, --shard-size,
    --executor, ...; learn: --problem, --models; evaluate: --tasks, --task-seed, --baseline).
    Evaluates every control task that declares an evaluation and uses a learned routine, into
    <out>/report (one directory per task when there are several). Shows one stage at a time
    and a line as each finishes. Example: rpllearn run specs/agilo
    """
    from rpllearn.pipeline import RunOptions, compile_stage, run_all
    from rpllearn.progress import RunDisplay, compile_summary

    _check_models_parent(models)
    done = _run(lambda: compile_stage(paths))
    compiled = done.compiled
    n_docs = compiled.spec.n_documents
    typer.echo(compile_summary(compiled.ir.name, n_docs, compiled.out, done.written))
    target = out or Path("runs") / compiled.ir.name
    options = RunOptions(
        seed=seed,
        shard_size=shard_size,
        shard_steps=shard_steps,
        lanes=lanes,
        executor=executor,
        ray_address=address,
        problems=_problem_names(problem),
        models=models,
        n_tasks=tasks,
        task_seed=task_seed,
        baseline=baseline,
    )
    _run(lambda: run_all(compiled, db, target, options, RunDisplay(db, typer.echo)))
    typer.echo(f"report and plots in {target / 'report'}")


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


def _use_command_class(group: typer.Typer) -> None:
    for info in group.registered_commands:
        if info.cls in (None, TyperCommand):
            info.cls = _Command
    for sub in group.registered_groups:
        if sub.typer_instance is not None:
            _use_command_class(sub.typer_instance)


_use_command_class(app)


def main() -> None:
    """Console entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)


if __name__ == "__main__":
    main()
