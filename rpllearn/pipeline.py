"""`rpllearn run`: the whole pipeline, from specs to the evaluation report.

`run_all` tells a `RunObserver` when each stage starts (it may show progress while the stage
works) and what it gave when it finished, one stage at a time; the command line shows that as
one progress bar at a time and one summary line per stage.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from rpllearn.compiler.codegen import write_package
from rpllearn.compiler.pipeline import Compiled, check_package, compile_project
from rpllearn.defaults import LANES, SHARD_SIZE, Executor, StorageLayout
from rpllearn.evaluate import EvalChoices, EvalReport, evaluable_tasks, evaluate, problems_of
from rpllearn.fileio import write_atomic
from rpllearn.learn.problem import LearnedRoutine, learn_problem, select_training_set
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import CollectReport, collect, shard_size_for_steps

__all__ = [
    "Compilation",
    "RunObserver",
    "RunOptions",
    "RunResult",
    "collect_stage",
    "compile_stage",
    "plot_training_sets",
    "run_all",
]

CollectProgress = Callable[[CollectReport], None]
LearnProgress = Callable[[int, float, float], None]  # cycle, train mse, validation mse
EvalProgress = Callable[[int, int, str], None]  # done, total, what is being done


@dataclass(frozen=True)
class Compilation:
    """A compiled project and whether its package was written (False: it was up to date)."""

    compiled: Compiled
    written: bool


def compile_stage(paths: Sequence[Path], out: Path | None = None) -> Compilation:
    """Compile the specs; write the package only when the one on disk is stale."""
    compiled = compile_project(paths, out)
    stale = bool(check_package(compiled))
    if stale:
        write_package(compiled.files, compiled.out)
    return Compilation(compiled, stale)


@dataclass(frozen=True)
class RunOptions:
    """The options of the stages `run_all` runs, as `collect`, `learn` and `evaluate` take them.

    `seed` is the collection's; `task_seed` and `n_tasks` those of the test tasks (None: as
    each evaluation declares). `problems` restricts what is learned and evaluated (None: all).
    """

    seed: int = 0
    shard_size: int = SHARD_SIZE
    shard_steps: int | None = None
    lanes: int = LANES
    executor: Executor = Executor.local
    ray_address: str | None = None
    ray_workers: int | None = None  # of the local Ray instance (None: one a core)
    layout: StorageLayout | None = None  # of a database created now (None: single)
    data_dir: Path | None = None  # Parquet layout: its files (None: <db>.data)
    problems: Sequence[str] | None = None
    models: Path | None = None  # None: <out>/models
    n_tasks: int | None = None
    task_seed: int | None = None
    baseline: bool = True


class RunObserver(Protocol):
    """What `run_all` reports: each stage's start (a context that lives while the stage works
    and yields its progress callback) and, after that context closed, its result."""

    def collecting(
        self, experience_class: str, distribution: str, total: int
    ) -> AbstractContextManager[CollectProgress]: ...

    def collected(self, report: CollectReport) -> None: ...

    def learning(self, problem: str, cycles: int) -> AbstractContextManager[LearnProgress]: ...

    def learned(self, routine: LearnedRoutine) -> None: ...

    def evaluating(self, task: str) -> AbstractContextManager[EvalProgress]: ...

    def evaluated(self, report: EvalReport, out: Path) -> None: ...


class _Quiet:
    """Reports nothing."""

    def collecting(
        self, experience_class: str, distribution: str, total: int
    ) -> AbstractContextManager[CollectProgress]:
        return nullcontext(lambda _report: None)

    def collected(self, report: CollectReport) -> None:
        pass

    def learning(self, problem: str, cycles: int) -> AbstractContextManager[LearnProgress]:
        return nullcontext(lambda _i, _train, _val: None)

    def learned(self, routine: LearnedRoutine) -> None:
        pass

    def evaluating(self, task: str) -> AbstractContextManager[EvalProgress]:
        return nullcontext(lambda _i, _n, _what: None)

    def evaluated(self, report: EvalReport, out: Path) -> None:
        pass


@dataclass
class RunResult:
    collected: list[CollectReport] = field(default_factory=list)
    learned: list[LearnedRoutine] = field(default_factory=list)
    reports: list[EvalReport] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def plot_training_sets(
    compiled: Compiled, db: Path, problems: Sequence[str], out: Path
) -> list[Path]:
    """Fig. 6: the selected abstract experiences of each problem (first two inputs)."""
    from rpllearn.evaluate.plots import distribution_figure, save_figure

    ir = compiled.ir
    files = []
    for name in problems:
        lp = ir.problem(name)
        ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
        x, y, _ = select_training_set(compiled, db, name)
        cols = np.column_stack([x, y])
        labels = [*ab.inputs, *ab.outputs]
        units = {e.name: e.unit for e in ab.elements}
        fig = distribution_figure(
            cols[:, 0],
            cols[:, 1],
            f"{labels[0]} [{units[labels[0]] or '1'}]",
            f"{labels[1]} [{units[labels[1]] or '1'}]",
            f"{name}: the experiences selected for learning\n"
            f"class {lp.experience_class}, abstraction {lp.abstraction}\n"
            f"distribution {lp.distribution}",
            label="one selected abstract experience",
        )
        files.append(save_figure(fig, out / f"distribution_{name}.png"))
    report = out / "report.md"
    if report.exists():
        links = "".join(
            f"![selected experiences of {n}](distribution_{n}.png)\n\n" for n in problems
        )
        write_atomic(report, report.read_text(encoding="utf-8") + "\n" + links)
    return files


def run_all(
    compiled: Compiled,
    db: Path,
    out: Path,
    options: RunOptions | None = None,
    observer: RunObserver | None = None,
) -> RunResult:
    """Collect what the learning problems need, learn each, and evaluate every control task
    that declares an evaluation and uses a learned routine, into `out/report` (a directory
    per task when there are several) with the learned routines in `out/models`."""
    ir = compiled.ir
    opts = options or RunOptions()
    see: RunObserver = observer or _Quiet()
    result = RunResult()
    chosen = [ir.problem(name) for name in opts.problems] if opts.problems else ir.problems
    needed = list(dict.fromkeys((p.experience_class, p.distribution) for p in chosen))
    for cls, dist in needed:
        result.collected.append(collect_stage(compiled, db, cls, dist, opts, see))
    models = opts.models or out / "models"
    for p in chosen:
        cycles = ir.element(p.learning_element).cycles
        with see.learning(p.name, cycles) as on_cycle:
            routine = learn_problem(compiled, db, p.name, models, progress=on_cycle)
        see.learned(routine)
        result.learned.append(routine)
    problems = [p.name for p in chosen]
    tasks = evaluable_tasks(ir, problems)
    choices = EvalChoices(problems, opts.n_tasks, opts.task_seed, models, opts.baseline)
    for task in tasks:
        report_dir = out / "report" / task if len(tasks) > 1 else out / "report"
        with see.evaluating(task) as on_eval:
            report = evaluate(compiled, task, report_dir, choices, progress=on_eval)
            used = [p for p in problems if p in problems_of(ir, ir.task(task))]
            result.files.extend(plot_training_sets(compiled, db, used, report_dir))
        see.evaluated(report, report_dir)
        result.reports.append(report)
    return result


def collect_stage(
    compiled: Compiled, db: Path, cls: str, dist: str, opts: RunOptions, see: RunObserver
) -> CollectReport:
    """Collect the distribution `dist` of the experience class `cls`, resumably, with the
    collection options of `opts` (`see` is told when it starts and what it stored)."""
    size = opts.shard_size
    if opts.shard_steps is not None:
        size = shard_size_for_steps(compiled, cls, opts.shard_steps)
    total = compiled.ir.distribution(dist).size
    with see.collecting(cls, dist, total) as on_shard:
        report = collect(
            compiled,
            db,
            cls,
            dist,
            seed=opts.seed,
            shard_size=size,
            options=CollectOptions(lanes=opts.lanes),
            executor=opts.executor,
            ray_address=opts.ray_address,
            ray_workers=opts.ray_workers,
            progress=on_shard,
            layout=opts.layout,
            data_dir=opts.data_dir,
        )
    see.collected(report)
    return report
