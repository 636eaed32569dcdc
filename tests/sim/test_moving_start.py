"""Tests of resetting and teleporting robots at speed (``v=``, ``omega=`` of reset/teleport)."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import sys
from typing import Any

import numpy as np
import pytest

from rpllearn.errors import SimError
from rpllearn.sim import PioneerParams, PioneerReference, PioneerSim
from tests.sim.helpers import QUIET, state_arrays, step_alike


def _arc(x: float, y: float, theta: float, v: float, w: float, dt: float) -> tuple[float, ...]:
    # Exact pose after driving (v, w) for dt, by hand: chord 2 v/w sin(w dt/2) along the
    # mid-arc heading theta + w dt/2.
    chord = 2.0 * v / w * math.sin(w * dt / 2.0)
    mid = theta + w * dt / 2.0
    return (x + chord * math.cos(mid), y + chord * math.sin(mid), theta + w * dt)


@pytest.mark.parametrize("seed", [0, 7])
@pytest.mark.parametrize("latency", [0, 1, 3])
def test_moving_start_one_lane_equals_scalar_reference(latency: int, seed: int) -> None:
    params = dataclasses.replace(PioneerParams(), latency_cycles=latency)
    sim = PioneerSim(1, params, np.random.default_rng(seed))
    ref = PioneerReference(params, np.random.default_rng(seed))
    lane = np.ones(1, bool)
    sim.reset(lane, 1.5, -0.5, 2.8, v=0.6, omega=-1.2)
    ref.reset(1.5, -0.5, 2.8, v=0.6, omega=-1.2)
    assert sim.cmd_trans[:, 0].tolist() == [c[0] for c in ref.commands] == [0.6] * latency
    assert sim.cmd_rot[:, 0].tolist() == [c[1] for c in ref.commands] == [-1.2] * latency
    cmd_rng = np.random.default_rng(seed + 100)
    for k in range(50):
        if k == 25:  # teleport at another speed, keeping t
            sim.teleport(lane, -1.0, 0.75, -2.0, v=np.array([-0.4]), omega=np.array([2.5]))
            ref.teleport(-1.0, 0.75, -2.0, v=-0.4, omega=2.5)
        c_trans, c_rot = cmd_rng.uniform(-1.0, 1.0), cmd_rng.uniform(-4.0, 4.0)
        step_alike(sim, ref, c_trans, c_rot)
    assert ref.t == pytest.approx(5.0)


@pytest.mark.parametrize("latency", [0, 1, 2, 3])
def test_reset_at_speed_cruises_for_latency_then_decelerates_at_the_limit(latency: int) -> None:
    # A smaller rotational limit than the default, so that omega = 0.5 takes several steps.
    params = dataclasses.replace(QUIET, latency_cycles=latency, max_rot_accel=2.0)
    dt = params.control_cycle
    dv = params.max_trans_accel * dt
    dw = params.max_rot_accel * dt
    x0, y0, th0 = 0.5, -0.25, 0.3
    sim = PioneerSim(1, params, np.random.default_rng(0))
    ref = PioneerReference(params, np.random.default_rng(0))
    sim.reset(np.ones(1, bool), x0, y0, th0, v=0.8, omega=0.5)
    ref.reset(x0, y0, th0, v=0.8, omega=0.5)
    assert (sim.v[0], sim.omega[0]) == (ref.v, ref.omega) == (0.8, 0.5)
    v_prev, w_prev = 0.8, 0.5
    first = (0.8 - dv, 0.5 - dw)  # speeds of the first cycle without latency
    for k in range(latency + 8):
        sim.step(0.0, 0.0)
        ref.step(0.0, 0.0)
        if k < latency:  # the buffered start commands are still in force
            v_want, w_want = 0.8, 0.5
        else:  # (0, 0) reached the wheels: decelerate at the acceleration limits
            v_want, w_want = max(v_prev - dv, 0.0), max(w_prev - dw, 0.0)
        assert (sim.v[0], sim.omega[0]) == (ref.v, ref.omega) == (v_want, w_want)
        if k == 0:
            # With latency the first cycle is driven at (0.8, 0.5); without, (0, 0) already
            # applies and the first cycle is driven at the decelerated speeds.
            arc = _arc(x0, y0, th0, 0.8, 0.5, dt) if latency else _arc(x0, y0, th0, *first, dt)
            assert (sim.x[0], sim.y[0], sim.theta[0]) == pytest.approx(arc, abs=1e-12, rel=0)
            assert (ref.x, ref.y, ref.theta) == pytest.approx(arc, abs=1e-12, rel=0)
        v_prev, w_prev = v_want, w_want
    assert (sim.v[0], sim.omega[0]) == (0.0, 0.0)


def test_reset_with_speed_by_mask_touches_only_masked_lanes() -> None:
    n = 5
    params = dataclasses.replace(PioneerParams(), latency_cycles=3)
    sim, twin = (PioneerSim(n, params, np.random.default_rng(9)) for _ in range(2))
    cmd_rng = np.random.default_rng(10)
    for s in (sim, twin):
        s.reset(np.ones(n, bool), 0.0, 0.0, 0.0)
    for k in range(10):
        ct, cr = cmd_rng.uniform(-1, 1, n), cmd_rng.uniform(-3, 3, n)
        if k == 9:
            ct[1] = math.nan  # lane 1 fails; the reset below revives it
        for s in (sim, twin):
            s.step(ct, cr)
    before = [a.copy() for a in state_arrays(sim)]
    mask = np.array([False, True, False, True, False])
    v = np.array([9.0, 0.4, 9.0, -0.3, 9.0])  # unmasked entries are ignored
    sim.reset(mask, np.arange(5.0), -1.0, 0.25, v=v, omega=-0.7)
    for a, b in zip(before, state_arrays(sim), strict=True):
        np.testing.assert_array_equal(a[..., ~mask], b[..., ~mask])
    assert sim.x[mask].tolist() == [1.0, 3.0]
    assert sim.y[mask].tolist() == [-1.0, -1.0]
    assert sim.theta[mask].tolist() == [0.25, 0.25]
    assert sim.v[mask].tolist() == [0.4, -0.3]
    assert sim.omega[mask].tolist() == [-0.7, -0.7]
    assert sim.cmd_trans[:, mask].tolist() == [[0.4, -0.3]] * 3
    assert sim.cmd_rot[:, mask].tolist() == [[-0.7, -0.7]] * 3
    assert not sim.t[mask].any()
    assert not sim.failed[mask].any() and not sim.failure[mask].any()

    # Teleporting at speed keeps t and, again, leaves the other lanes alone.
    for _ in range(2):
        ct, cr = cmd_rng.uniform(-1, 1, n), cmd_rng.uniform(-3, 3, n)
        for s in (sim, twin):
            s.step(ct, cr)
    before = [a.copy() for a in state_arrays(sim)]
    tmask = np.array([True, False, False, True, False])
    sim.teleport(tmask, 2.0, 2.0, 1.0, v=0.5, omega=np.full(n, 1.5))
    for a, b in zip(before, state_arrays(sim), strict=True):
        np.testing.assert_array_equal(a[..., ~tmask], b[..., ~tmask])
    np.testing.assert_array_equal(sim.t, before[5])
    assert sim.v[tmask].tolist() == [0.5, 0.5] and sim.omega[tmask].tolist() == [1.5, 1.5]
    assert sim.cmd_trans[:, tmask].tolist() == [[0.5, 0.5]] * 3
    assert sim.cmd_rot[:, tmask].tolist() == [[1.5, 1.5]] * 3

    # Lanes never reset continue exactly as in a twin that was never reset at all (the
    # random draws are whole-array, so the other lanes' streams are unaffected).
    untouched = ~(mask | tmask)
    for _ in range(10):
        ct, cr = cmd_rng.uniform(-1, 1, n), cmd_rng.uniform(-3, 3, n)
        for s in (sim, twin):
            s.step(ct, cr)
        for a, b in zip(sim.observe(), twin.observe(), strict=True):
            np.testing.assert_array_equal(a[untouched], b[untouched])
    for a, b in zip(state_arrays(sim), state_arrays(twin), strict=True):
        np.testing.assert_array_equal(a[..., untouched], b[..., untouched])


@pytest.mark.parametrize("method", ["reset", "teleport"])
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"v": math.nan}, "non-finite v"),
        ({"v": math.inf}, "non-finite v"),
        ({"omega": -math.inf}, "non-finite omega"),
        ({"v": np.array([0.1, math.nan, 0.2])}, "non-finite v"),
        ({"omega": np.array([math.inf, 0.0, 0.0])}, "non-finite omega"),
        ({"v": np.zeros(2)}, "v must be a scalar or shape"),
        ({"omega": np.zeros((3, 1))}, "omega must be a scalar or shape"),
        ({"v": [[0.1, 0.2, 0.3]] * 2}, "v must be a scalar or shape"),
    ],
)
def test_bad_speeds_raise_and_change_nothing(
    method: str, kwargs: dict[str, object], match: str
) -> None:
    sim = PioneerSim(
        3, dataclasses.replace(PioneerParams(), latency_cycles=2), np.random.default_rng(0)
    )
    sim.reset(np.ones(3, bool), 0.0, 0.0, 0.0)
    for _ in range(3):
        sim.step(0.5, 1.0)
    before = [a.copy() for a in state_arrays(sim)]
    with pytest.raises(SimError, match=match):
        getattr(sim, method)(np.ones(3, bool), 1.0, 1.0, 1.0, **kwargs)
    for a, b in zip(before, state_arrays(sim), strict=True):
        np.testing.assert_array_equal(a, b)


def test_nonfinite_speed_of_unmasked_lane_is_ignored_like_a_pose() -> None:
    sim = PioneerSim(3, PioneerParams(), np.random.default_rng(0))
    mask = np.array([True, False, True])
    sim.reset(mask, 0.0, 0.0, 0.0, v=np.array([0.1, math.nan, 0.2]), omega=0.0)
    assert sim.v.tolist() == [0.1, 0.0, 0.2]
    sim.reset(np.zeros(3, bool), math.nan, 0.0, 0.0, v=math.nan, omega=math.inf)
    assert sim.v.tolist() == [0.1, 0.0, 0.2] and np.isfinite(sim.x).all()


@pytest.mark.parametrize("method", ["reset", "teleport"])
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"v": math.nan}, "v"),
        ({"omega": math.inf}, "omega"),
        ({"v": 0.1, "omega": -math.inf}, "omega"),
    ],
)
def test_reference_bad_speeds_raise(method: str, kwargs: dict[str, float], name: str) -> None:
    ref = PioneerReference(PioneerParams(), np.random.default_rng(0))
    with pytest.raises(SimError, match=f"non-finite {name}"):
        getattr(ref, method)(0.0, 0.0, 0.0, **kwargs)
    assert (ref.v, ref.omega, list(ref.commands)) == (0.0, 0.0, [(0.0, 0.0)])


def _run_bytes(**speed: object) -> bytes:
    # Noisy lanes with latency 2, reset in full, then repeatedly by mask and teleported, with
    # the given keyword arguments (or none) on every reset/teleport.
    n = 16
    params = dataclasses.replace(PioneerParams(), latency_cycles=2)
    sim = PioneerSim(n, params, np.random.default_rng(3))
    rng = np.random.default_rng(4)
    sim.reset(np.ones(n, bool), *rng.uniform(-3, 3, (3, n)), **speed)  # type: ignore[arg-type]
    out = []
    for k in range(40):
        sim.step(rng.uniform(-1, 1, n), rng.uniform(-4, 4, n))
        out += [a.tobytes() for a in sim.observe()]
        if k % 7 == 3:
            m = rng.uniform(size=n) < 0.3
            sim.reset(m, *rng.uniform(-3, 3, (3, n)), **speed)  # type: ignore[arg-type]
        if k % 11 == 5:
            m = rng.uniform(size=n) < 0.3
            sim.teleport(m, sim.x, sim.y, sim.theta, **speed)  # type: ignore[arg-type]
    return b"".join(out) + b"".join(a.tobytes() for a in state_arrays(sim))


def test_default_speeds_are_bit_identical_to_a_reset_at_rest() -> None:
    base = _run_bytes()
    assert _run_bytes(v=0.0, omega=0.0) == base
    assert _run_bytes(v=np.zeros(16), omega=np.zeros(16)) == base  # the array path too
    assert _run_bytes(v=0.5) != base  # the keyword arguments do reach the simulator


def _rest_digest(mod: Any = None) -> str:
    # Robots reset at rest do not move for `latency` steps, and the theta wrap is exact.
    # Without perception noise (the Box-Muller draws go through log, cos and sin) nothing
    # depends on the values drawn, only the generator's final state (integer arithmetic)
    # depends on the number of draws; so the digest does not depend on numpy's SIMD paths.
    mod = mod or sys.modules["rpllearn.sim.pioneer"]
    lat = 3
    params = dataclasses.replace(
        mod.PioneerParams(),
        latency_cycles=lat,
        perception_noise_xy=0.0,
        perception_noise_theta=0.0,
        perception_noise_v=0.0,
        perception_noise_omega=0.0,
    )
    sim = mod.PioneerSim(4, params, np.random.default_rng(2024))
    x = np.array([0.5, -1.25, 3.0, -4.5])
    th = np.array([4.0, -3.5, 0.25, 7.0 * np.pi])
    sim.reset(np.ones(4, bool), x, -0.75, th)
    out = [a.tobytes() for a in sim.observe()]
    for k in range(lat):
        sim.step(np.array([0.1, -0.2, 0.3, 0.4]) * (k + 1), np.array([1.0, -2.0, 0.5, 0.0]))
        out += [a.tobytes() for a in sim.observe()]
    sim.teleport(np.array([False, True, False, True]), 1.0, 2.0, -7.0)
    out += [a.tobytes() for a in sim.observe()]
    out += [a.tobytes() for a in state_arrays(sim)]
    out.append(repr(sim.rng.bit_generator.state).encode())
    return hashlib.sha256(b"".join(out)).hexdigest()


def test_default_reset_matches_the_expectation_recorded_before_speeds_existed() -> None:
    # The digest was recorded with the code before `v`/`omega` were added, then re-recorded
    # (`python tests/sim/test_moving_start.py` prints it) when issue 15 changed the noise
    # draws: perception noise off, the generator's state added. Its percepts and states are
    # those of the code before the change byte for byte (they do not depend on the draws).
    # It covers the state after reset/teleport, the buffers and the random stream. Re-recorded
    # once more when the clock began counting cycles: with t = 0.1 + 0.1 + 0.1 (the sum it
    # was) in place of 0.3 the digest is the one before, fde457ba... And once more when the
    # draws came to take one generator word a pair of normals: the percepts and states are
    # the same bytes as before (checked then), the generator's state after them is not.
    digest = _rest_digest()
    assert digest == "75a7307859c7d867de43c36bae4595bdf17d0bd97505a532b12cc9a161b6fdc1"


if __name__ == "__main__":
    print(_rest_digest())
