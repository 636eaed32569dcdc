"""Lowering the StateVariables document: each variable with its SI factor and simulated role,
and each composite variable with its parts.

A project has exactly one; the percept and control vectors are copied into the project IR.
"""

from __future__ import annotations

from rpllearn.compiler.ir import CompositeIR, VariableIR
from rpllearn.compiler.lower.context import LowerContext
from rpllearn.spec import models as m
from rpllearn.spec.project import variable_role
from rpllearn.spec.units import si_factor

__all__ = ["lower_composites", "lower_variables"]


def lower_variables(ctx: LowerContext) -> tuple[VariableIR, ...]:
    """The project's state variables, in declaration order."""
    return tuple(_variable(ctx, v) for v in ctx.state.model.variables)


def lower_composites(ctx: LowerContext) -> tuple[CompositeIR, ...]:
    """The project's composite variables, in declaration order (their parts are checked)."""
    return tuple(
        CompositeIR(name=c.name, meaning=c.meaning, parts=tuple(c.of))
        for c in ctx.state.model.composites
    )


def _variable(ctx: LowerContext, v: m.StateVariable) -> VariableIR:
    """One variable; its meaning `quantity(entity)` is split into its two parts."""
    quantity, _, rest = v.meaning.partition("(")
    quantity = quantity.strip()
    entity = rest.rstrip(") ").strip()
    f = si_factor(ctx.units[v.name])
    simulated = variable_role(v)
    return VariableIR(
        name=v.name,
        quantity=quantity,
        entity=entity,
        dim=v.dim,
        unit=v.unit,
        si_factor=f,
        observable=v.observable,
        controllable=v.controllable,
        bounds_si=(v.bounds[0] * f, v.bounds[1] * f) if v.bounds else None,
        role=simulated.role if simulated is not None else None,
    )
