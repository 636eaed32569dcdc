"""Draw the test tasks of a control task's evaluation: initial states and goals.

An evaluation declares, in order, auxiliary values (`draw`), the initial state (`initial`)
and the goal (`goal`); each value is drawn uniformly, normally or from a list, or computed by
an expression over the values before it (`initial(x)` reads the initial state). Tasks that
miss a `require` condition are drawn anew, all of their values, up to :data:`MAX_ROUNDS`
times. The same function serves `rpllearn validate` (a dry run with the declared count and
seed, so that an evaluation that cannot run is a spec error) and `rpllearn evaluate`.

Expressions are interpreted over their checked trees (:func:`rpllearn.spec.expr.evaluate`):
drawing happens once per evaluation, not per control cycle. Every value is SI.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import RpllearnError
from rpllearn.spec.expr import Expr, evaluate

__all__ = [
    "MAX_ROUNDS",
    "Draw",
    "DrawError",
    "DrawKind",
    "Target",
    "TaskDraw",
    "draw_tasks",
    "task_rng",
]

FloatArray = NDArray[np.float64]
#: Rounds of redrawing the tasks that miss a `require` condition before giving up.
MAX_ROUNDS = 1000

Target = Literal["draw", "initial", "goal"]
DrawKind = Literal["uniform", "normal", "choice", "expr"]


@dataclass(frozen=True)
class Draw:
    """How one value of a test task is drawn (SI).

    ``values`` is ``(low, high)`` for uniform, ``(mean, sd)`` for normal and the choices for
    choice; ``expr`` the checked tree of a computed value. ``where`` is the key path of its
    declaration, for error messages.
    """

    name: str
    target: Target
    kind: DrawKind
    values: tuple[float, ...] = ()
    expr: Expr | None = field(default=None, compare=False)
    where: tuple[str | int, ...] = ()


class DrawError(RpllearnError):
    """Test tasks could not be drawn; ``where`` is the key path of the culprit."""

    def __init__(self, message: str, where: tuple[str | int, ...]) -> None:
        self.message = message
        self.where = where
        super().__init__(message)


@dataclass(frozen=True)
class TaskDraw:
    """Drawn test tasks: per name an SI array of shape ``(n,)``."""

    n: int
    aux: dict[str, FloatArray]
    initial: dict[str, FloatArray]
    goal: dict[str, FloatArray]


def task_rng(seed: int) -> np.random.Generator:
    """The generator test tasks are drawn from (its own stream, apart from the noise)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))


def draw_tasks(
    draws: Sequence[Draw],
    require: Sequence[tuple[Expr, tuple[str | int, ...]]],
    n: int,
    seed: int,
    *,
    settable: Sequence[str] = (),
    constants: Mapping[str, float] | None = None,
) -> TaskDraw:
    """Draw ``n`` test tasks reproducibly from ``seed``.

    ``settable`` names the state variables a task may set (those not drawn start at 0);
    ``constants`` are names every expression may read (the robot limits). Raises
    :class:`DrawError` when a value is not finite or some tasks still miss a `require`
    condition after :data:`MAX_ROUNDS` rounds.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    rng = task_rng(seed)
    consts = dict(constants or {})
    aux: dict[str, FloatArray] = {}
    initial: dict[str, FloatArray] = {v: np.zeros(n) for v in settable}
    goal: dict[str, FloatArray] = {}
    redo = np.ones(n, np.bool_)
    for _ in range(MAX_ROUNDS):
        idx = np.flatnonzero(redo)
        m = len(idx)
        # Each round draws only the tasks still to be (re)drawn, in declaration order.
        known: dict[str, FloatArray] = {k: np.broadcast_to(v, m) for k, v in _scalars(consts)}
        start = {k: v[idx] for k, v in initial.items()}
        for d in draws:
            value = _draw_one(d, rng, m, known, start)
            if d.target == "initial":
                start[d.name] = value
            else:
                known[d.name] = value
            table = {"draw": aux, "initial": initial, "goal": goal}[d.target]
            table.setdefault(d.name, np.zeros(n))[idx] = value
        ok = np.ones(m, np.bool_)
        for expr, _ in require:
            ok &= np.broadcast_to(np.asarray(evaluate(expr, known, start), np.bool_), (m,))
        redo[idx[ok]] = False
        if not redo.any():
            return TaskDraw(n, aux, initial, goal)
    met = n - int(redo.sum())
    # Name the condition that most of the undrawable tasks miss.
    idx = np.flatnonzero(redo)
    known = {k: v[idx] for k, v in (*aux.items(), *goal.items())}
    known.update({k: np.broadcast_to(v, len(idx)) for k, v in _scalars(consts)})
    start = {k: v[idx] for k, v in initial.items()}
    misses = [
        int((~np.broadcast_to(np.asarray(evaluate(e, known, start), np.bool_), idx.shape)).sum())
        for e, _ in require
    ]
    worst = int(np.argmax(misses))
    raise DrawError(
        f"only {met} of {n} test tasks meet the required conditions after {MAX_ROUNDS} rounds "
        "of drawing: the values drawn rarely satisfy this condition",
        require[worst][1],
    )


def _scalars(consts: Mapping[str, float]) -> list[tuple[str, FloatArray]]:
    return [(k, np.asarray(v, np.float64)) for k, v in consts.items()]


def _draw_one(
    d: Draw,
    rng: np.random.Generator,
    m: int,
    known: Mapping[str, FloatArray],
    start: Mapping[str, FloatArray],
) -> FloatArray:
    if d.kind == "uniform":
        lo, hi = d.values
        value = rng.uniform(lo, hi, m)
    elif d.kind == "normal":
        mean, sd = d.values
        value = rng.normal(mean, sd, m)
    elif d.kind == "choice":
        value = np.asarray(d.values, np.float64)[rng.integers(0, len(d.values), m)]
    else:
        assert d.expr is not None
        value = np.broadcast_to(np.asarray(evaluate(d.expr, known, start), np.float64), (m,))
        value = np.array(value, np.float64)
    if not np.isfinite(value).all():
        raise DrawError(f"'{d.name}' is not finite for some test tasks", d.where)
    return value
