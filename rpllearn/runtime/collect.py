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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import EpisodeBatch
from rpllearn.errors import SimError
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.runtime.generator import Shard, parameterizations
from rpllearn.runtime.steering import drive_to_pose
from rpllearn.sim.pioneer import FAILURE_REASONS, Percept, PioneerSim

__all__ = [
    "CollectOptions",
    "EpisodeBatch",
    "abstract_episodes",
    "collect_shard",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SETUP, RECORDING, IDLE = 0, 1, 2
BALL_ROLES = ("ball_x", "ball_y", "ball_vx", "ball_vy")  # a go_to may place the ball too
_COMPACT_MIN_LANES = 64  # below this many lanes, idle lanes are cheaper than compacting
STATUS_SUCCEEDED, STATUS_ABORTED, STATUS_FAILED = "succeeded", "aborted", "failed"


@dataclass(frozen=True)
class CollectOptions:
    """Knobs of active collection."""

    lanes: int = 4096  # robots simulated at once
    max_episode_steps: int = 2000  # cycles an episode may record before it is aborted
    max_setup_steps: int = 2000  # cycles a lane may wait for the start condition


class _Lanes:
    """Per-lane bookkeeping of the performance element and the monitor."""

    def __init__(self, n: int) -> None:
        self.param = np.full(n, -1, np.int64)  # index into the distribution, -1 idle
        self.attempt = np.zeros(n, np.int64)
        self.attempt_id = np.full(n, -1, np.int64)  # unique per (re)start within the shard
        self.phase = np.full(n, IDLE, np.int8)
        self.step = np.zeros(n, np.int64)  # plan leaf pointer
        self.wait_until = np.full(n, np.nan)
        self.t_start = np.zeros(n)
        self.setup_cycles = np.zeros(n, np.int64)
        self.ptr = np.zeros(n, np.int64)  # cycles recorded by the current attempt
        self.elapsed = np.zeros(n)  # time of its last recorded cycle since the start
        self.settled = np.zeros(n, np.int64)  # cycles a go_to routine has been at its pose

    def select(self, idx: NDArray[np.int64]) -> None:
        """Keep the lanes `idx` only (see `PioneerSim.select`)."""
        for name, value in vars(self).items():
            setattr(self, name, value[idx])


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
    *,
    abstract: bool = True,
) -> EpisodeBatch:
    """Collect the episodes of one shard; deterministic for the shard's seed.

    With `abstract=False` the abstract experiences are left to the caller
    (`abstract_episodes`), who may compute them while the raw ones are being stored.
    """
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
        if leaf.op == "go_to" and leaf.via not in ("teleport", "routine"):
            raise SimError(f"go_to via '{leaf.via}' is not supported by the simulator runtime")
    # A go_to by routine drives from the last percept; before the first cycle, the truth.
    percept = sim.truth()
    waits_for_state = any(leaf.until is not None for leaf in leaves)
    # A plan whose last step ends (a wait, or a drive until) ends the episode with it; a
    # plain drive holds its commands until the critic ends the episode.
    plan_ends = leaves[-1].op == "wait" or leaves[-1].until is not None
    raw_cols = list(ir.raw_columns)
    lanes = _Lanes(n_lanes)
    attempts_started = 0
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
        nonlocal attempts_started
        lanes.attempt_id[idx] = attempts_started + np.arange(len(idx))
        attempts_started += len(idx)
        m = np.zeros(n_lanes, np.bool_)
        m[idx] = True
        lanes.phase[idx] = SETUP
        lanes.step[idx] = 0
        lanes.wait_until[idx] = np.nan
        lanes.t_start[idx] = 0.0
        lanes.setup_cycles[idx] = 0
        lanes.settled[idx] = 0
        lanes.ptr[idx] = 0
        lanes.elapsed[idx] = 0.0
        for v in commands.values():
            v[idx] = 0.0
        sim.reset(m, sim.x, sim.y, sim.theta)

    def finish(
        mask: BoolArray, status: str, failure: str | None, informative: BoolArray | None
    ) -> None:
        idx = np.flatnonzero(mask)
        if len(idx):
            out.add(
                lanes.attempt_id[idx],
                lanes.param[idx],
                {k: lane_params[k][idx] for k in names},
                status,
                failure,
                lanes.attempt[idx],
                informative[idx] if informative is not None else np.zeros(len(idx), np.bool_),
                np.where(lanes.ptr[idx] > 0, lanes.elapsed[idx], 0.0),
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
            # `until` conditions read the state as last perceived
            plan_state = binding.state(percept, commands) if waits_for_state else None
            for k, leaf in enumerate(leaves):
                at = active & (lanes.step == k)
                if not at.any():
                    continue
                if leaf.op == "go_to" and leaf.via == "routine":
                    still = _drive_to_pose(binding, leaf, params, percept, at, commands)
                    # Done once at rest at the pose for longer than the command latency:
                    # a turn commanded just before is still on its way to the wheels.
                    lanes.settled[at] = np.where(still[at], lanes.settled[at] + 1, 0)
                    done = at & (lanes.settled > sim.params.latency_cycles)
                    lanes.settled[done] = 0
                    lanes.step[done] += 1
                elif leaf.op == "go_to":
                    pose = {binding.observed[var]: fn(params) for var, fn in leaf.bindings}
                    ball = {r: pose[r] for r in BALL_ROLES if r in pose}
                    sim.teleport(
                        at,
                        pose.get("x", sim.x),
                        pose.get("y", sim.y),
                        pose.get("theta", sim.theta),
                        **ball,
                    )
                    lanes.step[at] += 1
                elif leaf.op == "drive":
                    for var, fn in leaf.bindings:
                        commands[var][at] = fn(params)[at]
                    if leaf.until is None:
                        lanes.step[at] += 1
                    else:  # the commands hold until the condition holds
                        lanes.step[at & leaf.until(plan_state, params, sim.t)] += 1
                elif leaf.op == "wait":
                    done = np.zeros(n_lanes, np.bool_)
                    if leaf.duration is not None:
                        fresh = at & np.isnan(lanes.wait_until)
                        lanes.wait_until[fresh] = sim.t[fresh] + leaf.duration(params)[fresh]
                        done = at & (sim.t >= lanes.wait_until)
                    if leaf.until is not None:
                        done |= at & leaf.until(plan_state, params, sim.t)
                    lanes.wait_until[done] = np.nan
                    lanes.step[done] += 1
                else:
                    raise SimError(f"unknown plan step '{leaf.op}'")
        binding.step(sim, commands, active)
        cycles += 1
        out.robot_steps += int(active.sum())
        percept = sim.observe()
        s = binding.state(percept, commands)
        t = sim.t

        # The monitor (critic): failures first, then start, recording and end.
        live = active.copy()
        broken = live & sim.failed
        for code in np.unique(sim.failure[broken]) if broken.any() else ():
            finish(broken & (sim.failure == code), STATUS_FAILED, FAILURE_REASONS[int(code)], None)
        live &= ~broken
        t_start = np.where(lanes.phase == RECORDING, lanes.t_start, 0.0)
        # Failure conditions are about the episode: they apply once it has started (a lane
        # that never reaches its start is aborted as 'never_started').
        for name, handler, cond in exp.FAILURES:
            hit = live & (lanes.phase == RECORDING) & cond(s, params, t, t_start)
            if not hit.any():
                continue
            live &= ~hit
            if handler == "restart":
                again = hit & (lanes.attempt < exp.MAX_ATTEMPTS)
                finish(hit & ~again, STATUS_FAILED, name, None)
                idx = np.flatnonzero(again)
                if len(idx):
                    lanes.attempt[idx] += 1
                    offsets = _perturbations(
                        shard.seed, lanes.param[idx], lanes.attempt[idx], exp.PERTURB
                    )
                    for pname, offset in offsets.items():
                        lane_params[pname][idx] = all_params[pname][lanes.param[idx]] + offset
                    _restart(idx)
            else:
                finish(hit, STATUS_ABORTED, name, None)
        waiting = live & (lanes.phase == SETUP) & (lanes.step >= 1)
        started = waiting & exp.start(s, params, t, t_start) if waiting.any() else waiting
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
            elapsed = t[idx] - lanes.t_start[idx]
            out.record(
                lanes.attempt_id[idx],
                lanes.ptr[idx],
                elapsed,
                [getattr(s, col)[idx] for col in raw_cols],
            )
            lanes.elapsed[idx] = elapsed
            lanes.ptr[idx] += 1
        ended = rec & exp.end(s, params, t, t_start)
        plan_done = rec & ~ended & (lanes.step >= len(leaves)) & plan_ends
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
        elif n_lanes >= 2 * _COMPACT_MIN_LANES and next_job >= len(queue):
            # Nothing left to refill with: once half the lanes are idle, stop simulating them.
            alive = np.flatnonzero(~idle)
            if 0 < len(alive) <= n_lanes // 2:
                sim.select(alive)
                lanes.select(alive)
                for per_lane in (lane_params, commands):
                    for key in per_lane:
                        per_lane[key] = per_lane[key][alive]
                percept = Percept(*(None if a is None else a[alive] for a in percept))
                n_lanes = len(alive)
        if progress is not None:
            progress(out.count, out.robot_steps)
    batch = out.batch()
    if abstract:
        abstract_episodes(compiled, batch)
    return batch


def _perturbations(
    seed: int,
    params: NDArray[np.int64],
    attempts: NDArray[np.int64],
    sds: dict[str, float],
) -> dict[str, FloatArray]:
    """The perturbed start of a restarted attempt: drawn from the run seed, the
    parameterization and the attempt alone, so that it does not depend on which lanes
    restart together (nor on the shard size)."""
    out = {name: np.empty(len(params)) for name in sds}
    for i, (p, a) in enumerate(zip(params.tolist(), attempts.tolist(), strict=True)):
        gen = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2**31, p, a)))
        draws = gen.standard_normal(len(sds))
        for (name, sd), z in zip(sds.items(), draws, strict=True):
            out[name][i] = sd * z
    return out


def _drive_to_pose(
    binding: Binding,
    leaf: Any,
    params: Any,
    percept: Percept,
    at: BoolArray,
    commands: dict[str, FloatArray],
) -> BoolArray:
    """One cycle of the go_to routine on the lanes `at`; returns the lanes at the pose, at
    rest."""
    pose = {binding.observed[var]: fn(params) for var, fn in leaf.bindings}
    c_v, c_w, still = drive_to_pose(
        percept.x,
        percept.y,
        percept.theta,
        percept.v,
        percept.omega,
        pose.get("x", percept.x),
        pose.get("y", percept.y),
        pose.get("theta", percept.theta),
        tolerance=leaf.tolerance,
    )
    commands[binding.command_var["cmd_v"]][at] = c_v[at]
    commands[binding.command_var["cmd_omega"]][at] = c_w[at]
    done: BoolArray = at & still
    return done


class _Collector:
    """Accumulates recorded cycles and finished episodes, then lays them out column-wise.

    Recording appends one block per column and cycle, keyed by the lane's attempt id and
    the cycle's step within the attempt; a finished episode names its attempt. Rows stay
    in recording order (the store orders nothing: every read orders explicitly); rows of
    restarted attempts are dropped at the end.
    """

    def __init__(
        self, ir: ProjectIR, experience_class: str, params: list[str], raw_cols: list[str]
    ) -> None:
        self.ir = ir
        self.experience_class = experience_class
        self.params = params
        self.raw_cols = raw_cols
        self.rec_ids: list[NDArray[np.int64]] = []
        self.rec_step: list[NDArray[np.int64]] = []
        self.rec_t: list[FloatArray] = []
        self.rec_cols: list[list[FloatArray]] = [[] for _ in raw_cols]
        self.ep: dict[str, list[Any]] = {
            k: [] for k in ("attempt_id", "param", "attempts", "informative", "duration")
        }
        self.ep_status: list[tuple[str, str | None, int]] = []
        self.ep_params: dict[str, list[FloatArray]] = {n: [] for n in params}
        self.count = 0
        self.robot_steps = 0

    def record(
        self,
        attempt_ids: NDArray[np.int64],
        steps: NDArray[np.int64],
        elapsed: FloatArray,
        values: list[FloatArray],
    ) -> None:
        """One cycle of the recording lanes: fresh arrays (fancy-indexed), kept as given."""
        self.rec_ids.append(attempt_ids)
        self.rec_step.append(steps)
        self.rec_t.append(elapsed)
        for parts, v in zip(self.rec_cols, values, strict=True):
            parts.append(v)

    def add(
        self,
        attempt_ids: NDArray[np.int64],
        param_index: NDArray[np.int64],
        params: dict[str, FloatArray],
        status: str,
        failure: str | None,
        attempts: NDArray[np.int64],
        informative: BoolArray,
        duration: FloatArray,
    ) -> None:
        n = len(attempt_ids)
        self.ep["attempt_id"].append(attempt_ids)
        self.ep["param"].append(param_index)
        self.ep["attempts"].append(attempts)
        self.ep["informative"].append(
            np.asarray(informative, np.bool_) & (status == STATUS_SUCCEEDED)
        )
        self.ep["duration"].append(duration)
        self.ep_status.append((status, failure, n))
        for k, v in params.items():
            self.ep_params[k].append(v)
        self.count += n

    def batch(self) -> EpisodeBatch:
        """The batch, in declared units."""
        cls = self.ir.experience_class(self.experience_class)
        dist_params = {
            p.name: p for d in self.ir.distributions if d.of == cls.parameters for p in d.parameters
        }
        factors = {v.name: v.si_factor for v in self.ir.variables}

        def cat(parts: list[Any], dtype: Any) -> NDArray[Any]:
            return np.concatenate(parts).astype(dtype, copy=False) if parts else np.empty(0, dtype)

        attempt = cat(self.ep["attempt_id"], np.int64)
        param = cat(self.ep["param"], np.int64)
        order = np.argsort(param, kind="stable")  # episodes in the distribution's order
        attempt = attempt[order]
        status = [st for st, _, n in self.ep_status for _ in range(n)]
        failure = [f for _, f, n in self.ep_status for _ in range(n)]
        ids = cat(self.rec_ids, np.int64)
        # Episode row of every recorded cycle (-1 for cycles of restarted attempts).
        lookup = np.full(max(int(ids.max(initial=-1)), int(attempt.max(initial=-1))) + 1, -1)
        lookup[attempt] = np.arange(len(attempt))
        episode = lookup[ids] if len(ids) else np.empty(0, np.int64)
        kept = episode >= 0
        everything = bool(kept.all())

        def column(parts: list[Any], dtype: Any) -> NDArray[Any]:
            whole = cat(parts, dtype)
            return whole if everything else whole[kept]

        if not everything:
            episode = episode[kept]
        si = {
            c: column(parts, np.float64)
            for c, parts in zip(self.raw_cols, self.rec_cols, strict=True)
        }
        episodes: dict[str, Any] = {
            "param_index": param[order],
            **{
                f"param_{n}": cat(self.ep_params[n], np.float64)[order] / dist_params[n].si_factor
                for n in self.params
            },
            "status": [status[i] for i in order],
            "failure": [failure[i] for i in order],
            "attempts": cat(self.ep["attempts"], np.int32)[order],
            "informative": cat(self.ep["informative"], np.bool_)[order],
            "n_steps": np.bincount(episode, minlength=len(attempt)).astype(np.int32),
            "duration": cat(self.ep["duration"], np.float64)[order],
        }
        raw: dict[str, Any] = {
            "episode": episode,
            "step": column(self.rec_step, np.int32),
            "t": column(self.rec_t, np.float64),
            **{c: v if factors[c] == 1.0 else v / factors[c] for c, v in si.items()},
        }
        return EpisodeBatch(self.experience_class, episodes, raw, {}, self.robot_steps)


def abstract_episodes(compiled: Compiled, batch: EpisodeBatch) -> None:
    """Compute every abstraction of the batch's informative episodes (in place).

    Rows may come in any order. The abstraction reads the values as stored (in declared
    units), so a stored or exported episode abstracts to exactly the same rows.
    """
    ir = compiled.ir
    exp = compiled.module(f"experience_{batch.experience_class}")
    state_mod = compiled.module("state")
    informative = batch.episodes["informative"] if batch.n_episodes else np.zeros(0, np.bool_)
    every = bool(informative.all())
    keep = None if every else informative[batch.raw["episode"]]

    def kept(v: NDArray[Any]) -> NDArray[Any]:
        return v if keep is None else v[keep]

    episode = kept(batch.raw["episode"])
    step = kept(batch.raw["step"])
    factors = {v.name: v.si_factor for v in ir.variables}
    values = {
        c: kept(batch.raw[c]) if factors[c] == 1.0 else kept(batch.raw[c]) * factors[c]
        for c in ir.raw_columns
    }
    # Variables outside the vectors are not recorded; they read as NaN in abstractions.
    for v in ir.variables:
        if v.name not in values:
            values[v.name] = np.full(len(episode), np.nan)
    s = state_mod.state_from_mapping(values)
    # The initial state of every row: the values at its episode's step 0. Only variables
    # some expression reads as initial(...) are gathered; the others are never read.
    first = np.flatnonzero(step == 0)
    first_row = np.zeros(max(batch.n_episodes, 1), np.int64)
    first_row[episode[first]] = first
    src = first_row[episode]
    used = ir.initial_names
    s0 = state_mod.state_from_mapping({k: v[src] if k in used else v for k, v in values.items()})
    sf = s
    if ir.final_names:
        # The final state of every row: the values at its episode's last step.
        last_step = np.full(max(batch.n_episodes, 1), -1, np.int64)
        np.maximum.at(last_step, episode, step)
        is_last = step == last_step[episode]
        last_row = np.zeros(max(batch.n_episodes, 1), np.int64)
        last_row[episode[is_last]] = np.flatnonzero(is_last)
        end = last_row[episode]
        final = {k: v[end] if k in ir.final_names else v for k, v in values.items()}
        sf = state_mod.state_from_mapping(final)
    t = np.asarray(kept(batch.raw["t"]), np.float64)
    zero = np.zeros_like(t)
    # Every abstraction of a class shares its feature language: compute the features once.
    features = getattr(
        compiled.module("features"), compiled.ir.experience_class(batch.experience_class).language
    )(s, s0, t, zero, sf)
    for name, fn in exp.ABSTRACTIONS.items():
        cols = fn(s, s0, t, zero, features, sf)
        batch.abstract[name] = {
            "episode": episode,
            "step": step,
            **{k: np.asarray(v) for k, v in cols.items()},
        }
