"""The monitor (critic) of active collection, wrapped around the performance element.

After every simulated cycle the monitor, in this order: ends the attempts of lanes the
simulator failed; checks the experience class's failure conditions on recording lanes and
applies their handlers (`restart` from a perturbed start, up to the class's number of
attempts, or `abort`); starts lanes whose setup is done and whose start condition holds
(aborting those that wait too long as 'never_started'); records the recording lanes; ends
those whose end condition holds (succeeded), whose plan has ended first ('plan_finished')
or that record too long ('too_long').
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
from rpllearn.sim import FAILURE_REASONS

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
    ) -> None:
        self.exp = exp
        self.plan = plan
        self.out = out
        self.raw_cols = raw_cols
        self.max_setup_steps = max_setup_steps
        self.max_episode_steps = max_episode_steps

    def check(self, sched: LaneScheduler, active: BoolArray, s: Any, params: Any) -> None:
        """One cycle of the monitor over the lanes that were `active` in it, in state `s`."""
        sim, lanes = sched.sim, sched.lanes
        live = active.copy()
        broken = live & sim.failed
        for code in np.unique(sim.failure[broken]) if broken.any() else ():
            failure = FAILURE_REASONS[int(code)]
            sched.finish(broken & (sim.failure == code), STATUS_FAILED, failure, None)
        live &= ~broken
        t_start = np.where(lanes.phase == RECORDING, lanes.t_start, 0.0)
        live = self._failures(sched, live, s, params, t_start)
        t_start = self._start(sched, live, s, params, t_start)
        self._record_and_end(sched, live, s, params, t_start)

    def _failures(
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t_start: Any
    ) -> BoolArray:
        """Failure conditions are about the episode: they apply once it has started (a lane
        that never reaches its start is aborted as 'never_started'). Returns the lanes
        still live."""
        exp, lanes = self.exp, sched.lanes
        for name, handler, cond in exp.FAILURES:
            hit = live & (lanes.phase == RECORDING) & cond(s, params, sched.sim.t, t_start)
            if not hit.any():
                continue
            live = live & ~hit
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
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t_start: Any
    ) -> Any:
        """Lanes past their first step whose start condition holds begin recording.
        Returns the start times, those of the lanes just started included."""
        lanes, t = sched.lanes, sched.sim.t
        waiting = live & (lanes.phase == SETUP) & (lanes.step >= 1)
        started = waiting & self.exp.start(s, params, t, t_start) if waiting.any() else waiting
        if started.any():
            lanes.phase[started] = RECORDING
            lanes.t_start[started] = t[started]
            t_start = np.where(started, t, t_start)
        lanes.setup_cycles[waiting & ~started] += 1
        sched.finish(
            waiting & ~started & (lanes.setup_cycles >= self.max_setup_steps),
            STATUS_ABORTED,
            "never_started",
            None,
        )
        return t_start

    def _record_and_end(
        self, sched: LaneScheduler, live: BoolArray, s: Any, params: Any, t_start: Any
    ) -> None:
        exp, lanes, t = self.exp, sched.lanes, sched.sim.t
        rec = live & (lanes.phase == RECORDING)
        idx = np.flatnonzero(rec)
        if len(idx):
            elapsed = t[idx] - lanes.t_start[idx]
            self.out.record(
                lanes.attempt_id[idx],
                lanes.ptr[idx],
                elapsed,
                [getattr(s, col)[idx] for col in self.raw_cols],
            )
            lanes.elapsed[idx] = elapsed
            lanes.ptr[idx] += 1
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
