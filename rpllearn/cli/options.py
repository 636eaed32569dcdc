"""Options that several commands share, each declared once with its help."""

from __future__ import annotations

from collections.abc import Callable, Collection
from functools import wraps
from inspect import Parameter, Signature, signature
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING, Annotated, Any, TypeVar, cast, get_type_hints

import typer

from rpllearn.cli.common import _described, _help
from rpllearn.defaults import LANES, SHARD_SIZE, Executor, StorageLayout

if TYPE_CHECKING:
    from rpllearn.evaluate import EvalChoices
    from rpllearn.pipeline import RunOptions

F = TypeVar("F", bound=Callable[..., Any])

DbOpt = Annotated[Path, typer.Option("--db", help="Episode database (DuckDB file).")]
MAX_SEED = 2**63 - 1  # seeds are stored as BIGINT


def _seed(value: int | None) -> int | None:
    """A seed a BIGINT holds (checked here, so the help shows `x>=0`, not the 19 digits)."""
    if value is not None and value > MAX_SEED:
        raise typer.BadParameter(f"{value} is more than the largest seed, 2**63 - 1")
    return value


SeedOpt = Annotated[
    int,
    typer.Option(
        "--seed",
        min=0,
        callback=_seed,
        help="Seed of the collection run: the simulator's noise and the perturbed starts of "
        "restarts (a distribution's random values have their own seed in the spec). The "
        "same seed, --shard-size and --lanes give the same episodes (a shard draws its "
        "lanes' noise from one stream).",
    ),
]
LanesOpt = Annotated[
    int,
    typer.Option(
        "--lanes",
        min=1,
        help="Robots simulated at once (at most a shard's). Which noise each robot draws "
        "follows from how many run together: other --lanes (below the shard size) give "
        "other, equally likely episodes, as another --seed does.",
    ),
]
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
WorkersOpt = Annotated[
    int | None,
    _described(
        "--workers",
        min=1,
        help="Workers of the local Ray instance, with --executor ray (not with --address).",
        default="one a core",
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
        callback=_seed,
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


def _collection(
    seed: SeedOpt = 0,
    lanes: LanesOpt = LANES,
    shard_size: ShardSizeOpt = SHARD_SIZE,
    shard_steps: ShardStepsOpt = None,
    executor: ExecutorOpt = Executor.local,
    address: AddressOpt = None,
    workers: WorkersOpt = None,
    layout: LayoutOpt = None,
    data_dir: DataDirOpt = None,
) -> RunOptions:
    """The collection options (`--seed` to `--data-dir`), as the run options they make."""
    from rpllearn.pipeline import RunOptions

    return RunOptions(
        seed=seed,
        shard_size=shard_size,
        shard_steps=shard_steps,
        lanes=lanes,
        executor=executor,
        ray_address=address,
        ray_workers=workers,
        layout=layout,
        data_dir=data_dir,
    )


def _test_tasks(
    tasks: TasksOpt = None, task_seed: TaskSeedOpt = None, baseline: BaselineOpt = True
) -> EvalChoices:
    """The options of the test tasks (`--tasks`, `--task-seed`, `--baseline`) as choices."""
    from rpllearn.evaluate import EvalChoices

    return EvalChoices(n_tasks=tasks, seed=task_seed, baseline=baseline)


def _hints(fn: Callable[..., object], skip: Collection[str] = ()) -> dict[str, Any]:
    """The evaluated annotations of `fn`'s parameters but `skip` (typer reads objects)."""
    own = {k: v for k, v in fn.__annotations__.items() if k != "return" and k not in skip}
    return get_type_hints(SimpleNamespace(__annotations__=own), fn.__globals__, None, True)


def options_of(**groups: Callable[..., object]) -> Callable[[F], F]:
    """Gives a command the options of each group in place of its parameter of that name.

    typer sees (and `--help` lists) a group's parameters where its name stands, and the
    command receives what the group makes of them: options that several commands take are
    declared once, with their defaults, in the group's signature.
    """
    taken: dict[str, list[Parameter]] = {}
    for name, group in groups.items():
        hints = _hints(group)
        taken[name] = [
            p.replace(kind=Parameter.KEYWORD_ONLY, annotation=hints[p.name])
            for p in signature(group).parameters.values()
        ]

    def decorate(command: F) -> F:
        own = _hints(command, skip=groups)
        params = [
            q
            for p in signature(command).parameters.values()
            for q in (taken[p.name] if p.name in taken else [p.replace(annotation=own[p.name])])
        ]

        @wraps(command)
        def wrapper(**kwargs: Any) -> Any:
            for name, group in groups.items():
                kwargs[name] = group(**{p.name: kwargs.pop(p.name) for p in taken[name]})
            return command(**kwargs)

        wrapper.__signature__ = Signature(params)  # type: ignore[attr-defined]
        wrapper.__annotations__ = {p.name: p.annotation for p in params}
        return cast(F, wrapper)

    return decorate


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
