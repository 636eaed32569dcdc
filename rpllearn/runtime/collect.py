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

import numpy as np

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import EpisodeBatch
from rpllearn.defaults import LANES, MAX_EPISODE_STEPS, MAX_SETUP_STEPS
from rpllearn.runtime.abstraction import abstract_episodes
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.runtime.generator import Shard, parameterizations
from rpllearn.runtime.lanes import LaneScheduler
from rpllearn.runtime.monitor import Monitor
from rpllearn.runtime.plan import PlanInterpreter
from rpllearn.runtime.recorder import Recorder
from rpllearn.sim.pioneer import PioneerSim

__all__ = [
    "CollectOptions",
    "EpisodeBatch",
    "ShardJob",
    "abstract_episodes",
    "collect_shard",
]


@dataclass(frozen=True)
class CollectOptions:
    """Knobs of active collection."""

    lanes: int = LANES  # robots simulated at once
    max_episode_steps: int = MAX_EPISODE_STEPS  # cycles an episode may record (too_long)
    max_setup_steps: int = MAX_SETUP_STEPS  # cycles it may wait to start (never_started)


@dataclass(frozen=True)
class ShardJob:
    """What every shard of a collection is collected with."""

    compiled: Compiled
    experience_class: str
    distribution: str
    options: CollectOptions = CollectOptions()

    def collect(self, shard: Shard) -> EpisodeBatch:
        """The shard's episodes (`collect_shard`)."""
        return collect_shard(
            self.compiled, self.experience_class, self.distribution, shard, self.options
        )


def collect_shard(
    compiled: Compiled,
    experience_class: str,
    distribution: str,
    shard: Shard,
    options: CollectOptions = CollectOptions(),
    progress: Callable[[int, int], None] | None = None,
) -> EpisodeBatch:
    """Collect the episodes of one shard; deterministic for the shard's seed.

    The batch holds the raw experiences; the database computes the abstract ones from
    them (`rpllearn.compiler.views`; `abstract_episodes` computes the same rows in numpy).
    """
    ir = compiled.ir
    exp = compiled.experience(experience_class)
    binding = Binding(ir, compiled.state())
    shard_params = parameterizations(compiled, experience_class, distribution, *shard.range)
    queue = range(shard.start, shard.stop)
    sim = PioneerSim(max(1, min(options.lanes, len(queue))), pioneer_params(ir), shard.rng())
    plan = PlanInterpreter(exp.PLAN, binding)
    raw_cols = list(ir.raw_columns)
    out = Recorder(ir, experience_class, list(exp.PARAMETERS), raw_cols)
    sched = LaneScheduler(sim, queue, shard_params, binding.commanded, out, shard.seed)
    monitor = Monitor(
        exp,
        plan,
        out,
        raw_cols,
        options.max_setup_steps,
        options.max_episode_steps,
        sim.params.control_cycle,
    )
    # A go_to by routine drives from the last percept; before the first cycle, the truth.
    percept = sim.truth()
    sched.assign(np.ones(sim.n_lanes, np.bool_))
    while (active := sched.active()).any():
        params = exp.params_from_mapping(sched.params)
        plan.advance(sched, params, percept)
        binding.step(sim, sched.commands, active)
        out.robot_steps += int(active.sum())
        percept = sim.observe()
        monitor.check(sched, active, binding.state(percept, sched.commands), params)
        percept = sched.refill(percept)
        if progress is not None:
            progress(out.count, out.robot_steps)
    return out.batch()
