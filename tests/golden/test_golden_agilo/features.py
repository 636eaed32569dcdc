# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
"""Feature languages: vectorized feature functions over lanes (SI in, SI out)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn import planlib

from .state import FloatArray, State

__all__ = [
    "LANGUAGES",
    "NavFeatures",
    "nav_features",
]


@dataclass(frozen=True, slots=True)
class NavFeatures:
    """Features of `nav_features`, SI."""

    d: FloatArray  # hypot(x - initial(x), y - initial(y)), declared in m
    # angle_diff(atan2(y - initial(y), x - initial(x)), initial(theta)), declared in deg
    phi: FloatArray
    dtheta: FloatArray  # angle_diff(theta, initial(theta)), declared in deg
    elapsed: FloatArray  # t - t_start, declared in s


def nav_features(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> NavFeatures:
    """Compute `nav_features` for state `s`, relative to the initial state `s0` (and the
    final state `sf` of the episode and the time `tf` it ended; `s` and `t` by default,
    as for a routine's goal).
    """
    # specs/agilo/features.yaml:9: hypot(x - initial(x), y - initial(y))
    f_d = np.broadcast_to(np.hypot((s.x - s0.x), (s.y - s0.y)), t.shape).astype(
        np.float64
    )
    # specs/agilo/features.yaml:13: angle_diff(atan2(y - initial(y), x - initial(x)),
    # initial(theta))
    f_phi = np.broadcast_to(
        planlib.wrap_angle(np.arctan2((s.y - s0.y), (s.x - s0.x)) - s0.theta), t.shape
    ).astype(np.float64)
    # specs/agilo/features.yaml:17: angle_diff(theta, initial(theta))
    f_dtheta = np.broadcast_to(planlib.wrap_angle(s.theta - s0.theta), t.shape).astype(
        np.float64
    )
    # specs/agilo/features.yaml:21: t - t_start
    f_elapsed = np.broadcast_to(t - t_start, t.shape).astype(np.float64)
    return NavFeatures(
        d=f_d,
        phi=f_phi,
        dtheta=f_dtheta,
        elapsed=f_elapsed,
    )


# Each computes its features from (s, s0, t, t_start) and, optionally, the final state
# and time.
LANGUAGES: dict[str, Callable[..., object]] = {
    "nav_features": nav_features,
}
