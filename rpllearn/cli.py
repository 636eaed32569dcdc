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
from typing import TYPE_CHECKING, Annotated, TypeVar

import typer

from rpllearn import __version__
from rpllearn.defaults import DEFAULT_DB, LANES, SHARD_SIZE, Executor, ExportFormat, StorageLayout
from rpllearn.errors import RpllearnError, SpecError

if TYPE_CHECKING:
    from rpllearn.compiler.pipeline import Compiled
    from rpllearn.db.store import EpisodeStore
    from rpllearn.evaluate import EvalReport
    from rpllearn.learn.problem import LearnedRoutine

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


@app.command()
def docs(
    out: Annotated[Path, typer.Option("--out", help="Directory to write to.")] = Path("docs"),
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
    if not check_package(compiled):  # nothing to write (the directory may be read-only)
        typer.echo(f"{compiled.out} is up to date")
        return
    _run(lambda: write_package(compiled.files, compiled.out))
    typer.echo(f"wrote {len(compiled.files)} files to {compiled.out}")


DbOpt = Annotated[Path, typer.Option("--db", help="Episode database (DuckDB file).")]
MAX_SEED = 2**63 - 1  # seeds are stored as BIGINT
SeedOpt = Annotated[
    int,
    typer.Option("--seed", min=0, max=MAX_SEED, help="Run seed: same seed, same episodes."),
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


@app.command()
def collect(
    paths: SpecsArg,
    experience_class: Annotated[
        str, typer.Option("--experience-class", "-e", help="The experience class to collect.")
    ],
    distribution: Annotated[
        str | None,
        typer.Option("--distribution", "-d", help="[default: the class's default distribution]"),
    ] = None,
    db: DbOpt = DEFAULT_DB,
    seed: SeedOpt = 0,
    passive: Annotated[
        Path | None,
        typer.Option(
            "--passive",
            help="Passive mode: run the critic over a recorded log (.jsonl or the paper's format).",
        ),
    ] = None,
    param: Annotated[
        list[str],
        typer.Option("--param", help="Passive mode: value of a detect parameter, NAME=VALUE."),
    ] = [],  # noqa: B006 - typer reads the default
    executor: Annotated[
        Executor, typer.Option("--executor", help="local, or ray (needs rpllearn[ray]).")
    ] = Executor.local,
    address: Annotated[
        str | None, typer.Option("--address", help="Ray cluster address [default: start one].")
    ] = None,
    shard_size: Annotated[
        int,
        typer.Option(
            "--shard-size",
            min=1,
            help="Parameterizations per shard: the unit of storage and of resuming.",
        ),
    ] = SHARD_SIZE,
    shard_steps: Annotated[
        int | None,
        typer.Option("--shard-steps", help="Ray: about this many robot-steps per shard."),
    ] = None,
    lanes: Annotated[int, typer.Option("--lanes", min=1, help="Robots simulated at once.")] = LANES,
    layout: Annotated[
        StorageLayout | None,
        typer.Option(
            "--layout",
            help="Layout of a new database: single (episodes in the DuckDB file) or parquet "
            "(a Parquet file per shard and table, written by the process that collected it) "
            "[default: single; an existing database keeps its own].",
        ),
    ] = None,
    data_dir: Annotated[
        Path | None,
        typer.Option(
            "--data-dir",
            help="Parquet layout: the directory of the files [default: <db>.data]; implies "
            "--layout parquet.",
        ),
    ] = None,
) -> None:
    """Collect experiences into the episode database (active or passive), resumably.

    Example: rpllearn collect specs/agilo -e nav_experience -d medium_curves
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.progress import collect_progress
    from rpllearn.runtime.collect import CollectOptions
    from rpllearn.runtime.executor import collect as run_collect
    from rpllearn.runtime.executor import collect_passive, shard_size_for_steps

    compiled = _run(lambda: ensure_compiled(paths))
    overrides = _parse_params(param)  # a usage error, reported by typer (exit 2)
    if passive is not None:
        from rpllearn.runtime.executor import CollectReport

        log = passive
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
            remark = found.detection.remark()
            if remark is not None:
                typer.echo(f"note: {remark}")
        report: CollectReport = found
    else:
        dist = distribution or _run(
            lambda: compiled.ir.experience_class(experience_class).distribution
        )
        size = shard_size
        if shard_steps is not None:
            size = _run(lambda: shard_size_for_steps(compiled, experience_class, shard_steps))
        total = _run(lambda: compiled.ir.distribution(dist).size)
        with collect_progress(total) as progress:
            report = _run(
                lambda: run_collect(
                    compiled,
                    db,
                    experience_class,
                    dist,
                    seed=seed,
                    shard_size=size,
                    options=CollectOptions(lanes=lanes),
                    executor=executor,
                    ray_address=address,
                    progress=progress,
                    layout=layout,
                    data_dir=data_dir,
                )
            )
    status = ", ".join(f"{n} {k}" for k, n in sorted(report.status.items())) or "nothing new"
    typer.echo(
        f"{report.run_key}: stored {report.stored} episodes ({status}; {report.restarted} "
        f"restarted), {report.skipped} already stored; {report.robot_steps} robot-steps in "
        f"{report.seconds:.2f} s ({report.steps_per_second:,.0f}/s) -> {db}"
    )


experiences_app = typer.Typer(help="Inspect, delete and export stored experiences.")
app.add_typer(experiences_app, name="experiences")


def _store(paths: list[Path], db: Path, read_only: bool = True) -> tuple[Compiled, EpisodeStore]:
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.db.store import EpisodeStore

    compiled = _run(lambda: ensure_compiled(paths))
    return compiled, _run(lambda: EpisodeStore(db, compiled.ir, read_only=read_only))


@experiences_app.command("list")
def experiences_list(paths: SpecsArg, db: DbOpt = DEFAULT_DB) -> None:
    """List collection runs with their episode counts by status."""
    from rich.console import Console
    from rich.table import Table

    from rpllearn.db.export import list_runs

    _, store = _store(paths, db)
    table = Table(
        "run", "class", "mode", "episodes", "succeeded", "aborted", "failed", "informative"
    )
    table.columns[0].overflow = "fold"  # run keys are long; never cut them
    for row in _run(lambda: list_runs(store)):
        table.add_row(*(str(x) for x in row))
    Console().print(table)


@experiences_app.command("show")
def experiences_show(
    paths: SpecsArg,
    episode: Annotated[int, typer.Option("--episode", help="Episode id.")],
    db: DbOpt = DEFAULT_DB,
    steps: Annotated[int, typer.Option("--steps", help="Raw steps to print.")] = 10,
) -> None:
    """Show one episode: parameters, status and its first raw steps."""
    from rpllearn.db.export import show_episode

    _, store = _store(paths, db)
    row, raw = _run(lambda: show_episode(store, episode))
    for k, v in row.items():
        typer.echo(f"{k}: {v}")
    cols = list(raw)
    typer.echo("  ".join(cols))
    for i in range(min(steps, len(raw["step"]))):
        typer.echo(
            "  ".join(
                f"{raw[c][i]:.6g}" if isinstance(raw[c][i], float) else str(raw[c][i]) for c in cols
            )
        )


@experiences_app.command("delete")
def experiences_delete(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    run: Annotated[str | None, typer.Option("--run", help="Run key.")] = None,
    status: Annotated[
        str | None, typer.Option("--status", help="succeeded, aborted or failed.")
    ] = None,
    experience_class: Annotated[str | None, typer.Option("--experience-class", "-e")] = None,
) -> None:
    """Delete episodes (with their raw and abstract rows) by run, status or class."""
    from rpllearn.db.export import delete_episodes

    _, store = _store(paths, db, read_only=False)
    deleted = _run(
        lambda: delete_episodes(store, run=run, status=status, experience_class=experience_class)
    )
    typer.echo(f"deleted {deleted.episodes} episodes")
    for key in deleted.runs:
        typer.echo(f"deleted run {key} (no episodes left)")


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
    run: Annotated[str | None, typer.Option("--run", help="Run key.")] = None,
    status: Annotated[str | None, typer.Option("--status")] = None,
    experience_class: Annotated[str | None, typer.Option("--experience-class", "-e")] = None,
) -> None:
    """Export episodes to Parquet, JSON Lines or the paper's log format."""
    from rpllearn.db.export import export

    compiled, store = _store(paths, db)
    files = _run(
        lambda: export(
            compiled, store, out, fmt, run=run, status=status, experience_class=experience_class
        )
    )
    for f in files:
        typer.echo(f"wrote {f}")


ModelsOpt = Annotated[
    Path | None,
    typer.Option(
        "--models", help="Directory of learned routines [default: runs/<project>/models]."
    ),
]


@app.command()
def learn(
    paths: SpecsArg,
    problem: Annotated[
        list[str] | None,
        typer.Option("--problem", "-p", help="Learning problem (repeatable) [default: all]."),
    ] = None,
    db: DbOpt = DEFAULT_DB,
    models: ModelsOpt = None,
) -> None:
    """Learn routines: select experiences, train the learning element (Rprop), export.

    Writes <problem>.npz (weights + metadata) and routine_<problem>.py (numpy only).
    Example: rpllearn learn specs/agilo --problem variant_2
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.learn.problem import learn_problem
    from rpllearn.progress import task_progress

    if models is not None and not models.parent.is_dir():
        # The directory itself is made; a missing parent is more likely a typo than a wish.
        raise typer.BadParameter(
            f"{models.parent} does not exist: create it, or give another directory",
            param_hint="--models",
        )
    compiled = _run(lambda: ensure_compiled(paths))
    names = problem or [p.name for p in compiled.ir.problems]
    for name in names:

        def one(name: str = name) -> LearnedRoutine:
            lp = compiled.ir.problem(name)
            cycles = compiled.ir.element(lp.learning_element).cycles
            with task_progress(f"learn {name}", cycles) as bar:
                return learn_problem(
                    compiled,
                    db,
                    name,
                    models,
                    progress=lambda i, tr, va: bar(i, f"train mse {tr:.4f}  val mse {va:.4f}"),
                )

        routine = _run(one)
        meta = routine.metadata
        typer.echo(
            f"{name}: {meta['n_selected']} experiences, train mse {meta['train_mse']:.4f} -> "
            f"{routine.artifact}, {routine.module_path}"
        )


@app.command("evaluate")
def evaluate_(
    paths: SpecsArg,
    task: Annotated[
        list[str] | None,
        typer.Option(
            "--task",
            "-t",
            help="Control task to evaluate (repeatable; default: every task that declares an "
            "evaluation and uses --problems if given).",
        ),
    ] = None,
    problems: Annotated[
        str | None,
        typer.Option(
            "--problems",
            help="Comma-separated learning problems whose routines to compare (default: all).",
        ),
    ] = None,
    tasks: Annotated[
        int | None,
        typer.Option(
            "--tasks", min=1, max=100_000, help="Test tasks (default: as the evaluation declares)."
        ),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option(
            "--seed", min=0, max=MAX_SEED, help="Seed of the test tasks (default: as declared)."
        ),
    ] = None,
    models: ModelsOpt = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            callback=_output_dir,
            help="Report directory [default: runs/<project>/report].",
        ),
    ] = None,
    baseline: Annotated[
        bool,
        typer.Option("--baseline/--no-baseline", help="Include the programmed-only routines."),
    ] = True,
    db: Annotated[
        Path,
        typer.Option("--db", help="Episode database, for the plots of the selected experiences."),
    ] = DEFAULT_DB,
) -> None:
    """Compare the routines of control tasks on the test tasks their specs declare.

    Every routine (learned variants and programmed baselines) meets the same test tasks and
    the same simulator noise. Writes report.md, report.json, PNG plots and the first courses
    as logs (and, when the episode database is there, the selected experiences of each
    problem). Example: rpllearn evaluate specs/agilo --problems variant_2,variant_3 --seed 1
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.evaluate import evaluable_tasks, evaluate, problems_of
    from rpllearn.progress import task_progress

    compiled = _run(lambda: ensure_compiled(paths))
    ir = compiled.ir
    names = [p.strip() for p in problems.split(",") if p.strip()] if problems else None
    _run(lambda: [ir.problem(name) for name in names or []])  # an unknown name is an error
    chosen = task or _run(lambda: evaluable_tasks(ir, names))
    if not chosen:
        typer.echo(
            "error: no control task declares an evaluation"
            + (f" that uses {', '.join(names)}" if names else "")
            + "; add 'evaluation:' to a ControlTask",
            err=True,
        )
        raise typer.Exit(ExitCode.ERROR)
    base = out or Path("runs") / ir.name / "report"
    for task_name in chosen:
        target = base / task_name if len(chosen) > 1 else base

        def one(task_name: str = task_name, target: Path = target) -> EvalReport:
            with task_progress(f"evaluate {task_name}", 1) as bar:
                report = evaluate(
                    compiled,
                    task_name,
                    target,
                    problems=names,
                    n_tasks=tasks,
                    seed=seed,
                    models_dir=models,
                    baseline=baseline,
                    progress=lambda i, n, what: bar(i, what, total=n),
                )
            if db.exists():
                from rpllearn.pipeline import plot_training_sets

                uses = problems_of(ir, ir.task(task_name))
                used = [p for p in names or [q.name for q in ir.problems] if p in uses]
                plot_training_sets(compiled, db, used, target)
            return report

        _print_report(_run(one))
        typer.echo(f"report: {target / 'report.md'}")


def _print_report(report: EvalReport) -> None:
    typer.echo(f"\n{report.task} ({report.n_tasks} test tasks, seed {report.seed}):")
    typer.echo(report.table())
    typer.echo("paired on the same tasks (a - b, mean [95% interval]):")
    typer.echo(report.paired_table("all"))


@app.command("run")
def run_(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Output directory [default: runs/<project>].")
    ] = None,
    tasks: Annotated[
        int | None,
        typer.Option(
            "--tasks", min=1, max=100_000, help="Test tasks (default: as each evaluation declares)."
        ),
    ] = None,
    seed: SeedOpt = 0,
) -> None:
    """The whole pipeline: validate, compile, collect, learn every problem, evaluate, report.

    Evaluates every control task that declares an evaluation and uses a learned routine.
    Example: rpllearn run specs/agilo
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.pipeline import run_all
    from rpllearn.progress import collect_progress

    compiled = _run(lambda: ensure_compiled(paths))
    typer.echo(
        f"compiled {compiled.ir.name}: {compiled.spec.n_documents} documents -> {compiled.out}"
    )
    target = out or Path("runs") / compiled.ir.name
    with collect_progress(0) as on_collect:
        result = _run(
            lambda: run_all(
                compiled,
                db,
                target,
                n_tasks=tasks,
                seed=seed,
                on_collect=on_collect,
                on_stage=lambda msg: typer.echo(f"== {msg}"),
            )
        )
    for c in result.collected:
        typer.echo(f"collected {c.run_key}: {c.stored} new, {c.skipped} already stored")
    for r in result.learned:
        typer.echo(
            f"learned {r.problem}: {r.metadata['n_selected']} experiences -> {r.module_path}"
        )
    for report in result.reports:
        _print_report(report)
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
        str,
        typer.Option(
            "--commands",
            help="issued: a step's command was given after its percept (the paper's order); "
            "in-force: it was in force while the percept was taken (rpllearn collect).",
        ),
    ] = "issued",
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

    timing = COMMAND_TIMINGS.get(commands)
    if timing is None:
        raise typer.BadParameter("expected issued or in-force", param_hint="--commands")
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


def main() -> None:
    """Console entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)


if __name__ == "__main__":
    main()
