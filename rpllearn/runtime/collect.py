"""Active collection: run collect plans in the simulator, monitored by the critic.

The performance element runs the generated collect plan of every lane (setup, then
control); the monitor wraps around it, as RPL LEARN wraps the generated monitoring
procedure around the control program: it waits for the start condition, records the
percept and control signal vectors until the end condition, checks the failure conditions
every cycle and applies their handlers (`restart` with a perturbed start and a bounded
number of attempts, or `abort`). Finished lanes are refilled from the shard's queue.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.errors import SimError
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.runtime.generator import Shard, parameterizations
from rpllearn.sim.pioneer import FAILURE_REASONS, PioneerSim

__all__ = [
    "CollectOptions",
    "EpisodeBatch",
    "abstract_episodes",
    "collect_shard",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SETUP, RECORDING, IDLE = 0, 1, 2
STATUS_SUCCEEDED, STATUS_ABORTED, STATUS_FAILED = "succeeded", "aborted", "failed"


@dataclass(frozen=True)
class CollectOptions:
    """Knobs of active collection."""

    lanes: int = 4096  # robots simulated at once
    max_episode_steps: int = 2000  # cycles an episode may record before it is aborted
    max_setup_steps: int = 2000  # cycles a lane may wait for the start condition


@dataclass
class EpisodeBatch:
    """Episodes of one shard (or one passive log), column-wise, in declared units.

    `episodes` has one row per raw experience; `raw` one row per recorded cycle with the
    episode's row number in `episode`; `abstract[name]` likewise per abstraction (only for
    informative episodes that succeeded).
    """

    experience_class: str
    episodes: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)
    abstract: dict[str, dict[str, Any]] = field(default_factory=dict)
    robot_steps: int = 0

    @property
    def n_episodes(self) -> int:
        return len(self.episodes.get("param_index", ()))


class _Lanes:
    """Per-lane bookkeeping of the performance element and the monitor."""

    def __init__(self, n: int, n_cols: int, max_steps: int) -> None:
        self.param = np.full(n, -1, np.int64)  # index into the distribution, -1 idle
        self.attempt = np.zeros(n, np.int64)
        self.phase = np.full(n, IDLE, np.int8)
        self.step = np.zeros(n, np.int64)  # plan leaf pointer
        self.wait_until = np.full(n, np.nan)
        self.t_start = np.zeros(n)
        self.setup_cycles = np.zeros(n, np.int64)
        self.ptr = np.zeros(n, np.int64)
        self.buf = np.empty((n, max_steps, n_cols))  # (lanes, steps, t + raw columns), SI
        self.s0: dict[str, FloatArray] = {}


def _leaves(step: Any) -> list[Any]:
    if step.op == "seq":
        return [leaf for child in step.children for leaf in _leaves(child)]
    return [step]


def collect_shard(
    compiled: Compiled,
    experience_class: str,
    distribution: str,
    shard: Shard,
    options: CollectOptions = CollectOptions(),
    progress: Callable[[int, int], None] | None = None,
) -> EpisodeBatch:
    """Collect the episodes of one shard; deterministic for the shard's seed."""
    ir = compiled.ir
    exp = compiled.module(f"experience_{experience_class}")
    binding = Binding(ir, compiled.module("state"))
    all_params = parameterizations(compiled, experience_class, distribution)
    names = list(exp.PARAMETERS)
    queue = list(range(shard.start, shard.stop))
    n_lanes = max(1, min(options.lanes, len(queue)))
    rng = shard.rng()
    sim = PioneerSim(n_lanes, pioneer_params(ir), rng)
    leaves = _leaves(exp.PLAN)
    for leaf in leaves:
        if leaf.op == "go_to" and leaf.via != "teleport":
            raise SimError(f"go_to via '{leaf.via}' is not supported by the simulator runtime")
    raw_cols = list(ir.raw_columns)
    lanes = _Lanes(n_lanes, 1 + len(raw_cols), options.max_episode_steps)
    lane_params = {n: np.zeros(n_lanes) for n in names}
    commands = {v: np.zeros(n_lanes) for v in binding.commanded}
    out = _Collector(ir, experience_class, names, raw_cols)
    next_job = 0

    def assign(mask: BoolArray) -> None:
        """Give idle lanes the next parameterizations of the queue."""
        nonlocal next_job
        idx = np.flatnonzero(mask)
        take = idx[: max(0, len(queue) - next_job)]
        jobs = np.asarray(queue[next_job : next_job + len(take)], np.int64)
        next_job += len(take)
        lanes.param[take] = jobs
        lanes.attempt[take] = 1
        for n in names:
            lane_params[n][take] = all_params[n][jobs]
        _restart(take)

    def _restart(idx: NDArray[np.int64]) -> None:
        m = np.zeros(n_lanes, np.bool_)
        m[idx] = True
        lanes.phase[idx] = SETUP
        lanes.step[idx] = 0
        lanes.wait_until[idx] = np.nan
        lanes.t_start[idx] = 0.0
        lanes.setup_cycles[idx] = 0
        lanes.ptr[idx] = 0
        for v in commands.values():
            v[idx] = 0.0
        sim.reset(m, sim.x, sim.y, sim.theta)

    def finish(
        mask: BoolArray, status: str, failure: str | None, informative: BoolArray | None
    ) -> None:
        for lane in np.flatnonzero(mask):
            n = int(lanes.ptr[lane])
            out.add(
                int(lanes.param[lane]),
                {k: float(lane_params[k][lane]) for k in names},
                status,
                failure,
                int(lanes.attempt[lane]),
                bool(informative[lane]) if informative is not None else False,
                lanes.buf[lane, :n].copy(),
            )
        lanes.phase[mask] = IDLE
        lanes.param[mask] = -1

    assign(np.ones(n_lanes, np.bool_))
    cycles = 0
    while True:
        active = lanes.phase != IDLE
        if not active.any():
            break
        params = exp.params_from_mapping(lane_params)
        # Performance element: advance the plan of every active lane. A plan expression
        # may be non-finite for some parameterizations (sqrt of a negative, 1/0): the
        # simulator fails those lanes with 'non-finite command', so numpy need not warn.
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            for k, leaf in enumerate(leaves):
                at = active & (lanes.step == k)
                if not at.any():
                    continue
                if leaf.op == "go_to":
                    pose = {binding.observed[var]: fn(params) for var, fn in leaf.bindings}
                    sim.teleport(
                        at,
                        pose.get("x", sim.x),
                        pose.get("y", sim.y),
                        pose.get("theta", sim.theta),
                    )
                    lanes.step[at] += 1
                elif leaf.op == "drive":
                    for var, fn in leaf.bindings:
                        commands[var][at] = fn(params)[at]
                    lanes.step[at] += 1
                elif leaf.op == "wait":
                    fresh = at & np.isnan(lanes.wait_until)
                    lanes.wait_until[fresh] = sim.t[fresh] + leaf.duration(params)[fresh]
                    done = at & (sim.t >= lanes.wait_until)
                    lanes.wait_until[done] = np.nan
                    lanes.step[done] += 1
                else:
                    raise SimError(f"unknown plan step '{leaf.op}'")
        c_trans, c_rot = binding.commands_si(commands)
        sim.step(np.where(active, c_trans, 0.0), np.where(active, c_rot, 0.0))
        cycles += 1
        out.robot_steps += int(active.sum())
        percept = sim.observe()
        s = binding.state(percept, commands)
        t = sim.t

        # The monitor (critic): failures first, then start, recording and end.
        live = active.copy()
        broken = live & sim.failed
        for code in np.unique(sim.failure[broken]):
            finish(broken & (sim.failure == code), STATUS_FAILED, FAILURE_REASONS[int(code)], None)
        live &= ~broken
        t_start = np.where(lanes.phase == RECORDING, lanes.t_start, 0.0)
        for name, handler, cond in exp.FAILURES:
            hit = live & cond(s, params, t, t_start)
            if not hit.any():
                continue
            live &= ~hit
            if handler == "restart":
                again = hit & (lanes.attempt < exp.MAX_ATTEMPTS)
                finish(hit & ~again, STATUS_FAILED, name, None)
                idx = np.flatnonzero(again)
                if len(idx):
                    lanes.attempt[idx] += 1
                    for pname, sd in exp.PERTURB.items():
                        lane_params[pname][idx] = all_params[pname][lanes.param[idx]] + rng.normal(
                            0.0, sd, len(idx)
                        )
                    _restart(idx)
            else:
                finish(hit, STATUS_ABORTED, name, None)
        waiting = live & (lanes.phase == SETUP) & (lanes.step >= 1)
        started = waiting & exp.start(s, params, t, t_start)
        if started.any():
            lanes.phase[started] = RECORDING
            lanes.t_start[started] = t[started]
            t_start = np.where(started, t, t_start)
        lanes.setup_cycles[waiting & ~started] += 1
        finish(
            waiting & ~started & (lanes.setup_cycles >= options.max_setup_steps),
            STATUS_ABORTED,
            "never_started",
            None,
        )
        rec = live & (lanes.phase == RECORDING)
        idx = np.flatnonzero(rec)
        if len(idx):
            row = np.empty((len(idx), 1 + len(raw_cols)))
            row[:, 0] = t[idx] - lanes.t_start[idx]
            for j, col in enumerate(raw_cols):
                row[:, 1 + j] = getattr(s, col)[idx]
            lanes.buf[idx, lanes.ptr[idx]] = row
            lanes.ptr[idx] += 1
        ended = rec & exp.end(s, params, t, t_start)
        plan_done = rec & ~ended & (lanes.step >= len(leaves)) & (leaves[-1].op == "wait")
        if ended.any():
            finish(ended, STATUS_SUCCEEDED, None, exp.informative(s, params, t, t_start))
        if plan_done.any():
            finish(plan_done, STATUS_ABORTED, "plan_finished", None)
        finish(
            rec & ~ended & ~plan_done & (lanes.ptr >= options.max_episode_steps),
            STATUS_ABORTED,
            "too_long",
            None,
        )
        idle = lanes.phase == IDLE
        if idle.any() and next_job < len(queue):
            assign(idle)
        if progress is not None:
            progress(out.count, out.robot_steps)
    batch = out.batch()
    abstract_episodes(compiled, batch)
    return batch


class _Collector:
    """Accumulates finished episodes, then lays them out column-wise in declared units."""

    def __init__(
        self, ir: ProjectIR, experience_class: str, params: list[str], raw_cols: list[str]
    ) -> None:
        self.ir = ir
        self.experience_class = experience_class
        self.params = params
        self.raw_cols = raw_cols
        self.rows: list[tuple[int, dict[str, float], str, str | None, int, bool, FloatArray]] = []
        self.robot_steps = 0

    @property
    def count(self) -> int:
        return len(self.rows)

    def add(
        self,
        param_index: int,
        params: dict[str, float],
        status: str,
        failure: str | None,
        attempts: int,
        informative: bool,
        steps: FloatArray,
    ) -> None:
        self.rows.append((param_index, params, status, failure, attempts, informative, steps))

    def batch(self) -> EpisodeBatch:
        rows = sorted(self.rows, key=lambda r: r[0])  # storage order: the distribution's
        cls = self.ir.experience_class(self.experience_class)
        dist_params = {
            p.name: p for d in self.ir.distributions if d.of == cls.parameters for p in d.parameters
        }
        factors = {v.name: v.si_factor for v in self.ir.variables}
        episodes: dict[str, Any] = {
            "param_index": np.array([r[0] for r in rows], np.int64),
            **{
                f"param_{n}": np.array([r[1][n] / dist_params[n].si_factor for r in rows])
                for n in self.params
            },
            "status": [r[2] for r in rows],
            "failure": [r[3] for r in rows],
            "attempts": np.array([r[4] for r in rows], np.int32),
            "informative": np.array([r[5] and r[2] == STATUS_SUCCEEDED for r in rows], np.bool_),
            "n_steps": np.array([len(r[6]) for r in rows], np.int32),
            "duration": np.array([float(r[6][-1, 0]) if len(r[6]) else 0.0 for r in rows]),
        }
        steps = [r[6] for r in rows]
        lengths = np.array([len(x) for x in steps], np.int64)
        stacked = np.concatenate(steps) if steps else np.empty((0, 1 + len(self.raw_cols)))
        raw: dict[str, Any] = {
            "episode": np.repeat(np.arange(len(rows), dtype=np.int64), lengths),
            "step": np.concatenate([np.arange(n, dtype=np.int32) for n in lengths])
            if len(rows)
            else np.empty(0, np.int32),
            "t": stacked[:, 0],
            **{c: stacked[:, 1 + j] / factors[c] for j, c in enumerate(self.raw_cols)},
        }
        return EpisodeBatch(self.experience_class, episodes, raw, {}, self.robot_steps)


def abstract_episodes(compiled: Compiled, batch: EpisodeBatch) -> None:
    """Compute every abstraction of the batch's informative episodes (in place)."""
    ir = compiled.ir
    exp = compiled.module(f"experience_{batch.experience_class}")
    state_mod = compiled.module("state")
    keep = (
        batch.episodes["informative"][batch.raw["episode"]]
        if batch.n_episodes
        else np.zeros(0, np.bool_)
    )
    episode = batch.raw["episode"][keep]
    step = batch.raw["step"][keep]
    factors = {v.name: v.si_factor for v in ir.variables}
    values = {c: np.asarray(batch.raw[c][keep]) * factors[c] for c in ir.raw_columns}
    # Variables outside the vectors are not recorded; they read as NaN in abstractions.
    for v in ir.variables:
        values.setdefault(v.name, np.full(len(episode), np.nan))
    s = state_mod.state_from_mapping(values)
    first = np.flatnonzero(step == 0)
    pos = np.searchsorted(first, np.arange(len(episode)), side="right") - 1
    s0 = state_mod.state_from_mapping(
        {k: v[first][pos] if len(first) else v for k, v in values.items()}
    )
    t = np.asarray(batch.raw["t"][keep], np.float64)
    zero = np.zeros_like(t)
    for name, fn in exp.ABSTRACTIONS.items():
        cols = fn(s, s0, t, zero)
        batch.abstract[name] = {
            "episode": episode,
            "step": step,
            **{k: np.asarray(v) for k, v in cols.items()},
        }
