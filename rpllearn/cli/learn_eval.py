"""`rpllearn learn`, `evaluate` and `run`: routines from experiences, their evaluation, and
the whole pipeline."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from rpllearn.cli.common import ExitCode, SpecsArg, _described, _output_dir, _run, app
from rpllearn.cli.options import (
    DbOpt,
    ModelsOpt,
    ProblemOpt,
    _collection,
    _problem_names,
    _seed,
    _test_tasks,
    options_of,
)
from rpllearn.defaults import DEFAULT_DB

if TYPE_CHECKING:
    from rpllearn.compiler.pipeline import Compiled
    from rpllearn.evaluate import EvalChoices, EvalReport
    from rpllearn.learn.problem import LearnedRoutine
    from rpllearn.pipeline import RunOptions


@app.command()
def learn(
    paths: SpecsArg,
    problem: ProblemOpt = None,
    db: DbOpt = DEFAULT_DB,
    models: ModelsOpt = None,
) -> None:
    """Learn routines: select experiences, train the learning element (Rprop), export.

    Writes <problem>.npz (weights + metadata) and routine_<problem>.py (numpy only).
    Example: rpllearn learn specs/agilo --problem variant_2
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.learn.problem import learn_problem
    from rpllearn.progress import learn_progress, learn_summary

    _check_models_parent(models)
    compiled = _run(lambda: ensure_compiled(paths))
    names = _problem_names(problem) or [p.name for p in compiled.ir.problems]
    for name in names:

        def one(name: str = name) -> LearnedRoutine:
            lp = compiled.ir.problem(name)
            cycles = compiled.ir.element(lp.learning_element).cycles
            with learn_progress(name, cycles) as on_cycle:
                return learn_problem(compiled, db, name, models, progress=on_cycle)

        typer.echo(learn_summary(_run(one)))


def _check_models_parent(models: Path | None) -> None:
    if models is not None and not models.parent.is_dir():
        # The directory itself is made; a missing parent is more likely a typo than a wish.
        raise typer.BadParameter(
            f"{models.parent} does not exist: create it, or give another directory",
            param_hint="--models",
        )


ControlTaskOpt = Annotated[
    list[str] | None,
    _described(
        "--control-task",
        "-t",
        help="Control task to evaluate (repeatable).",
        default="every task that declares an evaluation and uses a --problem",
    ),
]
EVALUATIONS = "<problems>-seed<k>-tasks<n> in runs/<project>/evaluations/<task>"
ReportOutOpt = Annotated[
    Path | None,
    _described(
        "--out",
        "-o",
        callback=_output_dir,
        help="Report directory (with several control tasks, one directory per task in it).",
        default=EVALUATIONS,
    ),
]


@app.command("evaluate")
@options_of(tests=_test_tasks)
def evaluate_(
    paths: SpecsArg,
    problem: ProblemOpt = None,
    control_task: ControlTaskOpt = None,
    models: ModelsOpt = None,
    out: ReportOutOpt = None,
    *,
    tests: EvalChoices,  # --tasks, --task-seed, --baseline, declared once in cli.options
    db: Annotated[
        Path,
        typer.Option("--db", help="Episode database, for the plots of the selected experiences."),
    ] = DEFAULT_DB,
    # The former names of --problem, --control-task and --task-seed, still understood:
    problems: Annotated[list[str] | None, typer.Option("--problems", hidden=True)] = None,
    task: Annotated[list[str] | None, typer.Option("--task", hidden=True)] = None,
    seed: Annotated[int | None, typer.Option("--seed", min=0, callback=_seed, hidden=True)] = None,
) -> None:
    """Compare the routines of control tasks on the test tasks their specs declare.

    Every routine (learned variants and programmed baselines) meets the same test tasks and
    the same simulator noise. Writes report.md, report.json, PNG plots and the first courses
    as logs (and, when the episode database is there, the selected experiences of each
    problem). Each evaluation has its own report directory, named after what it evaluated
    (the report of `rpllearn run` stays as it is). Example: rpllearn evaluate specs/agilo
    --problem variant_2 --problem variant_3 --task-seed 1
    """
    from rpllearn.compiler.pipeline import ensure_compiled
    from rpllearn.progress import report_lines

    for old, new, given in [
        ("--problems", "--problem", problems),
        ("--task", "--control-task", task),
    ]:
        if given:
            typer.echo(f"warning: {old} is the former name of {new}", err=True)
    if seed is not None:
        typer.echo(
            "warning: --seed is the former name of --task-seed here (the seed of the test "
            "tasks; collect's and run's --seed is the collection's)",
            err=True,
        )
    compiled = _run(lambda: ensure_compiled(paths))
    ir = compiled.ir
    names = _problem_names([*(problem or []), *(problems or [])])
    _run(lambda: [ir.problem(name) for name in names or []])  # an unknown name is an error
    chosen = _evaluated_tasks(compiled, [*(control_task or []), *(task or [])], names)
    seed = tests.seed if tests.seed is not None else seed
    choices = replace(tests, problems=names, seed=seed, models_dir=models)
    for task_name in chosen:
        if out is None:
            target = _evaluation_dir(compiled, task_name, choices)
        else:
            target = out / task_name if len(chosen) > 1 else out

        def one(task_name: str = task_name, target: Path = target) -> EvalReport:
            return _evaluate_one(compiled, task_name, target, choices, db)

        for line in report_lines(_run(one), target):
            typer.echo(line)


def _evaluated_tasks(compiled: Compiled, given: list[str], names: list[str] | None) -> list[str]:
    from rpllearn.evaluate import evaluable_tasks

    chosen = given or _run(lambda: evaluable_tasks(compiled.ir, names))
    if not chosen:
        typer.echo(
            "error: no control task declares an evaluation"
            + (f" that uses {', '.join(names)}" if names else "")
            + "; add 'evaluation:' to a ControlTask",
            err=True,
        )
        raise typer.Exit(ExitCode.ERROR)
    return list(dict.fromkeys(chosen))


def _evaluation_dir(compiled: Compiled, task_name: str, choices: EvalChoices) -> Path:
    """runs/<project>/evaluations/<task>/<problems>-seed<k>-tasks<n>: one directory per
    evaluation, so that no evaluation overwrites another's report (or the one of `run`)."""
    from rpllearn.evaluate import problems_of

    ir = compiled.ir
    control_task = _run(lambda: ir.task(task_name))
    declared = control_task.evaluation  # None: evaluate() says that it declares none
    uses = problems_of(ir, control_task)
    used = [p for p in choices.problems or [q.name for q in ir.problems] if p in uses]
    seed = choices.seed if choices.seed is not None else (declared.seed if declared else 0)
    n_tasks = (
        choices.n_tasks if choices.n_tasks is not None else (declared.tasks if declared else 0)
    )
    label = f"{'+'.join(used) or 'programmed'}-seed{seed}-tasks{n_tasks}"
    label += "" if choices.baseline else "-no-baseline"
    return Path("runs") / ir.name / "evaluations" / task_name / label


def _evaluate_one(
    compiled: Compiled, task_name: str, target: Path, choices: EvalChoices, db: Path
) -> EvalReport:
    from rpllearn.evaluate import evaluate, problems_of
    from rpllearn.pipeline import plot_training_sets
    from rpllearn.progress import evaluate_progress

    ir = compiled.ir
    with evaluate_progress(task_name) as on_step:
        report = evaluate(compiled, task_name, target, choices, progress=on_step)
        if db.exists():
            uses = problems_of(ir, ir.task(task_name))
            used = [p for p in choices.problems or [q.name for q in ir.problems] if p in uses]
            plot_training_sets(compiled, db, used, target)
    return report


RunOutOpt = Annotated[
    Path | None,
    _described(
        "--out",
        "-o",
        help="Output directory: the learned routines in models/ (unless --models), the report "
        "in report/.",
        default="runs/<project>",
    ),
]
RunModelsOpt = Annotated[
    Path | None,
    _described("--models", help="Directory of learned routines.", default="<out>/models"),
]


@app.command("run")
@options_of(collection=_collection, tests=_test_tasks)
def run_(
    paths: SpecsArg,
    db: DbOpt = DEFAULT_DB,
    out: RunOutOpt = None,
    problem: ProblemOpt = None,
    *,
    collection: RunOptions,  # --seed to --data-dir, declared once in cli.options
    models: RunModelsOpt = None,
    tests: EvalChoices,  # --tasks, --task-seed, --baseline
) -> None:
    """The whole pipeline: validate, compile, collect, learn every problem, evaluate, report.

    Takes the options of the stages it runs (collect: --seed, --lanes, --shard-size,
    --executor, ...; learn: --problem, --models; evaluate: --tasks, --task-seed, --baseline).
    Evaluates every control task that declares an evaluation and uses a learned routine, into
    <out>/report (one directory per task when there are several). Shows one stage at a time
    and a line as each finishes. Example: rpllearn run specs/agilo
    """
    from rpllearn.pipeline import compile_stage, run_all
    from rpllearn.progress import RunDisplay, compile_summary

    _check_models_parent(models)
    done = _run(lambda: compile_stage(paths))
    compiled = done.compiled
    n_docs = compiled.spec.n_documents
    typer.echo(compile_summary(compiled.ir.name, n_docs, compiled.out, done.written))
    target = out or Path("runs") / compiled.ir.name
    names = _problem_names(problem)
    options = replace(
        collection,
        problems=names,
        models=models,
        n_tasks=tests.n_tasks,
        task_seed=tests.seed,
        baseline=tests.baseline,
    )
    result = _run(lambda: run_all(compiled, db, target, options, RunDisplay(db, typer.echo)))
    if result.reports:
        typer.echo(f"report and plots in {target / 'report'}")
    else:
        typer.echo(
            "nothing evaluated: no control task declares an evaluation and uses a routine "
            "learned from these problems (rpllearn evaluate SPECS --control-task TASK "
            "evaluates a task's routines without one)"
        )
