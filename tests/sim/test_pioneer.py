"""Tests of the vectorized Pioneer I model against its scalar reference and physics laws."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpllearn.errors import SimError
from rpllearn.sim import (
    FAILURE_REASONS,
    PioneerParams,
    PioneerReference,
    PioneerSim,
)
from tests.sim.helpers import QUIET, state_arrays, step_alike

VMAX = PioneerParams().max_wheel_speed
WMAX = 2.0 * VMAX / PioneerParams().wheel_base


def _sim(n: int, params: PioneerParams = QUIET, seed: int = 0) -> PioneerSim:
    return PioneerSim(n, params, np.random.default_rng(seed))


commands = st.lists(
    st.tuples(
        st.floats(-1.5 * VMAX, 1.5 * VMAX, allow_nan=False),
        st.floats(-1.5 * WMAX, 1.5 * WMAX, allow_nan=False),
    ),
    min_size=1,
    max_size=60,
)


@settings(max_examples=60, deadline=None)
@given(
    cmds=commands,
    seed=st.integers(0, 2**32 - 1),
    latency=st.integers(0, 3),
    pose=st.tuples(st.floats(-5, 5), st.floats(-3, 3), st.floats(-10, 10)),
)
def test_one_lane_equals_scalar_reference(
    cmds: list[tuple[float, float]], seed: int, latency: int, pose: tuple[float, float, float]
) -> None:
    params = dataclasses.replace(PioneerParams(), latency_cycles=latency)
    sim = PioneerSim(1, params, np.random.default_rng(seed))
    ref = PioneerReference(params, np.random.default_rng(seed))
    sim.reset(np.ones(1, bool), *pose)
    ref.reset(*pose)
    for c_trans, c_rot in cmds:
        step_alike(sim, ref, c_trans, c_rot)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_many_lanes_match_independent_references_without_noise(seed: int) -> None:
    # Without actuation noise the draws do not matter, so each lane is its own reference.
    n = 7
    rng = np.random.default_rng(seed)
    sim = _sim(n, dataclasses.replace(QUIET, latency_cycles=2))
    refs = [PioneerReference(sim.params, np.random.default_rng(i)) for i in range(n)]
    poses = rng.uniform(-3, 3, size=(3, n))
    sim.reset(np.ones(n, bool), *poses)
    for i, r in enumerate(refs):
        r.reset(*poses[:, i])
    for _ in range(40):
        ct, cr = rng.uniform(-2, 2, n), rng.uniform(-9, 9, n)
        sim.step(ct, cr)
        for i, r in enumerate(refs):
            r.step(ct[i], cr[i])
    for i, r in enumerate(refs):
        assert (sim.x[i], sim.y[i], sim.theta[i]) == pytest.approx(
            (r.x, r.y, r.theta), abs=1e-12, rel=0
        )


def test_straight_driving_moves_along_heading() -> None:
    sim = _sim(4)
    heading = np.array([0.0, 0.5, -2.0, 3.0])
    sim.reset(np.ones(4, bool), 1.0, -1.0, heading)
    for _ in range(30):
        sim.step(0.8, 0.0)
    dx, dy = sim.x - 1.0, sim.y + 1.0
    np.testing.assert_allclose(np.arctan2(dy, dx), heading, atol=1e-12)
    np.testing.assert_array_equal(sim.theta, heading)
    assert np.all(np.hypot(dx, dy) > 1.0)


@pytest.mark.parametrize(("v", "w"), [(0.5, 1.0), (0.3, -2.0), (-0.4, 0.8)])
def test_constant_command_traces_circle_of_radius_v_over_omega(v: float, w: float) -> None:
    sim = _sim(1)
    sim.reset(np.ones(1, bool), 0.0, 0.0, 0.0)
    for _ in range(20):  # settle
        sim.step(v, w)
    assert sim.v[0] == v
    assert sim.omega[0] == w
    r = v / w
    # Centre of the circle is r to the left of the heading.
    cx = sim.x[0] - r * math.sin(sim.theta[0])
    cy = sim.y[0] + r * math.cos(sim.theta[0])
    for _ in range(100):
        sim.step(v, w)
        assert math.hypot(sim.x[0] - cx, sim.y[0] - cy) == pytest.approx(abs(r), abs=1e-9)


def test_wheel_saturation_scales_both_keeping_radius() -> None:
    p = QUIET
    v, w = 1.0, 4.0  # wheels would need 1 + 4 * 0.165 = 1.66 m/s > 1.2
    sim = _sim(1)
    sim.reset(np.ones(1, bool), 0.0, 0.0, 0.0)
    for _ in range(30):
        sim.step(v, w)
    scale = p.max_wheel_speed / (abs(v) + abs(w) * p.wheel_base / 2)
    assert sim.v[0] == pytest.approx(v * scale, abs=1e-12)
    assert sim.omega[0] == pytest.approx(w * scale, abs=1e-12)
    assert sim.v[0] / sim.omega[0] == pytest.approx(v / w, rel=1e-12)
    fastest_wheel = abs(sim.v[0]) + abs(sim.omega[0]) * p.wheel_base / 2
    assert fastest_wheel == pytest.approx(p.max_wheel_speed, rel=1e-12)


def test_acceleration_limit_respected_per_step() -> None:
    p = QUIET
    sim = _sim(3)
    sim.reset(np.ones(3, bool), 0.0, 0.0, 0.0)
    rng = np.random.default_rng(5)
    for _ in range(100):
        v0, w0 = sim.v.copy(), sim.omega.copy()
        sim.step(rng.uniform(-2, 2, 3), rng.uniform(-10, 10, 3))
        assert np.all(np.abs(sim.v - v0) <= p.max_trans_accel * p.control_cycle + 1e-12)
        assert np.all(np.abs(sim.omega - w0) <= p.max_rot_accel * p.control_cycle + 1e-12)


@pytest.mark.parametrize("latency", [0, 1, 3])
def test_latency_delays_command(latency: int) -> None:
    sim = _sim(1, dataclasses.replace(QUIET, latency_cycles=latency))
    sim.reset(np.ones(1, bool), 0.0, 0.0, 0.0)
    speeds = []
    for _ in range(latency + 2):
        sim.step(0.1, 0.0)
        speeds.append(sim.v[0])
    assert speeds[:latency] == [0.0] * latency
    assert speeds[latency] == pytest.approx(0.1)


def test_theta_stays_wrapped() -> None:
    sim = _sim(50, PioneerParams())
    rng = np.random.default_rng(1)
    sim.reset(np.ones(50, bool), 0.0, 0.0, rng.uniform(-20, 20, 50))
    assert np.all((sim.theta >= -math.pi) & (sim.theta < math.pi))
    for _ in range(200):
        sim.step(rng.uniform(-1, 1, 50), rng.choice([-WMAX, WMAX], 50))
        assert np.all((sim.theta >= -math.pi) & (sim.theta < math.pi))
        p = sim.observe()
        assert np.all((p.theta >= -math.pi) & (p.theta < math.pi))


def test_wrap_edge_case_gives_minus_pi() -> None:
    sim = _sim(2)
    sim.reset(np.ones(2, bool), 0.0, 0.0, np.array([math.pi, -math.pi]))
    assert list(sim.theta) == [-math.pi, -math.pi]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_command_fails_only_its_lane(bad: float) -> None:
    n = 8
    params = PioneerParams()
    clean, dirty = (PioneerSim(n, params, np.random.default_rng(3)) for _ in range(2))
    rng = np.random.default_rng(4)
    for sim in (clean, dirty):
        sim.reset(np.ones(n, bool), 0.0, 0.0, 0.0)
    for k in range(30):
        ct, cr = rng.uniform(-1, 1, n), rng.uniform(-5, 5, n)
        clean.step(ct, cr)
        if k == 10:
            ct = ct.copy()
            ct[3] = bad
        dirty.step(ct, cr)
    assert dirty.failed.tolist() == [i == 3 for i in range(n)]
    assert FAILURE_REASONS[dirty.failure[3]] == "non-finite command"
    assert dirty.failure_names()[3] == "non-finite command"
    others = np.arange(n) != 3
    for a, b in zip(state_arrays(clean), state_arrays(dirty), strict=True):
        np.testing.assert_array_equal(a[..., others], b[..., others])
        if a.dtype.kind == "f":
            assert np.isfinite(b).all()


def test_failed_lane_is_frozen() -> None:
    sim = _sim(4)
    sim.reset(np.ones(4, bool), 0.0, 0.0, 0.0)
    for _ in range(5):
        sim.step(0.5, 1.0)
    sim.step(np.array([0.5, 0.5, math.nan, 0.5]), 1.0)
    frozen = [a[2] for a in (sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.t)]
    for _ in range(5):
        sim.step(0.5, 1.0)
    assert [a[2] for a in (sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.t)] == frozen
    assert sim.failed.tolist() == [False, False, True, False]


def test_nonfinite_state_fails_lane_with_reason() -> None:
    sim = _sim(4, PioneerParams())
    sim.reset(np.ones(4, bool), 0.0, 0.0, 0.0)
    sim.step(0.5, 0.5)
    sim.omega[1] = math.inf  # corrupted from outside
    sim.v[2] = math.nan
    sim.step(0.5, 0.5)
    assert sim.failed.tolist() == [False, True, True, False]
    assert sim.failure_names() == ["none", "non-finite state", "non-finite state", "none"]
    assert np.isfinite(sim.x).all() and np.isfinite(sim.y).all()
    assert np.isfinite(sim.theta).all()


def test_reset_by_mask_touches_only_masked_lanes() -> None:
    sim = _sim(5, PioneerParams())
    sim.reset(np.ones(5, bool), 0.0, 0.0, 0.0)
    for _ in range(10):
        sim.step(0.7, 0.3)
    sim.step(np.array([0.7, math.nan, 0.7, 0.7, 0.7]), 0.3)
    before = [a.copy() for a in state_arrays(sim)]
    mask = np.array([False, True, False, True, False])
    sim.reset(mask, np.arange(5.0), -1.0, 0.25)
    after = state_arrays(sim)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a[..., ~mask], b[..., ~mask])
    assert sim.x[mask].tolist() == [1.0, 3.0]
    assert sim.y[mask].tolist() == [-1.0, -1.0]
    assert sim.theta[mask].tolist() == [0.25, 0.25]
    assert not sim.v[mask].any() and not sim.omega[mask].any() and not sim.t[mask].any()
    assert not sim.failed[mask].any() and not sim.failure[mask].any()
    assert not sim.cmd_trans[:, mask].any()


@pytest.mark.parametrize("latency", [0, 2])
def test_select_keeps_lanes_that_continue_exactly_where_they_were(latency: int) -> None:
    # Without actuation noise each lane's path does not depend on the others, so the kept
    # lanes must continue bit-identically to the same lanes of a simulator that kept all.
    params = dataclasses.replace(QUIET, latency_cycles=latency)
    whole, part = _sim(6, params), _sim(6, params)
    v = np.linspace(-0.5, 0.9, 6)
    w = np.linspace(1.0, -2.0, 6)
    for sim in (whole, part):
        sim.reset(np.ones(6, bool), np.arange(6.0), -1.0, 0.5)
        for k in range(5):
            sim.step(v * (k + 1) / 5, w)
        sim.step(np.array([0.3, 0.3, math.nan, 0.3, 0.3, 0.3]), w)  # lane 2 fails
    keep = np.array([4, 2, 0])
    part.select(keep)
    assert part.n_lanes == 3
    for a, b in zip(state_arrays(whole), state_arrays(part), strict=True):
        np.testing.assert_array_equal(a[..., keep], b)
    for k in range(4):
        whole.step(v * 0.5, w + k)
        part.step((v * 0.5)[keep], (w + k)[keep])
    for a, b in zip(state_arrays(whole), state_arrays(part), strict=True):
        np.testing.assert_array_equal(a[..., keep], b)
    assert part.failure_names() == ["none", "non-finite command", "none"]


@pytest.mark.parametrize("bad", [[], [0, 0], [6], [-1], [[0]], [0.5]])
def test_select_refuses_anything_but_distinct_lane_indices(bad: list[object]) -> None:
    sim = _sim(6)
    with pytest.raises(SimError, match="lanes must be"):
        sim.select(np.asarray(bad))
    assert sim.n_lanes == 6


def test_teleport_keeps_time() -> None:
    sim = _sim(2)
    sim.reset(np.ones(2, bool), 0.0, 0.0, 0.0)
    for _ in range(3):
        sim.step(0.5, 0.0)
    sim.teleport(np.array([True, False]), 2.0, 2.0, 1.0)
    assert sim.t.tolist() == pytest.approx([0.3, 0.3])
    assert sim.x[0] == 2.0 and sim.v[0] == 0.0 and sim.v[1] > 0.0


def test_same_seed_same_bytes() -> None:
    def run(seed: int) -> bytes:
        sim = PioneerSim(64, PioneerParams(), np.random.default_rng(seed))
        rng = np.random.default_rng(seed + 1)
        sim.reset(np.ones(64, bool), *rng.uniform(-3, 3, (3, 64)))
        out = b""
        for _ in range(50):
            sim.step(rng.uniform(-1, 1, 64), rng.uniform(-4, 4, 64))
            out += b"".join(a.tobytes() for a in sim.observe())
        return out + b"".join(a.tobytes() for a in state_arrays(sim))

    assert run(11) == run(11)
    assert run(11) != run(12)


def test_outside_field() -> None:
    sim = _sim(4)
    sim.reset(np.ones(4, bool), np.array([0.0, 6.5, 0.0, -7.0]), np.array([0, 0, -4.5, 0]), 0)
    assert sim.outside_field().tolist() == [False, True, True, True]


def test_observe_is_noisy_true_state() -> None:
    sim = _sim(1000, PioneerParams())
    sim.reset(np.ones(1000, bool), 1.0, 2.0, 0.5)
    p = sim.observe()
    assert abs(p.x.mean() - 1.0) < 1e-3 and 0.004 < p.x.std() < 0.006
    assert abs(p.theta.mean() - 0.5) < 1e-3


@pytest.mark.parametrize(
    "change",
    [
        {"control_cycle": 0.0},
        {"control_cycle": -0.1},
        {"wheel_base": math.nan},
        {"max_wheel_speed": 0.0},
        {"max_trans_accel": -1.0},
        {"actuation_noise": -0.01},
        {"perception_noise_xy": math.inf},
        {"latency_cycles": -1},
        {"latency_cycles": 1.5},
        {"field_x": (1.0, -1.0)},
        {"field_y": (0.0, math.inf)},
    ],
)
def test_impossible_params_raise(change: dict[str, object]) -> None:
    params = dataclasses.replace(PioneerParams(), **change)  # type: ignore[arg-type]
    with pytest.raises(SimError):
        params.validate()
    with pytest.raises(SimError):
        PioneerSim(2, params, np.random.default_rng(0))


def test_bad_arguments_raise() -> None:
    with pytest.raises(SimError):
        PioneerSim(0, PioneerParams(), np.random.default_rng(0))
    sim = _sim(3)
    with pytest.raises(SimError):
        sim.reset(np.ones(2, bool), 0.0, 0.0, 0.0)
    with pytest.raises(SimError):
        sim.reset(np.ones(3, bool), np.zeros(2), 0.0, 0.0)
    with pytest.raises(SimError):
        sim.reset(np.ones(3, bool), math.nan, 0.0, 0.0)
    with pytest.raises(SimError):
        sim.step(np.zeros(4), 0.0)
