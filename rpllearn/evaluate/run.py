"""Evaluate a control task as its spec declares: test tasks, routines, metrics, statistics.

Every variant of the task's routines (:func:`rpllearn.control.variants`) meets the same test
tasks (drawn from the declared distributions) and the same simulator noise (matched seeds).
Each task scores every declared metric, failed tasks included (with their `on_failure`
value where one is declared), and each metric with a `lower_bound` its ratio to it; the
report carries every statistic over all tasks, the same over successful tasks labelled as
such, and paired differences of every routine with every other.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ControlTaskIR, EvaluationIR, ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.compiler.plan_package import StateModule
from rpllearn.control.variants import variants
from rpllearn.diagnostics import Diagnostic
from rpllearn.errors import SpecError, TrainError
from rpllearn.evaluate.episodes import (
    SIMULATOR_FAILED,
    SUCCEEDED,
    TIME_LIMIT,
    Episodes,
    run_episodes,
)
from rpllearn.evaluate.stats import paired_difference, summary, wilson_interval
from rpllearn.planlib import TaskSpec
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.sim.pioneer import PioneerSim
from rpllearn.spec.sampling import DrawError, TaskDraw, draw_tasks

__all__ = [
    "AS_DECLARED",
    "EvalChoices",
    "Scores",
    "TaskResult",
    "draw_test_tasks",
    "evaluable_tasks",
    "problems_of",
    "run_evaluation",
]

FloatArray = NDArray[np.float64]
MAX_TASKS = 100_000


def evaluable_tasks(ir: ProjectIR, problems: Sequence[str] | None = None) -> list[str]:
    """The control tasks that declare an evaluation (and, with `problems`, whose routines
    use one of them, directly or through a subtask)."""
    out = []
    for task in ir.tasks:
        if task.evaluation is None:
            continue
        if problems is None or set(problems) & problems_of(ir, task):
            out.append(task.name)
    return out


def problems_of(ir: ProjectIR, task: ControlTaskIR) -> set[str]:
    """The learning problems whose routines a task's routines use (through subtasks too)."""
    found: set[str] = set()
    todo = list(task.routines)
    seen: set[str] = {task.name}
    while todo:
        r = todo.pop()
        found.update(r.learned_from)
        todo.extend(r.steps)
        if r.subtask is not None and r.subtask not in seen:
            seen.add(r.subtask)
            todo.extend(ir.task(r.subtask).routines)
    return found


def draw_test_tasks(
    ir: ProjectIR, task: ControlTaskIR, n: int | None = None, seed: int | None = None
) -> TaskDraw:
    """The test tasks of `task` (its declared count and seed unless given)."""
    ev = _evaluation(task)
    if n is not None and not 1 <= n <= MAX_TASKS:
        raise TrainError(f"the number of test tasks must be in [1, {MAX_TASKS}], got {n}")
    constants = {k: v for k, v in ir.robot.limits if k not in {g.name for g in task.goal}}
    require = []
    for e, p in zip(ev.require, _require_paths(ev), strict=True):
        assert e.tree is not None  # every lowered expression keeps its tree
        require.append((e.tree, p))
    try:
        return draw_tasks(
            ev.draws,
            require,
            ev.tasks if n is None else n,
            ev.seed if seed is None else seed,
            settable=ev.settable,
            constants=constants,
        )
    except DrawError as exc:
        pos = ev.positions.get(exc.where)
        raise SpecError([Diagnostic("E072", exc.message, pos)]) from None


def _require_paths(ev: EvaluationIR) -> list[tuple[str | int, ...]]:
    return [("evaluation", "require", j) for j in range(len(ev.require))]


def _evaluation(task: ControlTaskIR) -> EvaluationIR:
    if task.evaluation is None:
        raise TrainError(
            f"control task '{task.name}' declares no evaluation: add 'evaluation:' to it"
        )
    return task.evaluation


@dataclass(frozen=True)
class Scores:
    """The metrics of one routine on every task, in declared units, and lower-bound ratios."""

    values: dict[str, FloatArray]  # metric -> (n,)
    ratios: dict[str, FloatArray]  # metric with a lower bound -> value / bound, (n,)


@dataclass
class TaskResult:
    """Everything an evaluation of one control task found."""

    task: str
    n_tasks: int
    seed: int
    metrics: list[tuple[str, str]]  # (name, unit)
    failure_names: list[str]
    tasks: TaskDraw
    bounds: dict[str, FloatArray]  # metric -> lower bound per task (declared units)
    episodes: dict[str, Episodes] = field(default_factory=dict)
    scores: dict[str, Scores] = field(default_factory=dict)

    def outcome_counts(self, routine: str) -> dict[str, int]:
        """How the tasks of a routine ended, by outcome name."""
        outcome = self.episodes[routine].outcome
        names = {SUCCEEDED: "succeeded", TIME_LIMIT: "time_limit", SIMULATOR_FAILED: "simulator"}
        names.update({j + 1: n for j, n in enumerate(self.failure_names)})
        return {names[c]: int((outcome == c).sum()) for c in names if (outcome == c).any()}

    def summaries(self) -> dict[str, dict[str, Any]]:
        """Per routine: success rate with its Wilson interval, outcomes and every metric's
        statistics over all tasks (`<metric>_mean`, `_median`), over the successful tasks
        (`_mean_succeeded`, `_median_succeeded`) and of its ratio to the lower bound."""
        out: dict[str, dict[str, Any]] = {}
        for name, ep in self.episodes.items():
            ok = ep.succeeded
            k = int(ok.sum())
            lo, hi = wilson_interval(k, ep.n)
            row: dict[str, Any] = {
                "n": ep.n,
                "successes": k,
                "success_rate": k / ep.n,
                "success_ci_lo": lo,
                "success_ci_hi": hi,
                "outcomes": self.outcome_counts(name),
            }
            sc = self.scores[name]
            for metric, _ in self.metrics:
                for stat, value in summary(sc.values[metric], ok).items():
                    if stat != "n_missing" or value:
                        row[f"{metric}_{stat}"] = value
                if metric in sc.ratios:
                    ratio = summary(sc.ratios[metric], ok)
                    row[f"{metric}_ratio_mean"] = ratio["mean"]
                    row[f"{metric}_ratio_median"] = ratio["median"]
                    # tasks whose bound is 0 (already there) have no ratio
                    row[f"{metric}_ratio_tasks"] = ep.n - int(ratio["n_missing"])
            out[name] = row
        return out

    def paired(self) -> list[dict[str, Any]]:
        """Every routine against every other on the same tasks, for every metric: the mean
        difference (a - b) with its 95% interval over all tasks, and over the tasks both
        succeeded in (labelled `both_succeeded`)."""
        rows = []
        for a, b in itertools.combinations(self.episodes, 2):
            both = self.episodes[a].succeeded & self.episodes[b].succeeded
            rate = paired_difference(
                self.episodes[a].succeeded.astype(np.float64),
                self.episodes[b].succeeded.astype(np.float64),
                within=(0.0, 1.0),
            )
            rows.append(_paired_row(a, b, "success", "", "all", rate))
            for metric, unit in self.metrics:
                va, vb = self.scores[a].values[metric], self.scores[b].values[metric]
                rows.append(_paired_row(a, b, metric, unit, "all", paired_difference(va, vb)))
                d = paired_difference(va[both], vb[both])
                rows.append(_paired_row(a, b, metric, unit, "both_succeeded", d))
        return rows


def _paired_row(a: str, b: str, metric: str, unit: str, over: str, d: Any) -> dict[str, Any]:
    return {
        "a": a,
        "b": b,
        "metric": metric,
        "unit": unit,
        "over": over,
        "n": d.n,
        "mean": d.mean,
        "lo": d.lo,
        "hi": d.hi,
    }


@dataclass(frozen=True)
class EvalChoices:
    """What an evaluation of a control task may choose; the defaults evaluate it as declared.

    `problems` keeps the variants whose learned routines all come from those problems (None:
    every variant), learned into `models_dir` (None: runs/<project>/models); `baseline`, the
    programmed-only routines too. `n_tasks` and `seed` are those of the test tasks (None: as
    the evaluation declares).
    """

    problems: Sequence[str] | None = None
    n_tasks: int | None = None
    seed: int | None = None
    models_dir: Path | None = None
    baseline: bool = True


AS_DECLARED = EvalChoices()  # every variant, on the test tasks the evaluation declares


def run_evaluation(
    compiled: Compiled,
    task_name: str,
    choices: EvalChoices,
    *,
    record: int = 10,
    progress: Callable[[int, int, str], None] | None = None,
) -> TaskResult:
    """Run every selected variant of a control task's routines on its test tasks."""
    ir = compiled.ir
    task = ir.task(task_name)
    ev = _evaluation(task)
    problems = choices.problems
    chosen = variants(
        compiled,
        task_name,
        models_dir=choices.models_dir,
        problems=problems,
        baseline=choices.baseline,
    )
    if not chosen:
        raise TrainError(
            f"no routine of '{task_name}' to evaluate"
            + (f" with the problems {', '.join(problems)}" if problems else "")
        )
    tasks = draw_test_tasks(ir, task, choices.n_tasks, choices.seed)
    used_seed = ev.seed if choices.seed is None else choices.seed
    spec = compiled.tasks().TASKS[task_name]
    state_mod = compiled.state()
    binding = Binding(ir, compiled.state())
    params = pioneer_params(ir)
    goal = spec.goal_type(**tasks.goal)
    result = TaskResult(
        task_name,
        tasks.n,
        used_seed,
        [(m.name, m.unit) for m in ev.metrics],
        [name for name, _ in task.failure],
        tasks,
        {},
    )
    # Built before anything runs, so that a missing or stale learned routine fails first.
    built = [(v.name, v.build(tasks.n)) for v in chosen]
    for i, (name, routine) in enumerate(built):
        if progress is not None:
            progress(i, len(built), name)
        # Matched seeds: every routine meets the same noise stream on the same tasks.
        rng = np.random.default_rng(np.random.SeedSequence(used_seed, spawn_key=(2,)))
        sim = PioneerSim(tasks.n, params, rng)
        ep = run_episodes(
            sim,
            binding,
            task,
            spec,
            routine,
            tasks.initial,
            goal,
            time_limit=ev.time_limit,
            record=record,
        )
        result.episodes[name] = ep
        if i == 0:  # every routine starts from the same initial states
            result.bounds = _bounds(spec, state_mod, ep, goal, ev.time_limit)
        result.scores[name] = _score(spec, state_mod, ep, goal, ev.time_limit, result.bounds)
    if progress is not None:
        progress(len(built), len(built), "report")
    return result


def _bounds(
    spec: TaskSpec, state_mod: StateModule, ep: Episodes, goal: Any, time_limit: float
) -> dict[str, FloatArray]:
    s0 = state_mod.state_from_mapping(ep.initial)
    zero = np.zeros(ep.n)
    return {
        m.name: np.asarray(m.lower_bound(s0, s0, goal, zero, zero, time_limit)) / m.si_factor
        for m in spec.metrics
        if m.lower_bound is not None
    }


def _score(
    spec: TaskSpec,
    state_mod: StateModule,
    ep: Episodes,
    goal: Any,
    time_limit: float,
    bounds: dict[str, FloatArray],
) -> Scores:
    s = state_mod.state_from_mapping(ep.final)
    s0 = state_mod.state_from_mapping(ep.initial)
    zero = np.zeros(ep.n)
    failed = ~ep.succeeded
    values: dict[str, FloatArray] = {}
    ratios: dict[str, FloatArray] = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        for m in spec.metrics:
            value = np.array(m.value(s, s0, goal, ep.t_end, zero, time_limit), np.float64)
            if m.on_failure is not None:
                instead = m.on_failure(s, s0, goal, ep.t_end, zero, time_limit)
                value = np.where(failed, instead, value)
            values[m.name] = value / m.si_factor
            if m.name in bounds:
                bound = bounds[m.name]
                ratios[m.name] = np.where(bound > 0.0, values[m.name] / bound, math.nan)
    return Scores(values, ratios)
