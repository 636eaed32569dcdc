"""Routines of control tasks: programmed ones, expressions, sequences and learned ones.

The programmed routines implement the catalog's declarations
(:data:`rpllearn.catalog.PROGRAMMED_ROUTINES`) and are registered in :data:`PROGRAMMED` by
name; nothing else in rpllearn looks a routine up by its name. Parameters arrive complete
(the catalog's defaults with the spec's values over them) and in SI.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.angles import wrap_angle
from rpllearn.arrays import BoolArray, FloatArray
from rpllearn.control.base import Commands, Roles, Routine
from rpllearn.control.bezier import BezierRoutine
from rpllearn.runtime.steering import pure_pursuit, turn_rate

__all__ = [
    "PROGRAMMED",
    "ExpressionRoutine",
    "LearnedApproach",
    "ProgrammedContext",
    "PurePursuitRoutine",
    "SequenceRoutine",
    "TurnRoutine",
]


@dataclass(frozen=True)
class ProgrammedContext:
    """What a programmed routine is built from: lanes, roles, goal access and parameters."""

    n: int
    roles: Roles
    goal_of: Callable[[Any, str], FloatArray]  # (goal, role) -> goal value
    params: Mapping[str, float]
    subroutine: Routine | None = None
    subgoal: Callable[[FloatArray, FloatArray], Any] | None = None  # target point -> goal


class _Never:
    """Mixin of routines that do not finish by themselves and follow no path."""

    def finished(self, s: Any, g: Any, t: FloatArray) -> BoolArray:
        return np.zeros(t.shape, np.bool_)

    def curves(self) -> NDArray[np.float64] | None:
        return None

    def start(self, mask: BoolArray, s: Any, g: Any, t: FloatArray) -> None:
        return None


class PurePursuitRoutine(_Never):
    """The programmed routine `pure_pursuit`: drive towards the goal point."""

    def __init__(self, ctx: ProgrammedContext) -> None:
        self.ctx = ctx

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        r = self.ctx.roles
        v, w = pure_pursuit(
            r.get(s, "x"),
            r.get(s, "y"),
            r.get(s, "theta"),
            self.ctx.goal_of(g, "x"),
            self.ctx.goal_of(g, "y"),
            **self.ctx.params,
        )
        return {**r.command("cmd_v", v), **r.command("cmd_omega", w)}


class TurnRoutine:
    """The programmed routine `turn`: turn on the spot to the goal heading; done when within
    `tolerance` of it and (nearly) at rest."""

    def __init__(self, ctx: ProgrammedContext) -> None:
        self.ctx = ctx

    def start(self, mask: BoolArray, s: Any, g: Any, t: FloatArray) -> None:
        return None

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        r, p = self.ctx.roles, self.ctx.params
        w = turn_rate(
            r.get(s, "theta"), self.ctx.goal_of(g, "theta"), gain=p["gain"], max_rate=p["max_rate"]
        )
        return {**r.command("cmd_v", np.zeros_like(w)), **r.command("cmd_omega", w)}

    def finished(self, s: Any, g: Any, t: FloatArray) -> BoolArray:
        r = self.ctx.roles
        err = np.atleast_1d(self.ctx.goal_of(g, "theta") - r.get(s, "theta")).astype(np.float64)
        wrap_angle(err)
        done: BoolArray = np.abs(err) <= self.ctx.params["tolerance"]
        if "omega" in r.state:
            done &= np.abs(r.get(s, "omega")) < _AT_REST_OMEGA
        return done

    def curves(self) -> NDArray[np.float64] | None:
        return None


_AT_REST_OMEGA = 0.05  # rad/s: a turn counts as done once it has (nearly) stopped turning


def _bezier(ctx: ProgrammedContext) -> Routine:
    assert ctx.subroutine is not None and ctx.subgoal is not None  # the checker requires one
    return BezierRoutine(ctx.n, ctx.roles, ctx.goal_of, ctx.params, ctx.subroutine, ctx.subgoal)


#: The implementation of every programmed routine of the catalog, by name.
PROGRAMMED: Mapping[str, Callable[[ProgrammedContext], Routine]] = {
    "pure_pursuit": PurePursuitRoutine,
    "bezier": _bezier,
    "turn": TurnRoutine,
}


class ExpressionRoutine(_Never):
    """A routine written in the spec as expressions: command -> generated function of the
    state, the goal and t; each command clipped into its declared bounds (SI), as a learned
    routine's are."""

    def __init__(
        self,
        outputs: Sequence[tuple[str, Callable[..., FloatArray]]],
        bounds: Mapping[str, tuple[float, float]] | None = None,
    ) -> None:
        self.outputs = tuple(outputs)
        self.bounds = dict(bounds or {})

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        zero = np.zeros_like(t)
        out: Commands = {}
        for var, fn in self.outputs:
            value = np.asarray(fn(s, g, t, zero), np.float64)
            lo_hi = self.bounds.get(var)
            out[var] = np.clip(value, *lo_hi) if lo_hi else value
        return out


class SequenceRoutine:
    """Steps run one after the other: a lane moves on when its step's `until` holds or the
    step's routine is done; the last step runs until the episode ends."""

    def __init__(
        self, n: int, steps: Sequence[tuple[Routine, Callable[..., BoolArray] | None]]
    ) -> None:
        self.steps = tuple(steps)
        self.current: NDArray[np.intp] = np.zeros(n, np.intp)  # (n,) step of every lane

    def start(self, mask: BoolArray, s: Any, g: Any, t: FloatArray) -> None:
        self.current[mask] = 0
        self.steps[0][0].start(mask, s, g, t)

    def _advance(self, s: Any, g: Any, t: FloatArray) -> None:
        zero = np.zeros_like(t)
        last = len(self.steps) - 1
        for k, (routine, until) in enumerate(self.steps[:-1]):
            here = self.current == k
            if not here.any():
                continue
            done = routine.finished(s, g, t)
            if until is not None:
                done = done | np.asarray(until(s, g, t, zero), np.bool_)
            move = here & done
            if move.any():
                self.current[move] = min(k + 1, last)
                self.steps[k + 1][0].start(move, s, g, t)

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        self._advance(s, g, t)
        out: Commands = {}
        for k, (routine, _) in enumerate(self.steps):
            here = self.current == k
            if not here.any():
                continue
            for var, value in routine.step(s, g, t).items():
                merged = out.setdefault(var, np.zeros_like(t))
                np.copyto(merged, np.broadcast_to(value, t.shape), where=here)
        return out

    def finished(self, s: Any, g: Any, t: FloatArray) -> BoolArray:
        last = len(self.steps) - 1
        done: BoolArray = (self.current == last) & self.steps[last][0].finished(s, g, t)
        return done

    def curves(self) -> NDArray[np.float64] | None:
        for routine, _ in self.steps:
            c = routine.curves()
            if c is not None:
                return c
        return None


class LearnedApproach(_Never):
    """A learned routine: the abstraction's inverse around the net.

    The routine's inputs are the abstraction's features evaluated as if an experience had
    started at the current state and reached the goal: the current state with the goal's
    variables set to the goal values. Its outputs are commands, clipped to their bounds.
    """

    def __init__(
        self,
        goal_binds: Sequence[tuple[str, str]],
        state_from_mapping: Callable[[Mapping[str, FloatArray]], Any],
        variables: Sequence[str],
        inputs: Callable[[Any, Any], tuple[FloatArray, BoolArray]],
        outputs: Callable[[FloatArray, BoolArray], Mapping[str, FloatArray]],
        predict: Callable[[FloatArray], FloatArray],
        bounds: Mapping[str, tuple[float, float]],
    ) -> None:
        self.goal_binds = tuple(goal_binds)
        self.state_from_mapping = state_from_mapping
        self.variables = tuple(variables)
        self.inputs = inputs
        self.outputs = outputs
        self.predict = predict
        self.bounds = dict(bounds)

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        values = {v: getattr(s, v) for v in self.variables}
        for param, var in self.goal_binds:
            values[var] = np.broadcast_to(getattr(g, param), t.shape)
        x, mask = self.inputs(s, self.state_from_mapping(values))
        out: Commands = {}
        for name, value in self.outputs(self.predict(x), mask).items():
            lo_hi = self.bounds.get(name)
            out[name] = np.clip(value, *lo_hi) if lo_hi else np.asarray(value, np.float64)
        return out
