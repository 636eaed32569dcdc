"""What long work shows: one transient progress bar at a time (collection, training,
evaluation), then one summary line per stage once its bar is gone."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

if TYPE_CHECKING:
    from rpllearn.evaluate import EvalReport
    from rpllearn.learn.problem import LearnedRoutine
    from rpllearn.runtime.executor import CollectReport

__all__ = [
    "RunDisplay",
    "collect_progress",
    "collect_summary",
    "compile_summary",
    "evaluate_progress",
    "learn_progress",
    "learn_summary",
    "mse_text",
    "report_lines",
    "task_progress",
]


def _bar() -> Progress:
    # Transient: the summary line replaces the bar (and an error stands alone). No bar at
    # all where no one watches (a pipe, a file), not even the blank line it would leave.
    console = Console()
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[detail]}"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not console.is_interactive,
    )


@contextmanager
def collect_progress(label: str, total: int) -> Iterator[Callable[[CollectReport], None]]:
    """A bar of stored episodes (of `total`) with failures, restarts and robot-steps/s; a
    resumed collection starts at what was stored before."""
    with _bar() as bar:
        task = bar.add_task(label, total=total, detail="")

        def update(report: CollectReport) -> None:
            failed = report.status.get("failed", 0) + report.status.get("aborted", 0)
            resumed = f"resumed at {report.skipped}  " if report.skipped else ""
            bar.update(
                task,
                total=report.total,
                completed=report.stored + report.skipped,
                detail=(
                    f"{resumed}failed {failed}  restarted {report.restarted}  "
                    f"{report.steps_per_second:,.0f} robot-steps/s"
                ),
            )

        yield update


@contextmanager
def task_progress(label: str, total: int) -> Iterator[Callable[..., None]]:
    """A generic bar: call with (completed, detail), and `total=` once it is known."""
    with _bar() as bar:
        task = bar.add_task(label, total=total, detail="")

        def update(done: int, detail: str = "", total: int | None = None) -> None:
            bar.update(task, completed=done, detail=detail, total=total)

        yield update


def compile_summary(name: str, n_documents: int, out: Path, written: bool) -> str:
    """`compiled <project>` only when the package was written; else that it was up to date."""
    if written:
        return f"compiled {name}: {n_documents} documents -> {out}"
    return f"compile {name}: {out} is up to date ({n_documents} documents)"


def collect_summary(report: CollectReport, db: Path) -> str:
    """One line: what a collection stored, or that it was already complete, or resumed."""
    if report.stored == 0 and report.skipped and report.skipped >= report.total:
        return (
            f"{report.run_key}: already complete, {report.skipped} episodes stored before; "
            f"nothing to collect -> {db}"
        )
    status = ", ".join(f"{n} {k}" for k, n in sorted(report.status.items())) or "nothing new"
    resumed = (
        f"resumed with {report.skipped} of {report.total} stored before, "
        if report.skipped and report.stored
        else ""
    )
    return (
        f"{report.run_key}: {resumed}stored {report.stored} episodes ({status}; "
        f"{report.restarted} restarted), {report.skipped} already stored; {report.robot_steps} "
        f"robot-steps in {report.seconds:.2f} s ({report.steps_per_second:,.0f}/s) -> {db}"
    )


def mse_text(train: float, val: float | None) -> str:
    """A model's training and validation errors, and what their scale is: the trainer's
    outputs are z-normalised, so 1.0 is what predicting their mean scores."""
    held_out = f", validation mse {val:.4f}" if val is not None else ""
    worst = train if val is None else max(train, val)
    hint = "; no better than their mean: check the selection and the inputs" * (worst >= 1.0)
    return f"train mse {train:.4f}{held_out} (of outputs scaled to variance 1{hint})"


def learn_summary(routine: LearnedRoutine) -> str:
    """What a learned model is and where it was written (with system SNNS, the network
    file and its normalisation too)."""
    meta = routine.metadata
    val = meta.get("val_mse")
    rmse = meta.get("val_rmse")
    units = meta.get("units", {})
    per_output = (
        "; validation rmse "
        + ", ".join(
            f"{name} {rmse[name]:.4g} {units.get(name) or ''}".rstrip()
            for name in meta.get("outputs", rmse)
            if name in rmse
        )
        if isinstance(rmse, dict) and rmse
        else ""
    )
    line = (
        f"learned {routine.problem}: {meta['n_selected']} experiences, "
        f"{mse_text(meta['train_mse'], val if isinstance(val, float) else None)}{per_output} "
        f"-> {routine.artifact}, {routine.module_path} (system {routine.system})"
    )
    if routine.snns_files is not None:
        net, norm = routine.snns_files
        line += f"; SNNS network file {net}, its input/output normalisation in {norm}"
    return line


def report_lines(report: EvalReport, out: Path) -> list[str]:
    """The evaluation's tables, under a line naming its task, and where the report is."""
    return [
        f"evaluated {report.task} ({report.n_tasks} test tasks, seed {report.seed}):",
        report.table(),
        "paired on the same tasks (a - b, mean [95% interval]):",
        report.paired_table("all"),
        f"report: {out / 'report.md'}",
    ]


class RunDisplay:
    """Shows `rpllearn run` (a `RunObserver`): a bar while a stage works, then its summary."""

    def __init__(self, db: Path, echo: Callable[[str], None]) -> None:
        self.db = db
        self.echo = echo

    def collecting(
        self, experience_class: str, distribution: str, total: int
    ) -> AbstractContextManager[Callable[[CollectReport], None]]:
        return collect_progress(f"collect {experience_class} / {distribution}", total)

    def collected(self, report: CollectReport) -> None:
        self.echo(collect_summary(report, self.db))

    def learning(
        self, problem: str, cycles: int
    ) -> AbstractContextManager[Callable[[int, float, float], None]]:
        return learn_progress(problem, cycles)

    def learned(self, routine: LearnedRoutine) -> None:
        self.echo(learn_summary(routine))

    def evaluating(self, task: str) -> AbstractContextManager[Callable[[int, int, str], None]]:
        return evaluate_progress(task)

    def evaluated(self, report: EvalReport, out: Path) -> None:
        for line in report_lines(report, out):
            self.echo(line)


@contextmanager
def learn_progress(problem: str, cycles: int) -> Iterator[Callable[[int, float, float], None]]:
    """A bar of training cycles with the train and validation errors."""
    with task_progress(f"learn {problem}", cycles) as bar:
        yield lambda i, train, val: bar(i, f"train mse {train:.4f}  val mse {val:.4f}")


@contextmanager
def evaluate_progress(task: str) -> Iterator[Callable[[int, int, str], None]]:
    """A bar of an evaluation's steps (routines run, then the report written)."""
    with task_progress(f"evaluate {task}", 1) as bar:
        yield lambda done, total, what: bar(done, what, total=total)
