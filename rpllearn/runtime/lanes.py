"""The lane scheduler of active collection: which parameterization each lane runs.

A shard's parameterizations queue up for a fixed number of simulator lanes. A lane runs one
attempt of one parameterization at a time: set up (`SETUP`), then recording (`RECORDING`),
until the monitor finishes it (`IDLE`); an idle lane is refilled from the queue, a failed
attempt with a `restart` handler runs again from a perturbed start, and once nothing is left
to refill with, lanes that idle are dropped from the simulator.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from rpllearn.runtime.recorder import Recorder
from rpllearn.sim import Percept, PioneerSim

__all__ = ["IDLE", "RECORDING", "SETUP", "LaneScheduler", "Lanes", "perturbations"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

SETUP, RECORDING, IDLE = 0, 1, 2
_COMPACT_MIN_LANES = 64  # below this many lanes, idle lanes are cheaper than compacting


class Lanes:
    """Per-lane bookkeeping of the performance element and the monitor."""

    def __init__(self, n: int) -> None:
        self.param = np.full(n, -1, np.int64)  # index into the distribution, -1 idle
        self.job = np.zeros(n, np.int64)  # its position in the queue
        self.attempt = np.zeros(n, np.int64)
        self.attempt_id = np.full(n, -1, np.int64)  # unique per (re)start within the shard
        self.phase = np.full(n, IDLE, np.int8)
        self.step = np.zeros(n, np.int64)  # plan leaf pointer
        self.wait_until = np.full(n, np.nan)
        self.setup_cycles = np.zeros(n, np.int64)
        self.ptr = np.zeros(n, np.int64)  # cycles recorded by the current attempt
        self.elapsed = np.zeros(n)  # time of its last recorded cycle since the start
        self.settled = np.zeros(n, np.int64)  # cycles a go_to routine has been at its pose

    def select(self, idx: NDArray[np.int64]) -> None:
        """Keep the lanes `idx` only (see `PioneerSim.select`)."""
        for name, value in vars(self).items():
            setattr(self, name, value[idx])


class LaneScheduler:
    """The lanes of a shard, the parameterizations and commands of each, the queue.

    `queue` holds the distribution indices of the parameterizations to run, in order;
    `queue_params` their values (SI), one array per parameter aligned with the queue, so
    that a shard holds its own parameterizations only.
    """

    def __init__(
        self,
        sim: PioneerSim,
        queue: Sequence[int],
        queue_params: Mapping[str, FloatArray],
        commanded: Iterable[str],
        out: Recorder,
        seed: int,
    ) -> None:
        n = sim.n_lanes
        self.sim = sim
        self.queue = queue
        self.queue_params = queue_params
        self.names = list(queue_params)
        self.out = out
        self.seed = seed
        self.lanes = Lanes(n)
        #: per lane, the parameter values of its attempt (perturbed on a restart), SI
        self.params: dict[str, FloatArray] = {k: np.zeros(n) for k in self.names}
        #: per lane, the commands in force, SI
        self.commands: dict[str, FloatArray] = {v: np.zeros(n) for v in commanded}
        self.next_job = 0
        self._attempts = 0

    @property
    def n_lanes(self) -> int:
        return self.sim.n_lanes

    def active(self) -> BoolArray:
        """Lanes running an attempt."""
        out: BoolArray = self.lanes.phase != IDLE
        return out

    def assign(self, mask: BoolArray) -> None:
        """Give idle lanes the next parameterizations of the queue."""
        lanes = self.lanes
        idx = np.flatnonzero(mask)
        take = idx[: max(0, len(self.queue) - self.next_job)]
        positions = np.arange(self.next_job, self.next_job + len(take), dtype=np.int64)
        jobs = np.asarray(self.queue[self.next_job : self.next_job + len(take)], np.int64)
        self.next_job += len(take)
        lanes.param[take] = jobs
        lanes.job[take] = positions
        lanes.attempt[take] = 1
        for n in self.names:
            self.params[n][take] = self.queue_params[n][positions]
        self.restart(take)

    def restart(self, idx: NDArray[np.int64]) -> None:
        """Start a new attempt on the lanes `idx`: set up from the plan's first step, at
        rest where they are."""
        lanes = self.lanes
        lanes.attempt_id[idx] = self._attempts + np.arange(len(idx))
        self._attempts += len(idx)
        m = np.zeros(self.n_lanes, np.bool_)
        m[idx] = True
        lanes.phase[idx] = SETUP
        lanes.step[idx] = 0
        lanes.wait_until[idx] = np.nan
        lanes.setup_cycles[idx] = 0
        lanes.settled[idx] = 0
        lanes.ptr[idx] = 0
        lanes.elapsed[idx] = 0.0
        for v in self.commands.values():
            v[idx] = 0.0
        sim = self.sim
        sim.reset(m, sim.x, sim.y, sim.theta)

    def retry(self, idx: NDArray[np.int64], perturb: Mapping[str, float]) -> None:
        """A failed attempt runs again, from a start perturbed by `perturb` (SI standard
        deviations per parameter)."""
        lanes = self.lanes
        lanes.attempt[idx] += 1
        offsets = perturbations(self.seed, lanes.param[idx], lanes.attempt[idx], perturb)
        for pname, offset in offsets.items():
            self.params[pname][idx] = self.queue_params[pname][lanes.job[idx]] + offset
        self.restart(idx)

    def finish(
        self, mask: BoolArray, status: str, failure: str | None, informative: BoolArray | None
    ) -> None:
        """The attempts of the masked lanes end with `status`; the lanes go idle."""
        lanes = self.lanes
        idx = np.flatnonzero(mask)
        if len(idx):
            self.out.add(
                lanes.attempt_id[idx],
                lanes.param[idx],
                {k: self.params[k][idx] for k in self.names},
                status,
                failure,
                lanes.attempt[idx],
                informative[idx] if informative is not None else np.zeros(len(idx), np.bool_),
                np.where(lanes.ptr[idx] > 0, lanes.elapsed[idx], 0.0),
            )
        lanes.phase[mask] = IDLE
        lanes.param[mask] = -1

    def refill(self, percept: Percept) -> Percept:
        """Refill idle lanes from the queue; once it is empty and half the lanes idle, stop
        simulating those. Returns the percept of the lanes kept."""
        idle = self.lanes.phase == IDLE
        n = self.n_lanes
        if idle.any() and self.next_job < len(self.queue):
            self.assign(idle)
        elif n >= 2 * _COMPACT_MIN_LANES and self.next_job >= len(self.queue):
            alive = np.flatnonzero(~idle)
            if 0 < len(alive) <= n // 2:
                self.sim.select(alive)
                self.lanes.select(alive)
                for per_lane in (self.params, self.commands):
                    for key in per_lane:
                        per_lane[key] = per_lane[key][alive]
                return Percept(*(None if a is None else a[alive] for a in percept))
        return percept


def perturbations(
    seed: int,
    params: NDArray[np.int64],
    attempts: NDArray[np.int64],
    sds: Mapping[str, float],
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
