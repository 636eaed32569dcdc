"""Options that several commands share, each declared once with its help."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import _help
from rpllearn.defaults import Executor, StorageLayout

if TYPE_CHECKING:
    pass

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
LayoutOpt = Annotated[
    StorageLayout | None,
    typer.Option(
        "--layout",
        help=_help(
            "Layout of a new database: single (episodes in the DuckDB file) or parquet "
            "(a Parquet file per shard and table, written by the process that collected it).",
            default="single; an existing database keeps its own",
        ),
        show_default=False,
    ),
]
DataDirOpt = Annotated[
    Path | None,
    typer.Option(
        "--data-dir",
        help=_help(
            "Parquet layout: the directory of the files; implies --layout parquet.",
            default="<db>.data",
        ),
        show_default=False,
    ),
]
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
