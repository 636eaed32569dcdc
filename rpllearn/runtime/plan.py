"""The performance element: a collect plan's steps, advanced lane by lane every cycle.

A plan is a sequence of leaves (`go_to`, `drive`, `wait`); each lane points at the leaf it
is at. A `go_to` by teleport places the robot (and the ball) at once, a `go_to` by routine
drives there and is done once at rest at the pose; a `drive` sets commands, held until its
`until` holds if it has one; a `wait` lasts its duration or until its condition holds.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import SimError
from rpllearn.planlib import Step
from rpllearn.runtime.binding import Binding
from rpllearn.runtime.lanes import LaneScheduler
from rpllearn.runtime.steering import drive_to_pose
from rpllearn.sim import Percept

__all__ = ["BALL_ROLES", "PlanInterpreter", "leaves"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

BALL_ROLES = ("ball_x", "ball_y", "ball_vx", "ball_vy")  # a go_to may place the ball too
GO_TO_VIA = ("teleport", "routine")  # the ways of reaching a pose the simulator runs


def leaves(step: Step) -> list[Step]:
    """The leaves of a plan (a generated `planlib.Step` tree), in execution order."""
    if step.op == "seq":
        return [leaf for child in step.children for leaf in leaves(child)]
    return [step]


#: How much earlier than its duration says a wait may end (s): far below a control cycle,
#: far above the round-off of a clock summed cycle by cycle.
WAIT_SLACK = 1e-9


class PlanInterpreter:
    """Runs a generated collect plan on the lanes of a scheduler."""

    def __init__(self, plan: Step, binding: Binding) -> None:
        self.leaves = leaves(plan)
        for leaf in self.leaves:
            if leaf.op == "go_to" and leaf.via not in GO_TO_VIA:
                raise SimError(f"go_to via '{leaf.via}' is not supported by the simulator runtime")
            if leaf.op not in ("go_to", "drive", "wait"):
                raise SimError(f"unknown plan step '{leaf.op}'")
        self.binding = binding
        #: whether some step reads the state (`until`), so the state is built each cycle
        self.waits_for_state = any(leaf.until is not None for leaf in self.leaves)
        #: a plan whose last step ends (a wait, or a drive until) ends the episode with it;
        #: a plain drive holds its commands until the critic ends the episode
        self.plan_ends = self.leaves[-1].op == "wait" or self.leaves[-1].until is not None

    def done(self, lanes_step: NDArray[np.int64]) -> BoolArray:
        """Lanes past the plan's last step, if the plan ends at all."""
        out: BoolArray = (lanes_step >= len(self.leaves)) & self.plan_ends
        return out

    def advance(self, sched: LaneScheduler, params: Any, percept: Percept) -> None:
        """One cycle of the plan on every active lane of `sched`.

        A plan expression may be non-finite for some parameterizations (sqrt of a
        negative, 1/0): the simulator fails those lanes with 'non-finite command', so numpy
        need not warn.
        """
        lanes, sim, commands = sched.lanes, sched.sim, sched.commands
        active = sched.active()
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            # `until` conditions read the state as last perceived
            state = self.binding.state(percept, commands) if self.waits_for_state else None
            for k, leaf in enumerate(self.leaves):
                at = active & (lanes.step == k)
                if not at.any():
                    continue
                if leaf.op == "go_to" and leaf.via == "routine":
                    still = self._drive_to_pose(leaf, params, percept, at, commands)
                    # Done once at rest at the pose for longer than the command latency:
                    # a turn commanded just before is still on its way to the wheels.
                    lanes.settled[at] = np.where(still[at], lanes.settled[at] + 1, 0)
                    done = at & (lanes.settled > sim.params.latency_cycles)
                    lanes.settled[done] = 0
                    lanes.step[done] += 1
                elif leaf.op == "go_to":
                    pose = {self.binding.observed[var]: fn(params) for var, fn in leaf.bindings}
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
                        lanes.step[at & leaf.until(state, params, sim.t)] += 1
                else:  # wait
                    done = np.zeros(sched.n_lanes, np.bool_)
                    if leaf.duration is not None:
                        fresh = at & np.isnan(lanes.wait_until)
                        lanes.wait_until[fresh] = sim.t[fresh] + leaf.duration(params)[fresh]
                        # the clock is a sum of cycles: a wait of ten cycles ends after ten
                        # whatever its sum's round-off, not after ten or eleven
                        done = at & (sim.t >= lanes.wait_until - WAIT_SLACK)
                    if leaf.until is not None:
                        done |= at & leaf.until(state, params, sim.t)
                    lanes.wait_until[done] = np.nan
                    lanes.step[done] += 1

    def _drive_to_pose(
        self,
        leaf: Step,
        params: Any,
        percept: Percept,
        at: BoolArray,
        commands: dict[str, FloatArray],
    ) -> BoolArray:
        """One cycle of the go_to routine on the lanes `at`; returns the lanes at the pose,
        at rest."""
        binding = self.binding
        pose = {binding.observed[var]: fn(params) for var, fn in leaf.bindings}
        c_v, c_w, still = drive_to_pose(
            percept,
            pose.get("x", percept.x),
            pose.get("y", percept.y),
            pose.get("theta", percept.theta),
            tolerance=leaf.tolerance,
        )
        commands[binding.command_var["cmd_v"]][at] = c_v[at]
        commands[binding.command_var["cmd_omega"]][at] = c_w[at]
        done: BoolArray = at & still
        return done
