"""Lowering the Robot and World documents, at most one of each, together into the simulated
robot's parameters in SI; a project without them gets the defaults of the models."""

from __future__ import annotations

from rpllearn import catalog
from rpllearn.compiler.ir import BallIR, RobotIR
from rpllearn.compiler.lower.context import LowerContext
from rpllearn.spec import models as m
from rpllearn.spec.project import parse_quantity, robot_si

__all__ = ["lower_robot"]


def _si(text: str) -> float:
    """A quantity the checker has parsed, in SI."""
    return parse_quantity(text).si


def lower_robot(ctx: LowerContext) -> RobotIR:
    """The robot in its world; the command latency in control cycles (whole: E046)."""
    robot = ctx.project.one(m.Robot)
    world = ctx.project.one(m.World)
    r = robot.model if robot else m.Robot(kind="Robot", name="pioneer_default")
    w = world.model if world else m.World(kind="World", name="field_default")
    cycle = _si(r.control_cycle)
    fields = robot_si(r)
    assert fields is not None  # the checker parsed every quantity
    return RobotIR(
        name=r.name,
        control_cycle=cycle,
        wheel_base=_si(r.wheel_base),
        max_wheel_speed=_si(r.max_wheel_speed),
        max_trans_accel=_si(r.max_trans_accel),
        max_rot_accel=_si(r.max_rot_accel),
        latency_cycles=round(_si(r.command_latency) / cycle),
        actuation_noise=r.actuation_noise,
        perception_noise_xy=_si(r.perception_noise_xy),
        perception_noise_theta=_si(r.perception_noise_theta),
        perception_noise_v=_si(r.perception_noise_v),
        perception_noise_omega=_si(r.perception_noise_omega),
        field_x=(_si(w.x_range[0]), _si(w.x_range[1])),
        field_y=(_si(w.y_range[0]), _si(w.y_range[1])),
        limits=tuple((lim.name, lim.derive(fields)) for lim in catalog.ROBOT_LIMITS),
        trans_command=r.trans_command,
        rot_command=r.rot_command,
        robot_radius=fields["robot_radius"],
        kick_reach=fields["kick_reach"],
        kick_angle=fields["kick_angle"],
        max_kick_speed=fields["max_kick_speed"],
        ball=None if w.ball is None else _ball(w.ball),
    )


def _ball(ball: m.Ball) -> BallIR:
    """The world's ball, when it has one."""
    return BallIR(
        radius=_si(ball.radius),
        rolling_friction=_si(ball.rolling_friction),
        wall_restitution=ball.wall_restitution,
        perception_noise=_si(ball.perception_noise),
    )
