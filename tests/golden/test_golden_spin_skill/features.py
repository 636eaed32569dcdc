# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""Feature languages: vectorized feature functions over lanes (SI in, SI out)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn import planlib

from .state import FloatArray, State

__all__ = [
    "LANGUAGES",
    "SpinFeatures",
    "spin_features",
]


@dataclass(frozen=True, slots=True)
class SpinFeatures:
    """Features of `spin_features`, SI."""

    turned: FloatArray  # angle_diff(heading, initial(heading)), declared in rad
    drift: FloatArray  # hypot(px - initial(px), py - initial(py)), declared in cm
    duration: FloatArray  # t - t_start, declared in ms


def spin_features(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> SpinFeatures:
    """Compute `spin_features` for state `s`, relative to the initial state `s0` (and
    the final state `sf` of the episode and the time `tf` it ended; `s` and `t` by
    default, as for a routine's goal).
    """
    # tests/data/spin_skill/model.yaml:18: angle_diff(heading, initial(heading))
    f_turned = np.broadcast_to(
        planlib.wrap_angle(s.heading - s0.heading), t.shape
    ).astype(np.float64)
    # tests/data/spin_skill/model.yaml:19: hypot(px - initial(px), py - initial(py))
    f_drift = np.broadcast_to(np.hypot((s.px - s0.px), (s.py - s0.py)), t.shape).astype(
        np.float64
    )
    # tests/data/spin_skill/model.yaml:20: t - t_start
    f_duration = np.broadcast_to(t - t_start, t.shape).astype(np.float64)
    return SpinFeatures(
        turned=f_turned,
        drift=f_drift,
        duration=f_duration,
    )


# Each computes its features from (s, s0, t, t_start) and, optionally, the final state
# and time.
LANGUAGES: dict[str, Callable[..., object]] = {
    "spin_features": spin_features,
}
