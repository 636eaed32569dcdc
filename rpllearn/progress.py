"""Rich progress bars for long work (collection, training, evaluation)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

if TYPE_CHECKING:
    from rpllearn.runtime.executor import CollectReport

__all__ = ["collect_progress", "task_progress"]


@contextmanager
def collect_progress(total: int) -> Iterator[Callable[[CollectReport], None]]:
    """A bar of stored episodes with failures, restarts and robot-steps/s."""
    with Progress(
        TextColumn("[bold]collect"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[detail]}"),
        TimeElapsedColumn(),
        transient=True,  # the summary line replaces the bar (and an error stands alone)
    ) as bar:
        task = bar.add_task("collect", total=total, detail="")

        def update(report: CollectReport) -> None:
            failed = report.status.get("failed", 0) + report.status.get("aborted", 0)
            bar.update(
                task,
                total=report.total,
                completed=report.stored + report.skipped,
                detail=(
                    f"failed {failed}  restarted {report.restarted}  "
                    f"{report.steps_per_second:,.0f} robot-steps/s"
                ),
            )

        yield update


@contextmanager
def task_progress(label: str, total: int) -> Iterator[Callable[..., None]]:
    """A generic bar: call with (completed, detail), and `total=` once it is known."""
    with Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[detail]}"),
        TimeElapsedColumn(),
        transient=True,
    ) as bar:
        task = bar.add_task(label, total=total, detail="")

        def update(done: int, detail: str = "", total: int | None = None) -> None:
            bar.update(task, completed=done, detail=detail, total=total)

        yield update
