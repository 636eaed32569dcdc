"""`rpllearn run`: the whole pipeline, from specs to the evaluation report."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpllearn.compiler.pipeline import Compiled
from rpllearn.evaluate import EvalReport, evaluable_tasks, evaluate, problems_of
from rpllearn.fileio import write_atomic
from rpllearn.learn.problem import LearnedRoutine, learn_problem, select_training_set
from rpllearn.runtime.executor import CollectReport, collect

__all__ = ["RunResult", "plot_training_sets", "run_all"]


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
    *,
    n_tasks: int | None = None,
    seed: int = 0,
    on_collect: Callable[[CollectReport], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> RunResult:
    """Collect what the learning problems need, learn each, and evaluate every control task
    that declares an evaluation and uses a learned routine (with its declared test tasks;
    `n_tasks` overrides their number). `seed` is the collection's."""
    ir = compiled.ir
    result = RunResult()
    say = on_stage or (lambda _msg: None)
    needed = list(dict.fromkeys((p.experience_class, p.distribution) for p in ir.problems))
    for cls, dist in needed:
        say(f"collect {cls} / {dist}")
        result.collected.append(collect(compiled, db, cls, dist, seed=seed, progress=on_collect))
    models = out / "models"
    for p in ir.problems:
        say(f"learn {p.name}")
        result.learned.append(learn_problem(compiled, db, p.name, models))
    problems = [p.name for p in ir.problems]
    tasks = evaluable_tasks(ir, problems)
    for task in tasks:
        say(f"evaluate {task}")
        report_dir = out / "report" / task if len(tasks) > 1 else out / "report"
        report = evaluate(
            compiled, task, report_dir, problems=problems, n_tasks=n_tasks, models_dir=models
        )
        result.reports.append(report)
        used = [p for p in problems if p in problems_of(ir, ir.task(task))]
        result.files.extend(plot_training_sets(compiled, db, used, report_dir))
    return result
