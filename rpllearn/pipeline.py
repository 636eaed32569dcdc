"""`rpllearn run`: the whole pipeline, from specs to the evaluation report."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rpllearn.compiler.pipeline import Compiled
from rpllearn.learn.problem import LearnedRoutine, learn_problem, select_training_set
from rpllearn.nav.evaluate import EvalReport, evaluate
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
    from rpllearn.nav.plots import plot_distribution

    ir = compiled.ir
    files = []
    for name in problems:
        lp = ir.problem(name)
        ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
        x, y, _ = select_training_set(compiled, db, name)
        cols = np.column_stack([x, y])
        labels = [*ab.inputs, *ab.outputs]
        units = {e.name: e.unit for e in ab.elements}
        files.append(
            plot_distribution(
                cols[:, 0],
                cols[:, 1],
                out / f"distribution_{name}.png",
                f"{labels[0]} [{units[labels[0]] or '1'}]",
                f"{labels[1]} [{units[labels[1]] or '1'}]",
                f"{name}: {len(x)} selected experiences\n{lp.abstraction}, {lp.distribution}",
            )
        )
    report = out / "report.md"
    if report.exists():
        links = "".join(
            f"![selected experiences of {n}](distribution_{n}.png)\n\n" for n in problems
        )
        report.write_text(report.read_text(encoding="utf-8") + "\n" + links, encoding="utf-8")
    return files


def run_all(
    compiled: Compiled,
    db: Path,
    out: Path,
    *,
    n_tasks: int = 100,
    seed: int = 0,
    spec_paths: Sequence[Path] = (),
    on_collect: Callable[[CollectReport], None] | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> RunResult:
    """Collect what the learning problems need, learn each, evaluate them by control task."""
    ir = compiled.ir
    result = RunResult()
    say = on_stage or (lambda _msg: None)
    needed = list(dict.fromkeys((p.experience_class, p.distribution) for p in ir.problems))
    for cls, dist in needed:
        say(f"collect {cls} / {dist}")
        result.collected.append(
            collect(compiled, db, cls, dist, seed=seed, spec_paths=spec_paths, progress=on_collect)
        )
    models = out / "models"
    for p in ir.problems:
        say(f"learn {p.name}")
        result.learned.append(learn_problem(compiled, db, p.name, models))
    by_task: dict[str, list[str]] = {}
    for p in ir.problems:
        by_task.setdefault(p.control_task, []).append(p.name)
    for task, problems in by_task.items():
        say(f"evaluate {', '.join(problems)} on {task}")
        report_dir = out / "report" / task if len(by_task) > 1 else out / "report"
        result.reports.append(
            evaluate(compiled, problems, report_dir, n_tasks=n_tasks, seed=seed, models_dir=models)
        )
        result.files.extend(plot_training_sets(compiled, db, problems, report_dir))
    return result
