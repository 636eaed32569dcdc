"""The routines of a control task as runnable variants: every choice of learned routine.

A control task's routine may leave choices open: a learned routine names several learning
problems (`learned_from: [variant_1, variant_2]`), and a programmed routine that calls a
subtask (`bezier`) may run any routine of that subtask. Expanding them gives the variants an
evaluation compares, each named by its choices: the paper's `navigate_with_orientation`
becomes `pure_pursuit`, `variant_1`, `variant_2`, ... (the Bezier navigation calling each
approach routine). A variant builds a fresh routine for `n` lanes.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ControlTaskIR, ProjectIR, RoutineIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.control.base import Roles, Routine
from rpllearn.control.routines import (
    PROGRAMMED,
    ExpressionRoutine,
    LearnedApproach,
    ProgrammedContext,
    SequenceRoutine,
)
from rpllearn.errors import TrainError

__all__ = ["Variant", "variants"]

FloatArray = NDArray[np.float64]
Build = Callable[[int], Routine]


@dataclass(frozen=True)
class Variant:
    """One way to run a control task: its name, the learned problems it uses, a builder."""

    name: str
    problems: tuple[str, ...]
    build: Build

    @property
    def programmed_only(self) -> bool:
        """A hand-written baseline: no learned routine anywhere in it."""
        return not self.problems


@dataclass(frozen=True)
class _Choice:
    labels: tuple[str, ...]
    problems: tuple[str, ...]
    build: Build


class _Expander:
    def __init__(self, compiled: Compiled, models_dir: Path | None) -> None:
        self.compiled = compiled
        self.ir = compiled.ir
        self.models_dir = models_dir
        self.roles = Roles.of(self.ir)
        self.tasks_mod = compiled.tasks()

    def task_variants(self, task: ControlTaskIR) -> list[Variant]:
        specs = self.tasks_mod.TASKS[task.name].routines
        named: list[tuple[str, str, _Choice]] = []  # (owner, name, choice)
        for r, spec in zip(task.routines, specs, strict=True):
            for c in self.choices(task, r, spec):
                named.append((r.name, "+".join(c.labels) if c.labels else r.name, c))
        counts: dict[str, int] = {}
        for _, name, _ in named:
            counts[name] = counts.get(name, 0) + 1
        return [
            Variant(name if counts[name] == 1 else f"{owner}:{name}", c.problems, c.build)
            for owner, name, c in named
        ]

    def choices(self, task: ControlTaskIR, r: RoutineIR, spec: Any) -> list[_Choice]:
        if r.kind == "learned":
            return [_Choice((p,), (p,), self.learned(task, p)) for p in r.learned_from]
        if r.kind == "expression":
            outputs = tuple(spec.outputs)
            bounds = _bounds(self.compiled.ir)
            return [_Choice((), (), lambda n: ExpressionRoutine(outputs, bounds))]
        if r.kind == "sequence":
            per_step = [
                self.choices(task, step, sspec)
                for step, sspec in zip(r.steps, spec.steps, strict=True)
            ]
            out = []
            for combo in itertools.product(*per_step):
                steps = [(c.build, sspec.until) for c, sspec in zip(combo, spec.steps, strict=True)]
                out.append(
                    _Choice(
                        tuple(label for c in combo for label in c.labels),
                        tuple(dict.fromkeys(p for c in combo for p in c.problems)),
                        _sequence(steps),
                    )
                )
            return out
        assert r.programmed is not None
        if r.subtask is None:
            return [_Choice((), (), self.programmed(task, r, None))]
        sub = self.ir.task(r.subtask)
        return [
            _Choice((v.name,), v.problems, self.programmed(task, r, (sub, v.build)))
            for v in self.task_variants(sub)
        ]

    def goal_reader(self, task: ControlTaskIR) -> Callable[[Any, str], FloatArray]:
        params = self.roles.goal_params(self.ir, task)

        def goal_of(g: Any, role: str) -> FloatArray:
            value: FloatArray = getattr(g, params[role])
            return value

        return goal_of

    def programmed(
        self, task: ControlTaskIR, r: RoutineIR, sub: tuple[ControlTaskIR, Build] | None
    ) -> Build:
        assert r.programmed is not None
        make = PROGRAMMED[r.programmed]
        params = dict(r.parameters_si)
        goal_of = self.goal_reader(task)
        subgoal = None
        if sub is not None:
            goal_type = self.tasks_mod.TASKS[sub[0].name].goal_type
            sub_params = self.roles.goal_params(self.ir, sub[0])
            x_name, y_name = sub_params["x"], sub_params["y"]

            def subgoal(x: FloatArray, y: FloatArray) -> Any:
                return goal_type(**{x_name: x, y_name: y})

        def build(n: int) -> Routine:
            subroutine = sub[1](n) if sub is not None else None
            return make(ProgrammedContext(n, self.roles, goal_of, params, subroutine, subgoal))

        return build

    def learned(self, task: ControlTaskIR, problem: str) -> Build:
        """A learned routine, loaded (and checked against the specs) when first built."""
        loaded: list[Callable[[], Routine]] = []

        def build(n: int) -> Routine:
            if not loaded:
                loaded.append(self._load(task, problem))
            return loaded[0]()

        return build

    def _load(self, task: ControlTaskIR, problem: str) -> Callable[[], Routine]:
        from rpllearn.learn.problem import load_routine

        ir = self.ir
        routine = load_routine(self.compiled, problem, self.models_dir)
        lp = ir.problem(problem)
        ab = ir.experience_class(lp.experience_class).abstraction(lp.abstraction)
        commands = {v.name for v in ir.variables if v.controllable}
        for out in ab.outputs:
            if out not in commands:
                raise TrainError(f"output '{out}' of '{problem}' is not a command")
        exp = self.compiled.experience(lp.experience_class)
        state_mod = self.compiled.state()
        predict = routine.module().predict
        bounds = _bounds(ir)
        goal_binds = tuple((g.name, g.binds) for g in task.goal)
        inputs = exp.ROUTINE_INPUTS[ab.name]
        outputs = exp.ROUTINE_OUTPUTS[ab.name]
        variables = tuple(v.name for v in ir.variables)
        return lambda: LearnedApproach(
            goal_binds, state_mod.state_from_mapping, variables, inputs, outputs, predict, bounds
        )


def _bounds(ir: ProjectIR) -> dict[str, tuple[float, float]]:
    """The declared bounds (SI) of the variables that have them: a routine's commands are
    clipped into them."""
    return {v.name: v.bounds_si for v in ir.variables if v.bounds_si is not None}


def _sequence(steps: Sequence[tuple[Build, Any]]) -> Build:
    def build(n: int) -> Routine:
        return SequenceRoutine(n, [(make(n), until) for make, until in steps])

    return build


def variants(
    compiled: Compiled,
    task: str,
    *,
    models_dir: Path | None = None,
    problems: Sequence[str] | None = None,
    baseline: bool = True,
) -> list[Variant]:
    """The variants of a control task's routines, in spec order.

    With `problems`, only variants whose learned routines all come from those problems are
    kept; programmed-only baselines are kept unless `baseline` is false. A learned routine is
    loaded (and checked against the specs) when its variant is first built.
    """
    wanted = None if problems is None else set(problems)

    def keep(v: Variant) -> bool:
        if v.programmed_only:
            return baseline
        return wanted is None or set(v.problems) <= wanted

    ex = _Expander(compiled, models_dir)
    return [v for v in ex.task_variants(compiled.ir.task(task)) if keep(v)]
