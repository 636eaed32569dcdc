"""Shared by the fit tests: the agilo project and logs simulated with known dynamics."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import compile_project
from rpllearn.fit import synth
from rpllearn.runtime.binding import pioneer_params
from rpllearn.sim import PioneerParams

AGILO = Path(__file__).resolve().parents[2] / "specs" / "agilo"

#: make_log(path, params, seed, episodes=12, steps=150, lag=False) -> path
MakeLog = Callable[..., Path]


@pytest.fixture(scope="session")
def agilo_ir() -> ProjectIR:
    """The agilo project, compiled in memory (nothing is written)."""
    return compile_project([AGILO]).ir


@pytest.fixture(scope="session")
def agilo_params(agilo_ir: ProjectIR) -> PioneerParams:
    """specs/agilo's robot as simulator parameters."""
    return pioneer_params(agilo_ir)


@pytest.fixture(scope="session")
def make_log(agilo_ir: ProjectIR) -> MakeLog:
    """Write a JSON Lines log in agilo's units of PioneerSim (or of a first-order lag)
    driven by random commands within agilo's command bounds."""

    def make(
        path: Path,
        params: PioneerParams,
        seed: int,
        episodes: int = 12,
        steps: int = 150,
        lag: bool = False,
        max_v: float = 1.2,
        max_omega: float = 7.0,
    ) -> Path:
        rng = np.random.default_rng(seed)
        c_v, c_w = synth.random_commands(rng, steps, episodes, max_v, max_omega)
        if lag:
            trace = synth.simulate_lag(params, c_v, c_w, rng)
        else:
            trace = synth.simulate_pioneer(params, c_v, c_w, rng)
        return synth.write_log(path, agilo_ir, synth.experiences(agilo_ir, trace))

    return make
