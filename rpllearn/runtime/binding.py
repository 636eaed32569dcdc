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
from rpllearn.records import same_named
from rpllearn.sim import BallParams, Percept, PioneerParams, PioneerSim

__all__ = ["Binding", "pioneer_params"]

FloatArray = NDArray[np.float64]
COMMAND_ROLES = tuple(q.role for q in catalog.QUANTITIES if q.command)


def pioneer_params(ir: ProjectIR) -> PioneerParams:
    """Simulator parameters from the project's Robot and World documents (SI)."""
    r = ir.robot
    ball = None if r.ball is None else same_named(BallParams, r.ball, r)  # kick: the robot's
    params = same_named(PioneerParams, r, ball=ball)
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
