"""What every command shares: exit codes, the command classes (capital usage names,
`--debug` anywhere), the root options, error reporting and output directories that are
removed again when a command fails."""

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
from rpllearn.errors import RpllearnError, SpecError

if TYPE_CHECKING:
    pass


class ExitCode(enum.IntEnum):
    """Process exit codes of every command."""

    OK = 0
    DIFF = 1  # `--check` found stale output
    ERROR = 2  # the input is wrong: a spec error, a missing database, ...
    INTERNAL = 3  # a bug in rpllearn


#: The commands in the order `--help` lists them: the pipeline's, then the tools around it.
COMMAND_ORDER = (
    "validate",
    "schema",
    "docs",
    "explain",
    "compile",
    "collect",
    "learn",
    "evaluate",
    "run",
    "fit-robot",
    "experiences",
)


class _FlagsTakeNoValue:
    """Help that shows a flag without a value type (`--yes`, not `--yes <bool>`: a flag takes
    no value), and a bad value's message without the validator's `Value error, ` prefix."""

    def get_params(self, ctx: Any) -> list[Any]:
        params: list[Any] = super().get_params(ctx)  # type: ignore[misc]
        for p in params:
            if getattr(p, "is_flag", False) and p.metavar is None:
                p.metavar = ""
        return params

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        try:
            parsed: list[str] = super().parse_args(ctx, args)  # type: ignore[misc]
        except typer.BadParameter as exc:
            exc.message = exc.message.removeprefix("Value error, ")
            raise
        return parsed


class SubGroup(_FlagsTakeNoValue, TyperGroup):
    """A group of subcommands (`rpllearn experiences ...`)."""


class _Group(_FlagsTakeNoValue, TyperGroup):
    """The command group: `--debug` is accepted anywhere before `--`, as after the command
    (`rpllearn run specs/agilo --debug`); it is handed to the root option. Its commands are
    listed in :data:`COMMAND_ORDER`, whichever module registered them first."""

    def list_commands(self, ctx: Any) -> list[str]:
        names = super().list_commands(ctx)
        rank = {name: k for k, name in enumerate(COMMAND_ORDER)}
        return sorted(names, key=lambda name: rank.get(name, len(rank)))

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        end = args.index("--") if "--" in args else len(args)
        if "--debug" in args[:end]:
            args = ["--debug", *(a for a in args[:end] if a != "--debug"), *args[end:]]
        return super().parse_args(ctx, args)


class _Command(_FlagsTakeNoValue, TyperCommand):
    """A command whose usage line names its arguments in capitals, `SPECS...` (required) and
    `[NAME]` (optional), not `{specs}...`, and whose help shows no value type for a flag."""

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


def _described(*names: str, help: str, default: str, **kwargs: Any) -> Any:
    """An option whose default depends on the project, the specs or other options: its help
    ends in `[default: ...]` with `default` in words, in place of the value typer shows."""
    return typer.Option(*names, help=_help(help, default=default), show_default=False, **kwargs)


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
        from rpllearn.spec.check import InvalidProject

        _discard_output()
        n = exc.n_documents if isinstance(exc, InvalidProject) else 0
        typer.echo(render(exc.diagnostics, "text", n), err=True)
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
