"""The monitor (critic) of active collection, wrapped around the performance element.

After every simulated cycle the monitor, in this order: ends the attempts of lanes the
simulator failed; checks the experience class's failure conditions on recording lanes,
records the step where one holds (the attempt's last) and applies their handlers
(`restart` from a perturbed start, up to the class's number of attempts, or `abort`);
starts lanes whose setup is done and whose start condition holds (aborting those that
wait too long as 'never_started'); records the recording lanes; ends those whose end
condition holds (succeeded), whose plan has ended first ('plan_finished') or that record
too long ('too_long').
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.plan_package import ExperienceModule
from rpllearn.runtime.lanes import RECORDING, SETUP, LaneScheduler
from rpllearn.runtime.plan import PlanInterpreter
from rpllearn.runtime.recorder import (
    STATUS_ABORTED,
    STATUS_FAILED,
    STATUS_SUCCEEDED,
    Recorder,
)
from rpllearn.sim import FAILURE_REASONS, clock_rate

__all__ = ["Monitor"]

BoolArray = NDArray[np.bool_]


class Monitor:
    """The critic of one experience class (a generated `experience_*` module)."""

    def __init__(
        self,
        exp: ExperienceModule,
        plan: PlanInterpreter,
        out: Recorder,
        raw_cols: list[str],
        max_setup_steps: int,
        max_episode_steps: int,
        control_cycle: float,
    ) -> None:
        self.exp = exp
        self.plan = plan
        self.out = out
        self.raw_cols = raw_cols
        self.max_setup_steps = max_setup_steps
        self.max_episode_steps = max_episode_steps
        # The episode's clock counts its cycles as the simulator's does (`clock_rate`).
        self.cycle = control_cycle
        self.rate = clock_rate(control_cycle)

    def check(self, sched: LaneScheduler, active: BoolArray, s: Any, params: Any) -> None:
        """One cycle of the monitor over the lanes that were `active` in it, in state `s`."""
        sim = sched.sim
        live = active.copy()
        broken = live & sim.failed
        for code in np.unique(sim.failure[broken]) if broken.any() else ():
            failure = FAILURE_REASONS[int(code)]
            sched.finish(broken & (sim.failure == code), STATUS_FAILED, failure, None)
        live &= ~broken
        t = self._clock(sched)
        t_start = np.zeros_like(t)
        live = self._failures(sched, live, s, params, t, t_start)
        t = self._start(sched, live, s, params, t, t_start)
        self._record_and_end(sched, live, s, params, t, t_start)

    def _clock(self, sched: LaneScheduler) -> NDArray[np.float64]:
        """The time the conditions read: a recording lane's since its episode started (so
        `t_start` is 0), the cycles recorded over the control rate, as a log writes it;
        another lane's since its reset."""
        lanes = sched.lanes
        episode = lanes.ptr / self.rate if self.rate else lanes.ptr * self.cycle
        return np.where(lanes.phase == RECORDING, episode, sched.sim.t)

    def _failures(
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t: Any, t_start: Any
    ) -> BoolArray:
        """Failure conditions are about the episode: they apply once it has started (a lane
        that never reaches its start is aborted as 'never_started'). Returns the lanes
        still live."""
        exp, lanes = self.exp, sched.lanes
        for name, handler, cond in exp.FAILURES:
            hit = live & (lanes.phase == RECORDING) & cond(s, params, t, t_start)
            if not hit.any():
                continue
            live = live & ~hit
            # The cycle a failure holds is the episode's last, recorded as an end is (and as
            # the passive critic finds it in a recorded stream).
            self._record(sched, np.flatnonzero(hit), s, t)
            if handler == "restart":
                again = hit & (lanes.attempt < exp.MAX_ATTEMPTS)
                sched.finish(hit & ~again, STATUS_FAILED, name, None)
                idx = np.flatnonzero(again)
                if len(idx):
                    sched.retry(idx, exp.PERTURB)
            else:
                sched.finish(hit, STATUS_ABORTED, name, None)
        return live

    def _start(
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t: Any, t_start: Any
    ) -> Any:
        """Lanes past their first step whose start condition holds begin recording.
        Returns the clock, at 0 for the lanes just started."""
        lanes = sched.lanes
        waiting = live & (lanes.phase == SETUP) & (lanes.step >= 1)
        started = waiting & self.exp.start(s, params, t, t_start) if waiting.any() else waiting
        if started.any():
            lanes.phase[started] = RECORDING
            t = np.where(started, 0.0, t)
        lanes.setup_cycles[waiting & ~started] += 1
        sched.finish(
            waiting & ~started & (lanes.setup_cycles >= self.max_setup_steps),
            STATUS_ABORTED,
            "never_started",
            None,
        )
        return t

    def _record_and_end(
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t: Any, t_start: Any
    ) -> None:
        exp, lanes = self.exp, sched.lanes
        rec = live & (lanes.phase == RECORDING)
        self._record(sched, np.flatnonzero(rec), s, t)
        ended = rec & exp.end(s, params, t, t_start)
        plan_done = rec & ~ended & self.plan.done(lanes.step)
        if ended.any():
            sched.finish(ended, STATUS_SUCCEEDED, None, exp.informative(s, params, t, t_start))
        if plan_done.any():
            sched.finish(plan_done, STATUS_ABORTED, "plan_finished", None)
        sched.finish(
            rec & ~ended & ~plan_done & (lanes.ptr >= self.max_episode_steps),
            STATUS_ABORTED,
            "too_long",
            None,
        )

    def _record(self, sched: LaneScheduler, idx: NDArray[np.int64], s: Any, t: Any) -> None:
        """Record this cycle's step of the recording lanes `idx` at their episode's time."""
        if not len(idx):
            return
        lanes = sched.lanes
        elapsed = t[idx]
        self.out.record(
            lanes.attempt_id[idx],
            lanes.ptr[idx],
            elapsed,
            [getattr(s, col)[idx] for col in self.raw_cols],
        )
        lanes.elapsed[idx] = elapsed
        lanes.ptr[idx] += 1
