"""Evaluation of control tasks as their specs declare (paper sec. 4, figs. 6 to 8).

:mod:`~rpllearn.evaluate.run` draws a task's declared test tasks and runs every variant of
its routines on them (:mod:`~rpllearn.evaluate.episodes`), scoring the declared metrics;
:mod:`~rpllearn.evaluate.stats` holds the statistics (Wilson intervals, paired differences);
:mod:`~rpllearn.evaluate.report` writes the report, :mod:`~rpllearn.evaluate.plots` the
figures (matplotlib is imported only when a plot is made).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from rpllearn.compiler.pipeline import Compiled
from rpllearn.evaluate.report import EvalReport, write_report
from rpllearn.evaluate.run import (
    AS_DECLARED,
    EvalChoices,
    draw_test_tasks,
    evaluable_tasks,
    problems_of,
    run_evaluation,
)

__all__ = [
    "AS_DECLARED",
    "EvalChoices",
    "EvalReport",
    "draw_test_tasks",
    "evaluable_tasks",
    "evaluate",
    "problems_of",
]


def evaluate(
    compiled: Compiled,
    task: str,
    out_dir: Path,
    choices: EvalChoices = AS_DECLARED,
    *,
    log_tasks: int = 10,
    progress: Callable[[int, int, str], None] | None = None,
) -> EvalReport:
    """Evaluate the routines of control task `task` as `choices` say (by default as declared);
    write the report, plots and logs into `out_dir`."""
    result = run_evaluation(compiled, task, choices, record=max(log_tasks, 6), progress=progress)
    return write_report(compiled, result, out_dir, log_tasks=log_tasks)
