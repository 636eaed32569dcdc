"""Evaluate routines of a control task in the simulator: learned variants and baselines.

Every routine gets the same random tasks (matched seeds). For a control task realised by
the programmed `bezier` routine with the learned task as its subtask (the paper's
`navigate_with_orientation`), the Bezier navigation calls each approach routine; other
control tasks run their learned routine directly towards goals drawn for the goal's
variables. Success and failure are the control task's own generated conditions.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ControlTaskIR, ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.errors import TrainError
from rpllearn.learn.problem import LearnedRoutine, load_routine
from rpllearn.nav.drive import (
    Approach,
    Conditions,
    NavResult,
    random_tasks,
    run_navigation,
)
from rpllearn.nav.pursuit import pure_pursuit_approach
from rpllearn.nav.stats import summarize, time_deviation
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.sim.pioneer import Percept, PioneerSim

__all__ = ["EvalReport", "evaluate", "learned_approach", "spec_conditions"]

FloatArray = NDArray[np.float64]
PROGRAMMED: dict[str, Callable[..., Approach]] = {"pure_pursuit": pure_pursuit_approach}


@dataclass
class EvalReport:
    """Summaries per routine, the time deviations and the files written."""

    task: str
    mode: str  # "bezier" or "direct"
    n_tasks: int
    seed: int
    summaries: dict[str, dict[str, Any]] = field(default_factory=dict)
    deviations: dict[str, float] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)

    def table(self) -> str:
        """The results as a Markdown table."""
        head = (
            "| routine | success (95% CI) | final position error [m] | goal angle deviation "
            "[deg] | time to goal [s] | time vs. average [s] |\n|---|---|---|---|---|---|\n"
        )
        rows = []
        for name, s in self.summaries.items():
            rows.append(
                f"| {name} | {s['success_rate']:.2f} ({s['success_ci_lo']:.2f}-"
                f"{s['success_ci_hi']:.2f}) | {_fmt(s.get('xy_error_mean'))} | "
                f"{_fmt(s.get('angle_error_mean_deg'), 1)} | {_fmt(s.get('time_mean'), 1)} | "
                f"{_fmt(self.deviations.get(name), 2, signed=True)} |"
            )
        return head + "\n".join(rows) + "\n"


def _fmt(v: Any, digits: int = 3, signed: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{float(v):+.{digits}f}" if signed else f"{float(v):.{digits}f}"


def _zero_commands(binding: Binding, n: int) -> dict[str, FloatArray]:
    return {v: np.zeros(n) for v in binding.commanded}


def learned_approach(
    compiled: Compiled, routine: LearnedRoutine, goals: Mapping[str, FloatArray] | None = None
) -> Approach:
    """An approach routine from a learned one: the abstraction's inverse around the net.

    The routine's inputs are the features of the abstraction evaluated as if an experience
    had started at the robot's pose and reached the goal: the current state with the
    learned control task's goal variables set. A goal variable of role x or y is the
    approach's target point; any other (e.g. a heading) comes from `goals`, which maps
    simulator roles to per-lane SI values.
    """
    ir = compiled.ir
    lp = ir.problem(routine.problem)
    role_of = {v.name: v.role for v in ir.variables}
    given = dict(goals or {})
    goal_vars: list[tuple[str, str]] = []
    for g in ir.task(lp.control_task).goal:
        role = str(role_of[g.binds])
        if role not in ("x", "y") and role not in given:
            raise TrainError(
                f"goal '{g.name}' of '{lp.control_task}' binds '{g.binds}', which this "
                "evaluation cannot set"
            )
        goal_vars.append((g.binds, role))
    ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
    exp = compiled.module(f"experience_{lp.experience_class}")
    state_mod = compiled.module("state")
    binding = Binding(ir, state_mod)
    inputs_fn = getattr(exp, f"routine_inputs_{ab.name}")
    outputs_fn = getattr(exp, f"routine_outputs_{ab.name}")
    predict = routine.module().predict
    for out in ab.outputs:
        if out not in binding.commanded:
            raise TrainError(f"output '{out}' of '{routine.problem}' is not a command")
    bounds = {v.name: v.bounds_si for v in ir.variables if v.bounds_si is not None}

    def approach(percept: Percept, tx: FloatArray, ty: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = len(tx)
        commands = _zero_commands(binding, n)
        now = binding.state(percept, commands)
        values = {v.name: getattr(now, v.name) for v in ir.variables}
        for var, role in goal_vars:
            if role == "x":
                values[var] = tx
            elif role == "y":
                values[var] = ty
            else:
                values[var] = given[role]
        goal = state_mod.state_from_mapping(values)
        x, mask = inputs_fn(now, goal)
        outputs = outputs_fn(predict(x), mask)
        for name, value in outputs.items():
            lo_hi = bounds.get(name)
            commands[name] = np.clip(value, *lo_hi) if lo_hi else value
        return binding.commands_si(commands)

    return approach


def spec_conditions(compiled: Compiled, task: str, goals: dict[str, FloatArray]) -> Conditions:
    """The control task's generated success/failure conditions for the given goals (SI).

    `goals` maps simulator roles (x, y, theta, ...) to goal values per lane.
    """
    ir = compiled.ir
    spec = compiled.module("tasks").TASKS[task]
    binding = Binding(ir, compiled.module("state"))
    values = {}
    for gname, var in spec.goal_binds:
        role = ir.variable(var).role
        if role not in goals:
            raise TrainError(
                f"goal '{gname}' of '{task}' binds '{var}', which this evaluation cannot set"
            )
        values[gname] = goals[role]
    g = spec.goal_type(**values)

    def conditions(percept: Percept, t: FloatArray) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        n = len(t)
        s = binding.state(percept, _zero_commands(binding, n))
        t_start = np.zeros(n)
        ok = np.zeros(n, np.bool_)
        bad = np.zeros(n, np.bool_)
        for _, fn in spec.success:
            ok |= fn(s, g, t, t_start)
        for _, fn in spec.failure:
            bad |= fn(s, g, t, t_start)
        return ok, bad & ~ok

    return conditions


def _parent_task(ir: ProjectIR, task: str) -> ControlTaskIR | None:
    for t in ir.tasks:
        for r in t.routines:
            if r.programmed == "bezier" and r.subtask == task:
                return t
    return None


def _learned_task(compiled: Compiled, problems: Sequence[str]) -> str:
    tasks = {compiled.ir.problem(p).control_task for p in problems}
    if len(tasks) != 1:
        raise TrainError(f"the problems learn different control tasks ({', '.join(sorted(tasks))})")
    return tasks.pop()


def _routines(
    compiled: Compiled,
    problems: Sequence[str],
    models_dir: Path | None,
    baseline: bool,
    goals: Mapping[str, FloatArray] | None = None,
) -> tuple[str, dict[str, Approach]]:
    ir = compiled.ir
    task = _learned_task(compiled, problems)
    approaches: dict[str, Approach] = {}
    if baseline:
        for r in ir.task(task).routines:
            if r.programmed is not None and r.programmed in PROGRAMMED:
                approaches[r.name] = PROGRAMMED[r.programmed](**dict(r.parameters_si))
    for p in problems:
        approaches[p] = learned_approach(compiled, load_routine(compiled, p, models_dir), goals)
    return task, approaches


def evaluate(
    compiled: Compiled,
    problems: Sequence[str],
    out_dir: Path,
    *,
    n_tasks: int = 100,
    seed: int = 0,
    models_dir: Path | None = None,
    baseline: bool = True,
    max_time: float = 60.0,
    log_tasks: int = 10,
    progress: Callable[[int, str], None] | None = None,
) -> EvalReport:
    """Run every routine on the same tasks; write a Markdown + JSON report and plots."""
    from rpllearn.nav.plots import plot_accuracy_time, plot_trajectories

    ir = compiled.ir
    parent = _parent_task(ir, _learned_task(compiled, problems))
    params = pioneer_params(ir)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    tasks = random_tasks(n_tasks, rng, params.field_x, params.field_y)
    max_steps = round(max_time / params.control_cycle)
    goals = {"x": tasks.goal[:, 0], "y": tasks.goal[:, 1], "theta": tasks.goal[:, 2]}
    # Run directly, a learned routine is told the whole goal (a heading, say); under the
    # Bezier navigation it is told only the intermediate target point.
    task, approaches = _routines(
        compiled, problems, models_dir, baseline, goals if parent is None else None
    )
    eval_task = parent.name if parent is not None else task
    conditions = spec_conditions(compiled, eval_task, goals)
    report = EvalReport(eval_task, "bezier" if parent else "direct", n_tasks, seed)
    results: dict[str, NavResult] = {}
    for i, (name, approach) in enumerate(approaches.items()):
        if progress is not None:
            progress(i, name)
        # Matched seeds: every routine meets the same noise stream on the same tasks.
        sim = PioneerSim(
            n_tasks, params, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2,)))
        )
        if parent is not None:
            bezier = dict(
                next(r for r in parent.routines if r.programmed == "bezier").parameters_si
            )
            results[name] = run_navigation(
                sim,
                tasks,
                approach,
                conditions,
                max_steps=max_steps,
                lookahead=bezier.get("lookahead", 0.5),
                handle=bezier.get("handle", 0.4),
            )
        else:
            results[name] = run_navigation(
                sim, tasks, approach, conditions, max_steps=max_steps, use_bezier=False
            )
    if progress is not None:
        progress(len(approaches), "report")
    report.summaries = {k: summarize(k, r) for k, r in results.items()}
    report.deviations = time_deviation(results)
    out_dir.mkdir(parents=True, exist_ok=True)
    report.files.append(plot_trajectories(results, out_dir / "trajectories.png"))
    report.files.append(
        plot_accuracy_time(report.summaries, report.deviations, out_dir / "accuracy_time.png")
    )
    report.files.extend(_write_logs(compiled, results, out_dir, log_tasks))
    report.files.extend(_write_report(report, out_dir))
    return report


def _write_logs(
    compiled: Compiled, results: dict[str, NavResult], out_dir: Path, k: int
) -> list[Path]:
    """The first `k` tasks' courses as JSON Lines streams, usable for passive collection."""
    ir = compiled.ir
    log = compiled.module("log")
    role_of = {v.name: v.role for v in ir.variables}
    factor = {v.name: v.si_factor for v in ir.variables}
    trace = {
        "x": "x",
        "y": "y",
        "theta": "theta",
        "v": "v",
        "omega": "omega",
        "cmd_v": "c_trans",
        "cmd_omega": "c_rot",
    }
    written = []
    for name, r in results.items():
        path = out_dir / f"log_{name}.jsonl"
        with path.open("w", encoding="utf-8") as fh:
            for lane in range(min(k, r.n)):
                exp = log.RawExperience()
                arrays = {
                    var: getattr(r, trace[str(role_of[var])])[:, lane] / factor[var]
                    for var in ir.raw_columns
                }
                for step in range(r.x.shape[0]):
                    if not np.isfinite(r.x[step, lane]):
                        break
                    exp.steps.append(
                        log.RawStep(
                            step * r.dt,
                            {n: float(arrays[n][step]) for n, _ in log.PERCEPT_KEYS},
                            {n: float(arrays[n][step]) for n, _ in log.COMMAND_KEYS},
                        )
                    )
                fh.write(log.write_jsonl(exp))
        written.append(path)
    return written


def _write_report(report: EvalReport, out_dir: Path) -> list[Path]:
    md = out_dir / "report.md"
    js = out_dir / "report.json"
    mode = (
        "Bezier navigation calling each approach routine" if report.mode == "bezier" else "direct"
    )
    md.write_text(
        f"# Evaluation of `{report.task}`\n\n{report.n_tasks} random tasks (seed {report.seed}), "
        f"the same for every routine; {mode}.\n\n{report.table()}\n"
        "Success rates carry Wilson 95% intervals. The goal angle deviation is over successful "
        "tasks (paper, fig. 8a); time vs. average is the mean, over tasks every routine "
        "completed, of the average time minus the routine's time: higher is faster (fig. 8b).\n\n"
        "![trajectories](trajectories.png)\n\n![accuracy and time](accuracy_time.png)\n",
        encoding="utf-8",
    )
    js.write_text(
        json.dumps(
            {
                "task": report.task,
                "mode": report.mode,
                "n_tasks": report.n_tasks,
                "seed": report.seed,
                "summaries": report.summaries,
                "time_deviation": report.deviations,
            },
            indent=2,
            allow_nan=True,
        )
        + "\n",
        encoding="utf-8",
    )
    return [md, js]
