# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""Feature languages: vectorized feature functions over lanes (SI in, SI out)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from rpllearn import planlib

from .state import FloatArray, State

__all__ = [
    "LANGUAGES",
    "SinkFeatures",
    "sink_features",
]


@dataclass(frozen=True, slots=True)
class SinkFeatures:
    """Features of `sink_features`, SI."""

    dx: FloatArray  # x - initial(x), declared in cm
    dist: FloatArray  # sqrt(dx**2 + (y - initial(y))**2), declared in m
    # wrap_angle(atan2(y - initial(y), x - initial(x)) - initial(yaw)), declared in deg
    bearing: FloatArray
    speed_ratio: FloatArray  # clip(v / 1 m/s, 0, 2), declared in 1
    # max(abs(sin(yaw)), cos(yaw), 0.1) * exp(-dist / 1 m) + log(1 + abs(sign(w))),
    # declared in 1
    shaped: FloatArray
    heading_change: FloatArray  # angle_diff(yaw, initial(yaw)), declared in rad
    near: FloatArray  # min(dist, 3 m) if dist > 0.5 m else 0 m, declared in mm
    elapsed: FloatArray  # t - initial(t), declared in ms


def sink_features(
    s: State,
    s0: State,
    t: FloatArray,
    t_start: FloatArray,
    sf: State | None = None,
    tf: FloatArray | None = None,
) -> SinkFeatures:
    """Compute `sink_features` for state `s`, relative to the initial state `s0` (and
    the final state `sf` of the episode and the time `tf` it ended; `s` and `t` by
    default, as for a routine's goal).
    """
    # tests/compiler/data/kitchen_sink/state.yaml:22: x - initial(x)
    f_dx = np.broadcast_to(s.x - s0.x, t.shape).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:23: sqrt(dx**2 + (y - initial(y))**2)
    f_dist = np.broadcast_to(
        np.sqrt(np.power(f_dx, 2.0) + np.power((s.y - s0.y), 2.0)), t.shape
    ).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:24: wrap_angle(atan2(y - initial(y), x
    # - initial(x)) - initial(yaw))
    f_bearing = np.broadcast_to(
        planlib.wrap_angle(np.arctan2((s.y - s0.y), (s.x - s0.x)) - s0.yaw), t.shape
    ).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:25: clip(v / 1 m/s, 0, 2)
    f_speed_ratio = np.broadcast_to(np.clip((s.v / 1.0), 0.0, 2.0), t.shape).astype(
        np.float64
    )
    # tests/compiler/data/kitchen_sink/state.yaml:26: max(abs(sin(yaw)), cos(yaw), 0.1)
    # * exp(-dist / 1 m) + log(1 + abs(sign(w)))
    f_shaped = np.broadcast_to(
        (
            np.maximum(np.maximum(np.abs(np.sin(s.yaw)), np.cos(s.yaw)), 0.1)
            * np.exp((-f_dist) / 1.0)
        )
        + np.log(1.0 + np.abs(np.sign(s.w))),
        t.shape,
    ).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:27: angle_diff(yaw, initial(yaw))
    f_heading_change = np.broadcast_to(
        planlib.wrap_angle(s.yaw - s0.yaw), t.shape
    ).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:28: min(dist, 3 m) if dist > 0.5 m
    # else 0 m
    f_near = np.broadcast_to(
        np.where((f_dist > 0.5), np.minimum(f_dist, 3.0), 0.0), t.shape
    ).astype(np.float64)
    # tests/compiler/data/kitchen_sink/state.yaml:29: t - initial(t)
    f_elapsed = np.broadcast_to(t - t_start, t.shape).astype(np.float64)
    return SinkFeatures(
        dx=f_dx,
        dist=f_dist,
        bearing=f_bearing,
        speed_ratio=f_speed_ratio,
        shaped=f_shaped,
        heading_change=f_heading_change,
        near=f_near,
        elapsed=f_elapsed,
    )


# Each computes its features from (s, s0, t, t_start) and, optionally, the final state
# and time.
LANGUAGES: dict[str, Callable[..., object]] = {
    "sink_features": sink_features,
}
