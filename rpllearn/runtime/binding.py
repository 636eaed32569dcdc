"""Bind a project's state variables to the simulator's quantities by physical meaning.

Every state variable denotes one quantity of :data:`rpllearn.catalog.QUANTITIES` (the
checker makes sure of it); percepts are read from the simulator's `Percept` by their role,
commands handed to its `step` by theirs, and a command no state variable gives takes the
catalog's default.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn import catalog
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.plan_package import StateModule
from rpllearn.errors import SimError
from rpllearn.sim.pioneer import BallParams, Percept, PioneerParams, PioneerSim

__all__ = ["Binding", "pioneer_params"]

FloatArray = NDArray[np.float64]
COMMAND_ROLES = tuple(q.role for q in catalog.QUANTITIES if q.command)


def pioneer_params(ir: ProjectIR) -> PioneerParams:
    """Simulator parameters from the project's Robot and World documents (SI)."""
    r = ir.robot
    ball = None
    if r.ball is not None:
        ball = BallParams(
            radius=r.ball.radius,
            rolling_friction=r.ball.rolling_friction,
            wall_restitution=r.ball.wall_restitution,
            perception_noise=r.ball.perception_noise,
            kick_reach=r.kick_reach,
            kick_angle=r.kick_angle,
            max_kick_speed=r.max_kick_speed,
        )
    params = PioneerParams(
        control_cycle=r.control_cycle,
        wheel_base=r.wheel_base,
        max_wheel_speed=r.max_wheel_speed,
        max_trans_accel=r.max_trans_accel,
        max_rot_accel=r.max_rot_accel,
        latency_cycles=r.latency_cycles,
        actuation_noise=r.actuation_noise,
        perception_noise_xy=r.perception_noise_xy,
        perception_noise_theta=r.perception_noise_theta,
        perception_noise_v=r.perception_noise_v,
        perception_noise_omega=r.perception_noise_omega,
        field_x=r.field_x,
        field_y=r.field_y,
        trans_command=r.trans_command,
        rot_command=r.rot_command,
        robot_radius=r.robot_radius,
        ball=ball,
    )
    params.validate()
    return params


class Binding:
    """State variable <-> simulator quantity, from each variable's meaning and dim."""

    def __init__(self, ir: ProjectIR, state_module: StateModule) -> None:
        self.ir = ir
        self.state_module = state_module
        self.observed: dict[str, str] = {}  # variable -> percept role
        self.commanded: dict[str, str] = {}  # variable -> command role
        for v in ir.variables:
            q = catalog.BY_ROLE.get(v.role) if v.role else None
            if q is not None and q.command and v.controllable:
                self.commanded[v.name] = q.role
            elif q is not None and not q.command and v.observable:
                self.observed[v.name] = q.role
            else:
                dim = f" {v.dim}" if v.dim else ""
                raise SimError(
                    f"state variable '{v.name}' ({v.quantity}({v.entity}){dim}) has no "
                    f"counterpart in the simulator; it simulates "
                    + "; ".join(q.meaning for q in catalog.QUANTITIES)
                )
        self.command_var = {role: var for var, role in self.commanded.items()}
        self.pose_var = {role: var for var, role in self.observed.items()}

    def state(self, percept: Percept, commands: Mapping[str, FloatArray]) -> Any:
        """The generated `State` of every lane: perceived values and the commands in force."""
        values: dict[str, FloatArray] = {}
        for var, role in self.observed.items():
            value = getattr(percept, role)
            if value is None:
                raise SimError(f"the simulator perceives no {role} for '{var}' (is there a ball?)")
            values[var] = value
        values.update({var: commands[var] for var in self.commanded})
        return self.state_module.state_from_mapping(values)

    def commands_si(self, commands: Mapping[str, FloatArray]) -> dict[str, FloatArray | float]:
        """Every command of the simulator by role; those no state variable gives take their
        default."""
        out: dict[str, FloatArray | float] = {}
        for role in COMMAND_ROLES:
            var = self.command_var.get(role)
            out[role] = commands[var] if var is not None else catalog.BY_ROLE[role].default
        return out

    def step(
        self,
        sim: PioneerSim,
        commands: Mapping[str, FloatArray],
        active: NDArray[np.bool_] | None = None,
    ) -> None:
        """Advance `sim` one cycle under the commands (0 on lanes outside `active`)."""
        c = self.commands_si(commands)
        if active is not None:
            c = {role: np.where(active, value, 0.0) for role, value in c.items()}
        sim.step(c["cmd_v"], c["cmd_omega"], kick=c["kick"] if self.has_kick else None)

    @property
    def has_kick(self) -> bool:
        """Whether some state variable commands the kick."""
        return "kick" in self.command_var
