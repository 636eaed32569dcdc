"""The three parts of active collection on their own: the lane scheduler, the plan
interpreter and the monitor, each driven by hand on a real simulator with the brake skill's
generated plan package (tests/data/brake_skill)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import SimError
from rpllearn.planlib import Step
from rpllearn.runtime.binding import Binding, pioneer_params
from rpllearn.runtime.generator import parameterizations
from rpllearn.runtime.lanes import IDLE, RECORDING, SETUP, LaneScheduler, perturbations
from rpllearn.runtime.monitor import Monitor
from rpllearn.runtime.plan import PlanInterpreter, leaves
from rpllearn.runtime.recorder import STATUS_ABORTED, STATUS_SUCCEEDED, Recorder
from rpllearn.sim.pioneer import PioneerSim

REPO = Path(__file__).resolve().parents[2]
BRAKE = REPO / "tests" / "data" / "brake_skill"
CLASS = "brake_experience"


@pytest.fixture(scope="module")
def brake(tmp_path_factory: pytest.TempPathFactory) -> Compiled:
    return ensure_compiled([BRAKE], tmp_path_factory.mktemp("plans") / "brake_skill")


class _Parts:
    """A scheduler, interpreter and monitor over `n` lanes, as `collect_shard` wires them."""

    def __init__(self, compiled: Compiled, n: int, queue: range, **monitor: int) -> None:
        ir = compiled.ir
        self.exp = compiled.module(f"experience_{CLASS}")
        self.binding = Binding(ir, compiled.state())
        self.all_params = parameterizations(compiled, CLASS, "brakes")
        self.sim = PioneerSim(n, pioneer_params(ir), np.random.default_rng(0))
        self.raw_cols = list(ir.raw_columns)
        self.out = Recorder(ir, CLASS, list(self.exp.PARAMETERS), self.raw_cols)
        queue_params = {k: v[np.asarray(queue, np.int64)] for k, v in self.all_params.items()}
        self.sched = LaneScheduler(
            self.sim, queue, queue_params, self.binding.commanded, self.out, seed=3
        )
        self.plan = PlanInterpreter(self.exp.PLAN, self.binding)
        limits = {"max_setup_steps": 2000, "max_episode_steps": 2000, **monitor}
        self.monitor = Monitor(
            self.exp,
            self.plan,
            self.out,
            self.raw_cols,
            control_cycle=ir.robot.control_cycle,
            **limits,
        )
        self.percept = self.sim.truth()

    def params(self) -> Any:
        return self.exp.params_from_mapping(self.sched.params)

    def cycle(self) -> None:
        """One cycle of the collection loop."""
        active = self.sched.active()
        params = self.params()
        self.plan.advance(self.sched, params, self.percept)
        self.binding.step(self.sim, self.sched.commands, active)
        self.percept = self.sim.observe()
        s = self.binding.state(self.percept, self.sched.commands)
        self.monitor.check(self.sched, active, s, params)
        self.percept = self.sched.refill(self.percept)


# -- lane scheduler ----------------------------------------------------------------------


def test_assign_takes_the_queue_in_order_and_leaves_spare_lanes_idle(brake: Compiled) -> None:
    parts = _Parts(brake, 5, range(10, 13))
    sched = parts.sched
    sched.assign(np.ones(5, np.bool_))
    assert sched.lanes.param.tolist() == [10, 11, 12, -1, -1]
    assert sched.lanes.phase.tolist() == [SETUP] * 3 + [IDLE] * 2
    assert sched.active().tolist() == [True] * 3 + [False] * 2
    for name, values in parts.all_params.items():
        np.testing.assert_array_equal(sched.params[name][:3], values[10:13])
    assert len(set(sched.lanes.attempt_id[:3].tolist())) == 3


def test_a_retry_is_perturbed_by_parameterization_and_attempt_only(brake: Compiled) -> None:
    sds = {"cruise": 0.05, "decel": 0.1}
    one = perturbations(3, np.array([4, 7]), np.array([2, 2]), sds)
    other_order = perturbations(3, np.array([7, 4]), np.array([2, 2]), sds)
    assert one["cruise"][0] == other_order["cruise"][1]
    assert one["decel"][1] == other_order["decel"][0]
    assert perturbations(3, np.array([4]), np.array([3]), sds)["cruise"][0] != one["cruise"][0]

    parts = _Parts(brake, 2, range(4, 6))
    sched = parts.sched
    sched.assign(np.ones(2, np.bool_))
    first_ids = sched.lanes.attempt_id.copy()
    sched.retry(np.array([0]), sds)
    assert sched.lanes.attempt.tolist() == [2, 1]
    assert sched.lanes.attempt_id[0] not in first_ids
    expected = perturbations(3, np.array([4]), np.array([2]), sds)
    for name in sds:
        got = sched.params[name][0] - parts.all_params[name][4]
        assert got == pytest.approx(expected[name][0], abs=1e-12)
    assert sched.lanes.phase[0] == SETUP and sched.lanes.step[0] == 0


def test_finish_reports_to_the_recorder_and_idles_the_lanes(brake: Compiled) -> None:
    parts = _Parts(brake, 3, range(3))
    sched = parts.sched
    sched.assign(np.ones(3, np.bool_))
    sched.finish(np.array([True, False, True]), STATUS_ABORTED, "too_long", None)
    assert parts.out.count == 2
    assert sched.lanes.phase.tolist() == [IDLE, SETUP, IDLE]
    assert sched.lanes.param.tolist() == [-1, 1, -1]


def test_refill_compacts_once_the_queue_is_empty_and_half_the_lanes_idle(
    brake: Compiled,
) -> None:
    parts = _Parts(brake, 128, range(128))
    sched = parts.sched
    sched.assign(np.ones(128, np.bool_))
    done = np.zeros(128, np.bool_)
    done[::2] = True
    sched.finish(done, STATUS_ABORTED, "too_long", None)
    keep = np.flatnonzero(~done)
    x_before = parts.sim.x[keep].copy()
    percept = sched.refill(parts.sim.observe())
    assert parts.sim.n_lanes == sched.n_lanes == 64
    assert sched.lanes.param.tolist() == keep.tolist()
    np.testing.assert_array_equal(parts.sim.x, x_before)
    assert len(percept.x) == 64
    assert all(len(v) == 64 for v in (*sched.params.values(), *sched.commands.values()))


def test_refill_hands_idle_lanes_the_next_parameterizations(brake: Compiled) -> None:
    parts = _Parts(brake, 2, range(4))
    sched = parts.sched
    sched.assign(np.ones(2, np.bool_))
    sched.finish(np.array([False, True]), STATUS_ABORTED, "too_long", None)
    sched.refill(parts.sim.observe())
    assert sched.lanes.param.tolist() == [0, 2]
    assert sched.lanes.attempt.tolist() == [1, 1]


# -- plan interpreter --------------------------------------------------------------------


def test_leaves_flatten_nested_sequences() -> None:
    a, b, c = Step("wait"), Step("drive"), Step("wait")
    plan = Step("seq", (a, Step("seq", (b,)), c))
    assert leaves(plan) == [a, b, c]


def test_the_interpreter_refuses_steps_the_simulator_cannot_run(brake: Compiled) -> None:
    binding = Binding(brake.ir, brake.state())
    with pytest.raises(SimError, match="go_to via 'planner'"):
        PlanInterpreter(Step("seq", (Step("go_to", via="planner"),)), binding)
    with pytest.raises(SimError, match="unknown plan step 'jump'"):
        PlanInterpreter(Step("seq", (Step("jump"),)), binding)


def test_the_plan_teleports_then_drives_until_each_condition_holds(brake: Compiled) -> None:
    parts = _Parts(brake, 2, range(0, 200, 100))  # two cruise speeds
    plan, sched = parts.plan, parts.sched
    assert plan.waits_for_state and not plan.plan_ends  # its last drive holds
    sched.assign(np.ones(2, np.bool_))
    parts.cycle()  # go_to: teleported to x_s = -5 m, then the first drive's command
    np.testing.assert_allclose(parts.sim.x, -5.0, atol=0.05)
    assert sched.lanes.step.tolist() == [1, 1]
    cruise, x_brake = sched.params["cruise"], sched.params["x_brake"]
    assert cruise[0] != cruise[1]
    left = np.zeros(2, np.bool_)
    for _ in range(600):
        before = sched.lanes.step.copy()
        speed, x = parts.percept.v.copy(), parts.percept.x.copy()  # what `until` reads
        parts.cycle()
        after = sched.lanes.step
        # the accelerating drive (step 1) ends exactly when the speed perceived reaches
        # cruise, the cruising one (step 2) when x passes the brake point
        at1, at2 = before == 1, before == 2
        np.testing.assert_array_equal((after > 1)[at1], (speed >= cruise)[at1])
        np.testing.assert_array_equal((after > 2)[at2], (x >= x_brake)[at2])
        held = after == before
        commanded = {1: 1.0, 2: 0.0}
        for k, accel in commanded.items():
            on = held & (after == k)
            np.testing.assert_array_equal(sched.commands["accel"][on], accel)
        left |= after >= 3
        if left.all():
            break
    assert left.all()
    np.testing.assert_allclose(sched.commands["accel"], -sched.params["decel"])


def test_a_wait_lasts_its_duration(brake: Compiled) -> None:
    binding = Binding(brake.ir, brake.state())
    parts = _Parts(brake, 1, range(1))

    def half_second(p: Any) -> np.ndarray:
        return np.full(1, 0.5)

    plan = PlanInterpreter(Step("seq", (Step("wait", duration=half_second),)), binding)
    assert plan.plan_ends and not plan.waits_for_state
    parts.sched.assign(np.ones(1, np.bool_))
    t0 = float(parts.sim.t[0])
    cycles = 0
    while parts.sched.lanes.step[0] == 0:
        plan.advance(parts.sched, parts.params(), parts.percept)
        binding.step(parts.sim, parts.sched.commands, parts.sched.active())
        parts.percept = parts.sim.observe()
        cycles += 1
    assert float(parts.sim.t[0]) - t0 >= 0.5
    assert cycles == pytest.approx(0.5 / parts.sim.params.control_cycle, abs=1.01)
    assert plan.done(parts.sched.lanes.step).tolist() == [True]


def test_equal_waits_last_equally_many_cycles_wherever_they_start(brake: Compiled) -> None:
    """The clock sums 0.1 s cycles (ten of them make 0.9999999999999999 s): each wait of 1 s
    still lasts ten cycles, the one from the reset and those after it."""
    binding = Binding(brake.ir, brake.state())
    parts = _Parts(brake, 1, range(1))

    def second(p: Any) -> np.ndarray:
        return np.ones(1)

    plan = PlanInterpreter(
        Step("seq", tuple(Step("wait", duration=second) for _ in range(3))), binding
    )
    parts.sched.assign(np.ones(1, np.bool_))
    ends, cycle = [], 0
    while parts.sched.lanes.step[0] < 3:
        before = int(parts.sched.lanes.step[0])
        plan.advance(parts.sched, parts.params(), parts.percept)
        ends += [cycle] * (int(parts.sched.lanes.step[0]) - before)
        binding.step(parts.sim, parts.sched.commands, parts.sched.active())
        parts.percept = parts.sim.observe()
        cycle += 1
    assert ends == [10, 20, 30]


# -- monitor -----------------------------------------------------------------------------


def test_the_monitor_records_from_the_start_condition_to_the_end(brake: Compiled) -> None:
    parts = _Parts(brake, 3, range(3))
    parts.sched.assign(np.ones(3, np.bool_))
    seen_recording = False
    for _ in range(3000):
        if not parts.sched.active().any():
            break
        parts.cycle()
        seen_recording |= bool((parts.sched.lanes.phase == RECORDING).any())
    assert seen_recording and not parts.sched.active().any()
    batch = parts.out.batch()
    assert batch.episodes["status"] == [STATUS_SUCCEEDED] * 3
    # recording began with the brake command (start: accel < -0.01) and ended at rest
    raw = batch.raw
    for e in range(3):
        rows = raw["episode"] == e
        assert raw["accel"][rows][0] < -0.01
        assert raw["speed"][rows][-1] < 0.01
        assert (raw["speed"][rows][:-1] >= 0.01).all()
        np.testing.assert_array_equal(raw["step"][rows], np.arange(rows.sum()))


def test_the_monitor_aborts_what_never_starts_or_records_too_long(brake: Compiled) -> None:
    parts = _Parts(brake, 2, range(2), max_setup_steps=5)
    parts.sched.assign(np.ones(2, np.bool_))
    while parts.sched.active().any():
        parts.cycle()
    batch = parts.out.batch()
    assert batch.episodes["failure"] == ["never_started"] * 2
    assert batch.episodes["status"] == [STATUS_ABORTED] * 2
    assert len(batch.raw["episode"]) == 0

    parts = _Parts(brake, 2, range(2), max_episode_steps=3)
    parts.sched.assign(np.ones(2, np.bool_))
    while parts.sched.active().any():
        parts.cycle()
    batch = parts.out.batch()
    assert batch.episodes["failure"] == ["too_long"] * 2
    assert batch.episodes["n_steps"].tolist() == [3, 3]
