"""Simulator of Pioneer I differential-drive soccer robots, where experiences are collected.

:class:`PioneerSim` is the vectorized model (struct-of-arrays, lane axis first; commands as
velocities or accelerations; optionally a ball per lane, given :class:`BallParams`) and
:class:`PioneerReference` its plain-Python single-robot reference. The Gymnasium adapters
live in :mod:`rpllearn.sim.gym`, imported explicitly so that ``gymnasium`` is not imported
with this package.
"""

from __future__ import annotations

from rpllearn.angles import wrap_angle, wrap_angle_scalar
from rpllearn.sim.motion import Motion
from rpllearn.sim.params import (
    COMMAND_MODES,
    FAILURE_NONE,
    FAILURE_NONFINITE_COMMAND,
    FAILURE_NONFINITE_STATE,
    FAILURE_REASONS,
    BallParams,
    PioneerParams,
    clock_rate,
)
from rpllearn.sim.percept import Percept
from rpllearn.sim.pioneer import PioneerSim
from rpllearn.sim.reference import PioneerReference, ScalarPercept

__all__ = [
    "COMMAND_MODES",
    "FAILURE_NONE",
    "FAILURE_NONFINITE_COMMAND",
    "FAILURE_NONFINITE_STATE",
    "FAILURE_REASONS",
    "BallParams",
    "Motion",
    "Percept",
    "PioneerParams",
    "PioneerReference",
    "PioneerSim",
    "ScalarPercept",
    "clock_rate",
    "wrap_angle",
    "wrap_angle_scalar",
]
