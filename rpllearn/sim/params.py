"""The parameters of the simulated robots, their field and its ball (SI units), validated.

:class:`PioneerParams` describes one Pioneer I robot model shared by every lane (control
cycle, wheel base and limits, command latency and modes, noise, field bounds) and
:class:`BallParams` the ball and the kicker; the failure codes name why a lane stopped.
:mod:`rpllearn.sim` re-exports them (its ``__all__`` lists them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rpllearn.errors import SimError

FAILURE_NONE = 0
FAILURE_NONFINITE_COMMAND = 1
FAILURE_NONFINITE_STATE = 2
#: Names of the failure reason codes stored in :attr:`PioneerSim.failure`, indexed by code.
FAILURE_REASONS: tuple[str, ...] = ("none", "non-finite command", "non-finite state")


def clock_rate(control_cycle: float) -> int:
    """The control cycles a second when they are a whole number (10 for 0.1 s), else 0.

    The simulator's clock counts cycles: ``k / rate`` s is the decimal that ``k`` cycles make
    (``3 / 10`` is the ``0.3`` a spec writes), where a sum of cycles drifts from it by its
    round-off; without a whole rate the time is ``k * control_cycle``.
    """
    rate = round(1.0 / control_cycle)
    return rate if rate >= 1 and abs(rate * control_cycle - 1.0) < 1e-12 else 0


#: The values of :attr:`PioneerParams.trans_command` and :attr:`PioneerParams.rot_command`.
COMMAND_MODES: tuple[str, ...] = ("velocity", "acceleration")


def _check(owner: str, name: str, value: float, low: float, high: float, strict: bool) -> None:
    # A finite real in [low, high] (or (low, high] when strict).
    ok = _is_real(value) and math.isfinite(value)
    if ok:
        v = float(value)
        ok = (v > low if strict else v >= low) and v <= high
    if not ok:
        lo = "(" if strict else "["
        raise SimError(f"{owner}.{name} must be finite and in {lo}{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class BallParams:
    """The ball of the field and the robots' kicker (SI units)."""

    radius: float = 0.11  # m
    rolling_friction: float = 0.4  # m/s^2, the deceleration of a rolling ball
    wall_restitution: float = 0.5  # share of the speed across a wall kept by a bounce
    perception_noise: float = 0.02  # m std-dev of its perceived x, y; m/s of its vx, vy
    kick_reach: float = 0.12  # m, the gap between the robot's front and the ball it reaches
    kick_angle: float = math.pi / 6.0  # rad, the widest bearing of a ball that can be kicked
    max_kick_speed: float = 3.0  # m/s

    def validate(self) -> None:
        """Raise :class:`SimError` unless every parameter describes a possible ball."""
        inf = math.inf
        _check("BallParams", "radius", self.radius, 0.0, inf, True)
        _check("BallParams", "rolling_friction", self.rolling_friction, 0.0, inf, False)
        _check("BallParams", "wall_restitution", self.wall_restitution, 0.0, 1.0, False)
        _check("BallParams", "perception_noise", self.perception_noise, 0.0, inf, False)
        _check("BallParams", "kick_reach", self.kick_reach, 0.0, inf, False)
        _check("BallParams", "kick_angle", self.kick_angle, 0.0, math.pi, False)
        _check("BallParams", "max_kick_speed", self.max_kick_speed, 0.0, inf, True)


@dataclass(frozen=True)
class PioneerParams:
    """Physical and noise parameters of a Pioneer I robot and its field (SI units)."""

    control_cycle: float = 0.1  # s, one step
    wheel_base: float = 0.33  # m, distance between the wheels
    max_wheel_speed: float = 1.2  # m/s per wheel; translation and rotation compete for it
    max_trans_accel: float = 1.5  # m/s^2
    max_rot_accel: float = 6.0  # rad/s^2
    latency_cycles: int = 1  # commands take effect this many cycles later
    actuation_noise: float = 0.02  # relative std-dev of each wheel speed
    perception_noise_xy: float = 0.005  # m std-dev of perceived x, y
    perception_noise_theta: float = 0.002  # rad
    perception_noise_v: float = 0.005  # m/s
    perception_noise_omega: float = 0.005  # rad/s
    field_x: tuple[float, float] = (-6.0, 6.0)  # m, (min, max)
    field_y: tuple[float, float] = (-4.0, 4.0)  # m, (min, max)
    trans_command: str = "velocity"  # or "acceleration" (m/s^2), see COMMAND_MODES
    rot_command: str = "velocity"  # or "acceleration" (rad/s^2)
    robot_radius: float = 0.25  # m, for the ball: kicking reach and pushing
    ball: BallParams | None = None  # no ball by default

    @property
    def clock_rate(self) -> int:
        """The control cycles a second, when whole (see :func:`clock_rate`), else 0."""
        return clock_rate(self.control_cycle)

    def validate(self) -> None:
        """Raise :class:`SimError` unless every parameter describes a possible robot."""
        positive = {
            "control_cycle": self.control_cycle,
            "wheel_base": self.wheel_base,
            "max_wheel_speed": self.max_wheel_speed,
            "max_trans_accel": self.max_trans_accel,
            "max_rot_accel": self.max_rot_accel,
        }
        for name, value in positive.items():
            if not _is_real(value) or not math.isfinite(value) or value <= 0.0:
                raise SimError(f"PioneerParams.{name} must be finite and > 0, got {value!r}")
        non_negative = {
            "actuation_noise": self.actuation_noise,
            "perception_noise_xy": self.perception_noise_xy,
            "perception_noise_theta": self.perception_noise_theta,
            "perception_noise_v": self.perception_noise_v,
            "perception_noise_omega": self.perception_noise_omega,
        }
        for name, value in non_negative.items():
            if not _is_real(value) or not math.isfinite(value) or value < 0.0:
                raise SimError(f"PioneerParams.{name} must be finite and >= 0, got {value!r}")
        lat = self.latency_cycles
        if isinstance(lat, bool) or not isinstance(lat, int | np.integer) or lat < 0:
            raise SimError(f"PioneerParams.latency_cycles must be an int >= 0, got {lat!r}")
        for name, bounds in (("field_x", self.field_x), ("field_y", self.field_y)):
            if (
                len(bounds) != 2
                or not all(_is_real(b) and math.isfinite(b) for b in bounds)
                or not bounds[0] < bounds[1]
            ):
                raise SimError(
                    f"PioneerParams.{name} must be finite (min, max) with min < max, got {bounds!r}"
                )
        for name, mode in (
            ("trans_command", self.trans_command),
            ("rot_command", self.rot_command),
        ):
            if not isinstance(mode, str) or mode not in COMMAND_MODES:
                raise SimError(
                    f"PioneerParams.{name} must be one of {', '.join(COMMAND_MODES)}, got {mode!r}"
                )
        _check("PioneerParams", "robot_radius", self.robot_radius, 0.0, math.inf, True)
        if self.ball is not None:
            if not isinstance(self.ball, BallParams):
                raise SimError(
                    f"PioneerParams.ball must be BallParams or None, got {type(self.ball).__name__}"
                )
            self.ball.validate()
            for name, (lo, hi) in (("field_x", self.field_x), ("field_y", self.field_y)):
                if not hi - lo > 2.0 * self.ball.radius:
                    raise SimError(f"PioneerParams.{name} is too narrow for the ball")


def _is_real(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
