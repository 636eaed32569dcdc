"""The simulator's documents: the robot and the world."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictFloat

from rpllearn.catalog import CommandMode
from rpllearn.spec.models.base import Ident, QuantityText, _Model

__all__ = ["Ball", "Robot", "World"]


# --- simulator -------------------------------------------------------------------------


class Robot(_Model):
    """Simulator parameters of a differential-drive robot (Pioneer I defaults)."""

    kind: Literal["Robot"]
    """the document kind"""
    name: Ident
    """the document's name"""
    description: str | None = None
    """free text"""
    control_cycle: QuantityText = "0.1 s"
    """the period of the control loop"""
    wheel_base: QuantityText = "0.33 m"
    """the distance between the wheels"""
    max_wheel_speed: QuantityText = "1.2 m/s"
    """the fastest a wheel turns"""
    max_trans_accel: QuantityText = "1.5 m/s**2"
    """the translational acceleration limit"""
    max_rot_accel: QuantityText = "6 rad/s**2"
    """the rotational acceleration limit"""
    command_latency: QuantityText = "0.1 s"
    """the delay before a command takes effect"""
    actuation_noise: StrictFloat = Field(0.02, ge=0, le=1)
    """relative standard deviation of the executed commands"""
    perception_noise_xy: QuantityText = "0.005 m"
    """standard deviation of the perceived position"""
    perception_noise_theta: QuantityText = "0.1 deg"
    """standard deviation of the perceived orientation"""
    perception_noise_v: QuantityText = "0.005 m/s"
    """standard deviation of the perceived translational velocity"""
    perception_noise_omega: QuantityText = "0.3 deg/s"
    """standard deviation of the perceived rotational velocity"""
    trans_command: CommandMode = Field(
        "velocity",
        description="the translational command is a velocity set-point (under the acceleration "
        "limit) or an acceleration",
    )
    rot_command: CommandMode = Field(
        "velocity", description="the rotational command: a velocity set-point or an acceleration"
    )
    robot_radius: QuantityText = Field("0.25 m", description="the robot's extent, for the ball")
    kick_reach: QuantityText = Field(
        "0.12 m", description="a kick reaches a ball this far in front of the robot's edge"
    )
    kick_angle: QuantityText = Field(
        "30 deg", description="a kick reaches a ball within this bearing from the heading"
    )
    max_kick_speed: QuantityText = Field("3 m/s", description="the fastest kick")


class Ball(_Model):
    """The ball on the field: it rolls with friction, bounces off the field's edges, is
    pushed by the robot and kicked."""

    radius: QuantityText = "0.11 m"
    """the ball's radius"""
    rolling_friction: QuantityText = Field("0.4 m/s**2", description="its deceleration")
    wall_restitution: StrictFloat = Field(0.5, ge=0, le=1)
    """the fraction of its speed the ball keeps when it bounces off an edge"""
    perception_noise: QuantityText = Field(
        "0.02 m",
        description="standard deviation of its perceived position (and of its velocity, in m/s)",
    )


class World(_Model):
    """The field the robots drive on, and the ball on it (if any)."""

    kind: Literal["World"]
    """the document kind"""
    name: Ident
    """the document's name"""
    description: str | None = None
    """free text"""
    x_range: tuple[QuantityText, QuantityText] = ("-6 m", "6 m")
    """the field's extent along x"""
    y_range: tuple[QuantityText, QuantityText] = ("-4 m", "4 m")
    """the field's extent along y"""
    ball: Ball | None = None
    """the ball, if the field has one"""
