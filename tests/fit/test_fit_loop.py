"""The loop closed: logs simulated with known parameters are fitted back within the
reported uncertainty; logs of dynamics the simulator cannot express are flagged."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.ir import ProjectIR
from rpllearn.fit import fit_robot, synth
from rpllearn.fit.estimate import PARAMETERS
from rpllearn.sim import PioneerParams

from .conftest import MakeLog

SEEDS = tuple(range(12))


@pytest.mark.slow
def test_fitted_parameters_land_within_their_uncertainty(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    inside = outside = 0
    misses = []
    for seed in SEEDS:
        truth = synth.random_params(np.random.default_rng(seed), agilo_params)
        log = make_log(tmp_path / f"seed{seed}.jsonl", truth, seed=1000 + seed)
        result = fit_robot(agilo_ir, [log], n_boot=100, seed=seed)
        assert result.check.fits, (seed, result.check.summary())
        assert result.parameters["latency_cycles"].value == truth.latency_cycles
        assert result.logs.dt == pytest.approx(truth.control_cycle)
        for name in PARAMETERS:
            p = result.parameters[name]
            assert p.identified, (seed, name, p.note)
            true = getattr(truth, name)
            if p.low <= true <= p.high:
                inside += 1
            else:
                outside += 1
                misses.append((seed, name, true, p.value, p.low, p.high))
    coverage = inside / (inside + outside)
    print(f"coverage {coverage:.3f} ({inside}/{inside + outside}); misses: {misses}")
    assert coverage >= 0.95, misses


def test_first_order_lag_is_flagged(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    for seed in (0, 1, 2):
        log = make_log(tmp_path / f"lag{seed}.jsonl", agilo_params, seed=seed, lag=True)
        result = fit_robot(agilo_ir, [log], n_boot=10, seed=seed)
        assert not result.check.fits
        assert "DOES NOT FIT" in result.check.summary()
        assert sum(s.failed for s in result.check.statistics) >= 3


def test_noise_free_logs_give_the_limits_exactly(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    truth = dataclasses.replace(
        agilo_params,
        max_trans_accel=1.1,
        max_rot_accel=4.5,
        max_wheel_speed=0.95,
        latency_cycles=3,
        actuation_noise=0.0,
        perception_noise_xy=0.0,
        perception_noise_theta=0.0,
        perception_noise_v=0.0,
        perception_noise_omega=0.0,
    )
    log = make_log(tmp_path / "quiet.jsonl", truth, seed=5)
    result = fit_robot(agilo_ir, [log], n_boot=0)
    values = {name: p.value for name, p in result.parameters.items()}
    assert values["latency_cycles"] == 3
    assert values["max_trans_accel"] == pytest.approx(1.1, rel=1e-9)
    assert values["max_rot_accel"] == pytest.approx(4.5, rel=1e-9)
    assert values["max_wheel_speed"] == pytest.approx(0.95, rel=1e-9)
    for name in ("actuation_noise", "perception_noise_v", "perception_noise_omega"):
        assert values[name] < 1e-5
    for name in ("perception_noise_xy", "perception_noise_theta"):
        assert values[name] < 1e-6


def test_a_limit_the_commands_never_reach_is_not_identified(
    agilo_ir: ProjectIR, agilo_params: PioneerParams, make_log: MakeLog, tmp_path: Path
) -> None:
    # Commands within 0.3 m/s and 1 rad/s never ask for the 1.2 m/s of the wheels.
    log = make_log(tmp_path / "slow.jsonl", agilo_params, seed=3, max_v=0.3, max_omega=1.0)
    result = fit_robot(agilo_ir, [log], n_boot=5)
    v = result.parameters["max_wheel_speed"]
    assert not v.identified
    assert v.value == agilo_params.max_wheel_speed
    assert "not identified" in v.note
