"""Bind a project's state variables to the simulator's quantities by physical meaning."""

from __future__ import annotations

from collections.abc import Mapping
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.errors import SimError
from rpllearn.sim.pioneer import Percept, PioneerParams

__all__ = ["Binding", "pioneer_params"]

FloatArray = NDArray[np.float64]
PERCEPT_ROLES = ("x", "y", "theta", "v", "omega")
COMMAND_ROLES = ("cmd_v", "cmd_omega")


def pioneer_params(ir: ProjectIR) -> PioneerParams:
    """Simulator parameters from the project's Robot and World documents (SI)."""
    r = ir.robot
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
    )
    params.validate()
    return params


class Binding:
    """State variable <-> simulator quantity, from each variable's meaning and dim."""

    def __init__(self, ir: ProjectIR, state_module: ModuleType) -> None:
        self.ir = ir
        self.state_module = state_module
        self.observed: dict[str, str] = {}  # variable -> percept role
        self.commanded: dict[str, str] = {}  # variable -> command role
        for v in ir.variables:
            if v.role in PERCEPT_ROLES and v.observable:
                self.observed[v.name] = v.role
            elif v.role in COMMAND_ROLES and v.controllable:
                self.commanded[v.name] = v.role
            else:
                dim = f" {v.dim}" if v.dim else ""
                raise SimError(
                    f"state variable '{v.name}' ({v.quantity}({v.entity}){dim}) has no "
                    f"counterpart in the differential-drive simulator; it simulates "
                    f"position(robot) x/y, orientation(robot), velocity(robot) "
                    f"translational/rotational and command(robot) translational/rotational"
                )
        roles = set(self.commanded.values())
        if roles != set(COMMAND_ROLES):
            missing = ", ".join(sorted(set(COMMAND_ROLES) - roles))
            raise SimError(f"the simulator needs commands for: {missing}")
        self.command_var = {role: var for var, role in self.commanded.items()}
        self.pose_var = {role: var for var, role in self.observed.items()}

    def state(self, percept: Percept, commands: Mapping[str, FloatArray]) -> Any:
        """The generated `State` of every lane: perceived values and the commands in force."""
        values: dict[str, FloatArray] = {}
        for var, role in self.observed.items():
            values[var] = getattr(percept, role)
        values.update({var: commands[var] for var in self.commanded})
        return self.state_module.state_from_mapping(values)

    def commands_si(self, commands: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """(translational, rotational) commands for the simulator."""
        return commands[self.command_var["cmd_v"]], commands[self.command_var["cmd_omega"]]
