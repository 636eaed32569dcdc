"""The interface every routine of a control task implements, and access to state by role.

A routine runs on many lanes at once. Each control cycle the runner hands it the (perceived)
state and the goal of every lane, as the generated `State` and goal dataclasses of the plan
package, and it returns the commands: SI arrays keyed by command variable. A routine that
knows when it is done (a turn at its heading, a curve at its end) says so in `finished`, so
that a sequence can move on to its next step.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ControlTaskIR, ProjectIR
from rpllearn.errors import CompileError

__all__ = ["Commands", "Roles", "Routine", "RoutineFactory"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
#: Commands of every lane, SI, by command variable; a routine may leave some out (they are 0).
Commands = dict[str, FloatArray]


class Routine(Protocol):
    """A routine over `n` lanes; `s` is the generated `State`, `g` the task's goal."""

    def start(self, mask: BoolArray, s: Any, g: Any, t: FloatArray) -> None:
        """(Re)start the masked lanes from state `s` (e.g. lay a curve from their pose)."""

    def step(self, s: Any, g: Any, t: FloatArray) -> Commands:
        """The commands of every lane for this control cycle."""

    def finished(self, s: Any, g: Any, t: FloatArray) -> BoolArray:
        """Lanes on which the routine is done by its own criterion (never, for most)."""

    def curves(self) -> NDArray[np.float64] | None:
        """Paths it follows, for plots: ``(n, k, 2)`` points per lane, or None."""


#: Makes a routine for `n` lanes of a task.
RoutineFactory = Callable[[int], Routine]


@dataclass(frozen=True)
class Roles:
    """Which state variable denotes each simulated quantity (role), and which goal parameter
    of a task binds it."""

    state: Mapping[str, str]  # role -> state variable
    commands: Mapping[str, str]  # command role -> state variable

    @classmethod
    def of(cls, ir: ProjectIR) -> Roles:
        """The roles of a project's state variables."""
        state = {v.role: v.name for v in ir.variables if v.role and v.observable}
        commands = {v.role: v.name for v in ir.variables if v.role and v.controllable}
        return cls(state, commands)

    def get(self, s: Any, role: str) -> FloatArray:
        """The value of the state variable with this role."""
        value: FloatArray = getattr(s, self.state[role])
        return value

    def goal_params(self, ir: ProjectIR, task: ControlTaskIR) -> dict[str, str]:
        """Role -> goal parameter of `task`, for goals binding simulated quantities."""
        role_of = {v.name: v.role for v in ir.variables}
        out: dict[str, str] = {}
        for g in task.goal:
            role = role_of.get(g.binds)
            if role is not None:
                out.setdefault(role, g.name)
        return out

    def goal(self, ir: ProjectIR, task: ControlTaskIR, g: Any, role: str) -> FloatArray:
        """The goal value of `task` for a role."""
        params = self.goal_params(ir, task)
        if role not in params:
            raise CompileError(f"control task '{task.name}' has no goal for '{role}'")
        value: FloatArray = getattr(g, params[role])
        return value

    def command(self, role: str, value: FloatArray) -> Commands:
        """A command for the variable of a command role (empty if the project has none)."""
        var = self.commands.get(role)
        return {} if var is None else {var: value}
