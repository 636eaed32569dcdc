"""Without a ball and in velocity mode, the simulator is bit-identical to the one before.

Two checks against the code before command modes and the ball existed: digests recorded
with that code of scenarios free of ``sin``/``cos`` rounding (portable across machines), and
a run side by side with a frozen copy of that code (``frozen_pioneer.py``), full noise and
curves included, in the same process (so numpy's SIMD paths are the same for both).

The noise draws changed once since (issue 15: Box-Muller instead of ``standard_normal``,
in the frozen copy too). The Box-Muller normals go through ``log``, ``cos`` and ``sin``, so
the digest scenarios now run without perception noise (as they always ran without actuation
noise): their percepts and states do not depend on the values drawn, only the generator's
state at the end does, and that is integer arithmetic. The digests were re-recorded from the
frozen copy with ``PYTHONPATH=. python tests/sim/test_no_ball_unchanged.py``, which prints
them; again when the clock began counting control cycles (in the frozen copy too); and again
when the draws came to take one generator word a pair of normals and the arc's sine and
cosine came from polynomials: the scenarios' percepts and states stayed the same bytes (their
headings are 0 or their chords are 0, which both compute exactly), the generator's state
after them did not.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from rpllearn.sim import PioneerParams, PioneerSim
from tests.sim.helpers import state_arrays


def _frozen() -> ModuleType:
    name = "rpllearn_tests_frozen_pioneer"
    if name not in sys.modules:
        path = Path(__file__).with_name("frozen_pioneer.py")
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module  # dataclasses look their module up
        spec.loader.exec_module(module)
    return sys.modules[name]


def _trig_free_digest(lat: int, mod: Any = None) -> str:
    # Drivers keep heading 0 and never turn (cos 0 = 1, sin 0 = 0 exactly); spinners never
    # translate (their chord is exactly 0). The number and order of the draws, the latency,
    # saturation, acceleration limits, failures, resets, teleports and select are all in.
    # `mod` is the simulator module (default: the current one; the frozen copy to record).
    mod = mod or sys.modules["rpllearn.sim.pioneer"]
    n = 8
    params = dataclasses.replace(
        mod.PioneerParams(),
        actuation_noise=0.0,
        perception_noise_xy=0.0,
        perception_noise_theta=0.0,
        perception_noise_v=0.0,
        perception_noise_omega=0.0,
        latency_cycles=lat,
    )
    sim = mod.PioneerSim(n, params, np.random.default_rng(77 + lat))
    crng = np.random.default_rng(5)
    spin = np.arange(n) % 2 == 1
    sim.reset(
        np.ones(n, bool),
        crng.uniform(-3, 3, n),
        crng.uniform(-2, 2, n),
        np.where(spin, crng.uniform(-9, 9, n), 0.0),
    )
    out = [a.tobytes() for a in sim.observe()]
    keep = np.array([7, 0, 3, 4, 5])
    for k in range(40):
        m = sim.n_lanes
        sp = spin if m == n else spin[keep]
        ct = np.where(sp, 0.0, crng.uniform(-2.0, 2.0, m))
        cr = np.where(sp, crng.uniform(-12.0, 12.0, m), 0.0)
        if k == 10:
            ct[2] = math.nan
            cr[5] = math.inf
        sim.step(ct, cr)
        out += [a.tobytes() for a in sim.observe()]
        if k == 20:
            mask = np.array([True, False, True, True, False, True, False, False])
            sim.reset(
                mask,
                1.0,
                -1.0,
                np.where(spin, 2.5, 0.0),
                v=np.where(spin, 0.0, 0.5),
                omega=np.where(spin, -1.0, 0.0),
            )
        if k == 25:
            tm = np.array([False, True, False, False, True, False, False, True])
            sim.teleport(tm, sim.x + 0.25, sim.y, sim.theta)
        if k == 30:
            sim.select(keep)
        out += [a.tobytes() for a in state_arrays(sim)]
    out.append(repr(sim.rng.bit_generator.state).encode())
    return hashlib.sha256(b"".join(out)).hexdigest()


@pytest.mark.parametrize(
    ("lat", "digest"),
    [
        (0, "137c81b16e8b287db83c9cfef9321409af33d545df7c82dba2ad4d6318f2abe8"),
        (1, "fe78112c0980b78f7d61078583af167fbc30adaef30639052252b0f95fc3e8d2"),
        (3, "735dd74b5a3c2cbacbee8ec88062ddee4afd18ed936e26ed5e8f6ec2d4c5f810"),
    ],
)
def test_matches_the_digest_recorded_before_modes_and_ball(lat: int, digest: str) -> None:
    # The digests were recorded with the code before command modes and the ball existed
    # (the frozen copy); the run covers the state, the command buffers, the percepts and the
    # generator's state at the end (so the number and order of the draws too).
    assert _trig_free_digest(lat) == digest


def _noisy_run(mod: Any, lat: int, seed: int, **params: Any) -> bytes:
    # The full model (noise on every wheel and percept, curves, saturation), failures,
    # resets at speed by mask, teleports and select; every percept and state recorded.
    n = 12
    p = dataclasses.replace(mod.PioneerParams(), latency_cycles=lat, **params)
    sim = mod.PioneerSim(n, p, np.random.default_rng(seed))
    crng = np.random.default_rng(seed + 1)
    sim.reset(np.ones(n, bool), *crng.uniform(-3, 3, (3, n)), v=0.3, omega=-0.5)
    out = []
    for k in range(80):
        m = sim.n_lanes
        ct, cr = crng.uniform(-1.5, 1.5, m), crng.uniform(-8, 8, m)
        if k == 7:
            ct[1] = math.nan
        if k == 13:
            cr[4] = -math.inf
        sim.step(ct, cr)
        out += [a.tobytes() for a in sim.observe()]
        if k % 9 == 4:
            mask = crng.uniform(size=m) < 0.4
            sim.reset(mask, *crng.uniform(-3, 3, (3, m)), v=crng.uniform(-1, 1, m))
        if k % 11 == 6:
            mask = crng.uniform(size=m) < 0.4
            sim.teleport(mask, sim.x, sim.y, sim.theta + 1.0, omega=0.75)
        if k == 50:
            sim.select(np.array([10, 0, 3, 4, 1, 7, 8]))
        out += [a.tobytes() for a in state_arrays(sim)]
    out.append(repr(sim.rng.bit_generator.state).encode())
    return b"".join(out)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("lat", [0, 1, 3])
def test_bit_identical_to_the_frozen_code_before_modes_and_ball(lat: int, seed: int) -> None:
    old = _noisy_run(_frozen(), lat, seed)
    assert _noisy_run(sys.modules["rpllearn.sim.pioneer"], lat, seed) == old
    # Spelling out the defaults of the new parameters changes nothing either.
    spelled = _noisy_run(
        sys.modules["rpllearn.sim.pioneer"],
        lat,
        seed,
        trans_command="velocity",
        rot_command="velocity",
        robot_radius=0.25,
        ball=None,
    )
    assert spelled == old


def test_a_kick_without_a_ball_changes_nothing() -> None:
    # Without a ball the kick is checked (a non-finite one fails its lane) and has no effect.
    def run(kick: bool) -> bytes:
        sim = PioneerSim(5, PioneerParams(), np.random.default_rng(3))
        crng = np.random.default_rng(4)
        sim.reset(np.ones(5, bool), *crng.uniform(-2, 2, (3, 5)))
        out = []
        for _ in range(30):
            ct, cr, kc = crng.uniform(-1, 1, 5), crng.uniform(-4, 4, 5), crng.uniform(0, 3, 5)
            sim.step(ct, cr, kc if kick else None)
            out += [a.tobytes() for a in sim.observe()]
        return b"".join(out) + b"".join(a.tobytes() for a in state_arrays(sim))

    assert run(kick=True) == run(kick=False)
    sim = PioneerSim(3, PioneerParams(), np.random.default_rng(0))
    sim.step(0.0, 0.0, np.array([0.0, math.nan, 1.0]))
    assert sim.failure_names() == ["none", "non-finite command", "none"]


def test_percept_without_a_ball_iterates_like_before() -> None:
    sim = PioneerSim(4, PioneerParams(), np.random.default_rng(0))
    p = sim.observe()
    assert p.ball_x is None and p.ball_distance is None and p.ball_bearing is None
    assert len(list(p)) == 5
    lanes = np.array([True, False, True, True])
    q = type(p)(*(a[lanes] for a in p))  # how the collector compacts a percept
    assert q.x.shape == (3,) and q.ball_x is None
    np.testing.assert_array_equal(q.omega, p.omega[lanes])
    t = sim.truth()
    assert [a.tolist() for a in t] == [a.tolist() for a in state_arrays(sim)[:5]]


if __name__ == "__main__":
    # Print the digests of the trig-free scenarios as the frozen copy computes them.
    for latency in (0, 1, 3):
        print(latency, _trig_free_digest(latency, _frozen()))
