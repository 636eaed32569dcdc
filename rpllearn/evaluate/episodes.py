"""Run a control task's routine on test tasks in the simulator, one task per lane.

Every lane starts at its task's initial state (pose and velocities), with the task's goal.
Each control cycle the runner observes, evaluates the control task's generated success and
failure conditions on the perceived state, stops the lanes that are done (frozen at rest
where they are, their final state kept), asks the routine for commands and steps the
simulator. A lane that is still going at the time limit has failed by the time limit.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ControlTaskIR
from rpllearn.control.base import Commands, Routine
from rpllearn.errors import SimError
from rpllearn.runtime.binding import Binding
from rpllearn.runtime.plan import BALL_ROLES
from rpllearn.sim import Percept, PioneerSim

__all__ = ["SIMULATOR_FAILED", "SUCCEEDED", "TIME_LIMIT", "Episodes", "run_episodes"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Outcome codes: >= 1 is the 1-based index of the control task's failure condition.
SUCCEEDED, TIME_LIMIT, SIMULATOR_FAILED = 0, -1, -2


@dataclass(frozen=True)
class Episodes:
    """What happened on every lane (task).

    `outcome` per lane: :data:`SUCCEEDED`, the 1-based index of the failure condition that
    held, :data:`TIME_LIMIT` or :data:`SIMULATOR_FAILED`. `t_end` is the time the lane
    finished (the time limit if it did not). `initial` and `final` are the true state (SI,
    by state variable) at the start and when the lane finished. `trace` holds, for the first
    `n_recorded` lanes, the true state and commands of every cycle (NaN after finishing),
    shape ``(T, n_recorded)`` per variable; `curves` the paths the routine followed, for
    plots, ``(n_recorded, k, 2)`` or None.
    """

    outcome: NDArray[np.int8]
    t_end: FloatArray
    initial: dict[str, FloatArray]
    final: dict[str, FloatArray]
    trace: dict[str, FloatArray]
    n_recorded: int
    curves: FloatArray | None
    dt: float

    @property
    def n(self) -> int:
        """Number of tasks (lanes)."""
        return int(self.outcome.shape[0])

    @property
    def succeeded(self) -> BoolArray:
        """Lanes whose task succeeded."""
        out: BoolArray = self.outcome == SUCCEEDED
        return out


def _true_percept(sim: PioneerSim) -> Percept:
    return sim.truth()


def run_episodes(
    sim: PioneerSim,
    binding: Binding,
    task: ControlTaskIR,
    spec: Any,
    routine: Routine,
    initial: Mapping[str, FloatArray],
    goal: Any,
    *,
    time_limit: float,
    record: int = 0,
) -> Episodes:
    """Run `routine` on every lane of `sim` until each lane's task is done or `time_limit`.

    `spec` is the task's generated `TaskSpec` (its conditions), `initial` the initial value
    of each settable state variable (SI, shape ``(n,)``; the others start at 0) and `goal`
    the task's generated goal with one value per lane. Deterministic for a simulator seed.
    """
    n = sim.n_lanes
    commands = _start(sim, binding, initial)
    start = binding.state(_true_percept(sim), commands)
    variables = [v.name for v in binding.ir.variables if hasattr(start, v.name)]
    s0 = {v: np.array(getattr(start, v)) for v in variables}
    final = {v: np.full(n, np.nan) for v in variables}
    max_steps = int(np.ceil(time_limit / sim.params.control_cycle - 1e-9))
    k = min(record, n)
    trace = {v: np.full((max_steps + 1, k), np.nan) for v in binding.ir.raw_columns}
    outcome = np.full(n, TIME_LIMIT, np.int8)
    t_end = np.full(n, float(time_limit))
    active = np.ones(n, np.bool_)
    steps = 0
    for step in range(max_steps + 1):
        percept = sim.observe()
        s = binding.state(percept, commands)
        t = sim.t.copy()
        if step == 0:
            routine.start(active.copy(), s, goal, t)
        ok, bad, bad_code = _judge(spec, sim, s, goal, t, active)
        done = ok | bad
        if step == max_steps:
            done = active.copy()  # the time limit: record where the others stand
        if done.any():
            outcome[ok] = SUCCEEDED
            outcome[bad] = bad_code[bad]
            t_end[ok | bad] = t[ok | bad]
            now = binding.state(_true_percept(sim), commands)
            for v in variables:
                np.copyto(final[v], getattr(now, v), where=done)
            # Freeze finished robots at rest where they are; failed lanes are frozen already.
            freeze = done & ~sim.failed
            sim.teleport(freeze, sim.x, sim.y, sim.theta)
            active &= ~done
        if not active.any():
            break
        given = routine.step(s, goal, t)
        for var in commands:
            commands[var] = np.where(active, given.get(var, 0.0), 0.0)
        if k:
            row = binding.state(_true_percept(sim), commands)
            live = active[:k]
            for v in trace:
                np.copyto(trace[v][step], getattr(row, v)[:k], where=live)
        binding.step(sim, commands)
        steps = step + 1
    curves = routine.curves()
    return Episodes(
        outcome=outcome,
        t_end=t_end,
        initial=s0,
        final=final,
        trace={v: a[: steps + 1] for v, a in trace.items()},
        n_recorded=k,
        curves=None if curves is None else np.array(curves[:k]),
        dt=sim.params.control_cycle,
    )


def _start(sim: PioneerSim, binding: Binding, initial: Mapping[str, FloatArray]) -> Commands:
    """Reset every lane to its initial state; the commands in force at the start."""
    n = sim.n_lanes
    pose = {binding.observed[v]: np.asarray(val, np.float64) for v, val in initial.items()}
    for value in pose.values():
        if value.shape != (n,):
            raise SimError(f"initial values of shape {value.shape} for {n} lanes")
    zeros = np.zeros(n)
    ball = {r: pose[r] for r in BALL_ROLES if r in pose}
    sim.reset(
        np.ones(n, np.bool_),
        pose.get("x", zeros),
        pose.get("y", zeros),
        pose.get("theta", zeros),
        v=pose.get("v", zeros),
        omega=pose.get("omega", zeros),
        **ball,
    )
    # The commands in force at the start are the ones that keep the initial velocities: the
    # velocities themselves, or no acceleration.
    commands = {var: zeros.copy() for var in binding.commanded}
    robot = binding.ir.robot
    for role, state, mode in (
        ("cmd_v", "v", robot.trans_command),
        ("cmd_omega", "omega", robot.rot_command),
    ):
        var = binding.command_var.get(role)
        if var is not None and mode == "velocity":
            commands[var] = pose.get(state, zeros).copy()
    return commands


def _judge(
    spec: Any, sim: PioneerSim, s: Any, goal: Any, t: FloatArray, active: BoolArray
) -> tuple[BoolArray, BoolArray, NDArray[np.int8]]:
    """The active lanes that succeed this cycle, those that fail, and every lane's first
    failure condition that holds (1-based; the simulator's failure last)."""
    n = sim.n_lanes
    t_start = np.zeros(n)  # a test task starts at t = 0
    ok = np.zeros(n, np.bool_)
    for _, fn in spec.success:
        ok |= fn(s, goal, t, t_start)
    ok &= active & ~sim.failed
    bad_code = np.zeros(n, np.int8)
    for j, (_, fn) in enumerate(spec.failure):
        hit = fn(s, goal, t, t_start) & (bad_code == 0)
        bad_code[hit] = j + 1
    bad_code[sim.failed & (bad_code == 0)] = SIMULATOR_FAILED
    bad: BoolArray = active & ~ok & (bad_code != 0)
    return ok, bad, bad_code
