"""Options that several commands share, each declared once with its help."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import _described, _help
from rpllearn.defaults import Executor, StorageLayout

if TYPE_CHECKING:
    from rpllearn.pipeline import RunOptions

DbOpt = Annotated[Path, typer.Option("--db", help="Episode database (DuckDB file).")]
MAX_SEED = 2**63 - 1  # seeds are stored as BIGINT
SeedOpt = Annotated[
    int,
    typer.Option(
        "--seed",
        min=0,
        max=MAX_SEED,
        help="Seed of the collection run: the simulator's noise and the perturbed starts of "
        "restarts (a distribution's random values have their own seed in the spec). Same "
        "seed, same episodes.",
    ),
]
LanesOpt = Annotated[int, typer.Option("--lanes", min=1, help="Robots simulated at once.")]
LayoutOpt = Annotated[
    StorageLayout | None,
    _described(
        "--layout",
        help="Layout of a new database: single (episodes in the DuckDB file) or parquet "
        "(a Parquet file per shard and table, written by the process that collected it).",
        default="single; an existing database keeps its own",
    ),
]
DataDirOpt = Annotated[
    Path | None,
    _described(
        "--data-dir",
        help="Parquet layout: the directory of the files; implies --layout parquet.",
        default="<db>.data",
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
    _described(
        "--shard-steps",
        min=1,
        help="Instead of --shard-size: shards of about this many robot-steps (for Ray).",
        default="--shard-size",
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
    _described(
        "--address",
        help="Ray cluster address, with --executor ray.",
        default="start a local cluster",
    ),
]
ModelsOpt = Annotated[
    Path | None,
    _described("--models", help="Directory of learned routines.", default="runs/<project>/models"),
]
ProblemOpt = Annotated[
    list[str] | None,
    _described(
        "--problem",
        "-p",
        help="Learning problem (repeatable, or comma-separated).",
        default="every problem",
    ),
]
TasksOpt = Annotated[
    int | None,
    _described(
        "--tasks",
        min=1,
        max=100_000,
        help="Number of test tasks.",
        default="as each evaluation declares",
    ),
]
TaskSeedOpt = Annotated[
    int | None,
    _described(
        "--task-seed",
        min=0,
        max=MAX_SEED,
        help="Seed of the test tasks.",
        default="as each evaluation declares",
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


def _run_options(
    seed: int,
    shard_size: int,
    shard_steps: int | None,
    lanes: int,
    executor: Executor,
    address: str | None,
    layout: StorageLayout | None,
    data_dir: Path | None,
) -> RunOptions:
    """The run options of the collection options a command took (`--seed` to `--data-dir`)."""
    from rpllearn.pipeline import RunOptions

    return RunOptions(
        seed=seed,
        shard_size=shard_size,
        shard_steps=shard_steps,
        lanes=lanes,
        executor=executor,
        ray_address=address,
        layout=layout,
        data_dir=data_dir,
    )


def _problem_names(values: list[str] | None) -> list[str] | None:
    """The learning problems of repeated and comma-separated `--problem` values (None: all)."""
    names = [n.strip() for v in values or [] for n in v.split(",") if n.strip()]
    return list(dict.fromkeys(names)) or None


DistributionOpt = Annotated[
    str | None,
    _described(
        "--distribution",
        "-d",
        help="The distribution of parameterizations to collect (active mode).",
        default="the class's distribution",
    ),
]
PassiveOpt = Annotated[
    Path | None,
    _described(
        "--passive",
        help="Passive mode: run the critic over this recorded log (.jsonl or the paper's "
        "format) instead of the simulator.",
        default="active mode",
    ),
]
ParamOpt = Annotated[
    list[str],
    _described(
        "--param",
        help="Passive mode: value of a detect parameter, NAME=VALUE (repeatable).",
        default="the values the log records, else the spec's",
    ),
]
