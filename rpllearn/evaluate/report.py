"""The report of an evaluation: Markdown and JSON, logged courses, plots.

`report.json` keeps, per routine, `success_rate`, `success_ci_lo`, `success_ci_hi`, the
outcomes, and for every metric its `_mean` and `_median` over all tasks (failures counted),
the same `_succeeded` over the successful tasks, and `_ratio_mean`, `_ratio_median` of its
ratio to the declared lower bound; `paired` holds every routine against every other.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.evaluate.run import TaskResult

__all__ = ["EvalReport", "write_report"]


def _ratio_cell(s: dict[str, Any], metric: str) -> str:
    """The median ratio to the lower bound, and over how many tasks when a bound of 0 (a
    task already done at its start) left some out."""
    cell = _fmt(s.get(f"{metric}_ratio_median"))
    k = s.get(f"{metric}_ratio_tasks", s["n"])
    return cell if k == s["n"] else f"{cell} ({k} of {s['n']} tasks)"


def _fmt(v: Any, digits: int = 3, signed: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{float(v):+.{digits}g}" if signed else f"{float(v):.{digits}g}"


@dataclass
class EvalReport:
    """The statistics of one control task's evaluation and the files written."""

    task: str
    n_tasks: int
    seed: int
    metrics: list[tuple[str, str]]
    summaries: dict[str, dict[str, Any]]
    paired: list[dict[str, Any]]
    bounded: list[str]  # metrics with a lower bound
    files: list[Path] = field(default_factory=list)

    @classmethod
    def of(cls, result: TaskResult) -> EvalReport:
        return cls(
            result.task,
            result.n_tasks,
            result.seed,
            result.metrics,
            result.summaries(),
            result.paired(),
            list(result.bounds),
        )

    def table(self) -> str:
        """Per routine over all tasks (failures counted): success and every metric."""
        cols = ["routine", "success (95% CI)"]
        cols += [f"{m} [{u or '1'}] mean / median" for m, u in self.metrics]
        cols += [f"{m} / lower bound, median" for m in self.bounded]
        rows = []
        for name, s in self.summaries.items():
            cells = [
                name,
                f"{s['success_rate']:.3f} ({s['success_ci_lo']:.3f}-{s['success_ci_hi']:.3f})",
            ]
            cells += [f"{_fmt(s[f'{m}_mean'])} / {_fmt(s[f'{m}_median'])}" for m, _ in self.metrics]
            cells += [_ratio_cell(s, m) for m in self.bounded]
            rows.append(cells)
        return _markdown(cols, rows)

    def succeeded_table(self) -> str:
        """The metrics over the successful tasks only."""
        cols = ["routine", "successes"]
        cols += [f"{m} [{u or '1'}] mean / median" for m, u in self.metrics]
        rows = [
            [name, str(s["successes"])]
            + [
                f"{_fmt(s[f'{m}_mean_succeeded'])} / {_fmt(s[f'{m}_median_succeeded'])}"
                for m, _ in self.metrics
            ]
            for name, s in self.summaries.items()
        ]
        return _markdown(cols, rows)

    def outcomes_table(self) -> str:
        """How the tasks ended, per routine."""
        kinds: list[str] = []
        for s in self.summaries.values():
            kinds += [k for k in s["outcomes"] if k not in kinds]
        rows = [
            [name, *(str(s["outcomes"].get(k, 0)) for k in kinds)]
            for name, s in self.summaries.items()
        ]
        return _markdown(["routine", *kinds], rows)

    def paired_table(self, over: str = "all") -> str:
        """Routine a minus routine b on the same tasks: mean difference [95% interval]."""
        metrics = ["success", *(m for m, _ in self.metrics)]
        units = {"success": "", **dict(self.metrics)}
        pairs: dict[tuple[str, str], dict[str, str]] = {}
        for row in self.paired:
            if row["over"] != over and row["metric"] != "success":
                continue
            if row["metric"] == "success" and over != "all":
                continue
            cell = (
                f"{_fmt(row['mean'], signed=True)} [{_fmt(row['lo'], signed=True)}, "
                f"{_fmt(row['hi'], signed=True)}]"
            )
            pairs.setdefault((row["a"], row["b"]), {})[row["metric"]] = cell
        shown = [m for m in metrics if any(m in cells for cells in pairs.values())]
        cols = ["a - b", *(f"{m} [{units[m] or '1'}]" for m in shown)]
        rows = [
            [f"{a} - {b}", *(cells.get(m, "-") for m in shown)] for (a, b), cells in pairs.items()
        ]
        return _markdown(cols, rows)

    def to_json(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "n_tasks": self.n_tasks,
            "seed": self.seed,
            "metrics": [{"name": m, "unit": u} for m, u in self.metrics],
            "summaries": self.summaries,
            "paired": self.paired,
        }


def _markdown(cols: list[str], rows: list[list[str]]) -> str:
    head = "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n"
    return head + "".join("| " + " | ".join(r) + " |\n" for r in rows)


def write_report(
    compiled: Compiled, result: TaskResult, out_dir: Path, *, log_tasks: int = 10
) -> EvalReport:
    """Write report.md, report.json, plots and the first courses as logs; return the report."""
    out_dir.mkdir(parents=True, exist_ok=True)
    report = EvalReport.of(result)
    report.files.extend(_plots(compiled.ir, result, out_dir))
    report.files.extend(_write_logs(compiled, result, out_dir, log_tasks))
    md, js = out_dir / "report.md", out_dir / "report.json"
    images = "".join(f"![{f.stem}]({f.name})\n\n" for f in report.files if f.suffix == ".png")
    md.write_text(
        f"# Evaluation of `{report.task}`\n\n"
        f"{report.n_tasks} test tasks (seed {report.seed}), the same for every routine, drawn "
        "as the control task's `evaluation` declares; every metric is over all tasks, a "
        "failed task scoring its value where it failed (or its declared `on_failure` value). "
        "Success rates carry Wilson 95% intervals.\n\n"
        f"{report.table()}\n"
        "Over the successful tasks only:\n\n"
        f"{report.succeeded_table()}\n"
        "How the tasks ended:\n\n"
        f"{report.outcomes_table()}\n"
        "Paired on the same tasks (a - b: mean difference [95% interval]), over all tasks:\n\n"
        f"{report.paired_table('all')}\n"
        "and over the tasks both succeeded in:\n\n"
        f"{report.paired_table('both_succeeded')}\n"
        f"{images}",
        encoding="utf-8",
    )
    js.write_text(json.dumps(report.to_json(), indent=2, allow_nan=True) + "\n", encoding="utf-8")
    report.files.extend([md, js])
    return report


def _plots(ir: ProjectIR, result: TaskResult, out_dir: Path) -> list[Path]:
    from rpllearn.evaluate.plots import evaluation_figures, save_figure

    # Each figure is written (and closed) before the next is built.
    figures = evaluation_figures(ir, result)
    return [save_figure(fig, out_dir / f"{stem}.png") for stem, fig in figures]


def _write_logs(compiled: Compiled, result: TaskResult, out_dir: Path, k: int) -> list[Path]:
    """The first `k` tasks' courses as JSON Lines, usable for passive collection.

    Each course is one experience (`exp_id`: its task's number) whose start record holds
    the detect parameters its start state gives (the start pose an experience class's
    collect plan drives to), so that the critic looks for episodes where the course began.
    """
    from rpllearn.runtime.passive import start_state_parameters

    ir = compiled.ir
    log = compiled.log()
    factor = {v.name: v.si_factor for v in ir.variables}
    starts = start_state_parameters(ir)
    written = []
    for name, ep in result.episodes.items():
        path = out_dir / f"log_{name}.jsonl"
        with path.open("w", encoding="utf-8") as fh:
            for lane in range(min(k, ep.n_recorded)):
                exp = log.RawExperience(exp_id=lane)
                arrays = {var: ep.trace[var][:, lane] / factor[var] for var in ir.raw_columns}
                first = ir.raw_columns[0]
                for step in range(arrays[first].shape[0]):
                    if not np.isfinite(arrays[first][step]):
                        break
                    exp.steps.append(
                        log.RawStep(
                            step * ep.dt,
                            {n: float(arrays[n][step]) for n, _ in log.PERCEPT_KEYS},
                            {n: float(arrays[n][step]) for n, _ in log.COMMAND_KEYS},
                        )
                    )
                if exp.steps:
                    exp.params = {p: float(arrays[v][0]) * f for p, (v, f) in starts.items()}
                fh.write(log.write_jsonl(exp))
        written.append(path)
    return written
