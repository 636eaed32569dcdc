"""Checks of the `StateVariables` document: units, physical meanings and the two vectors.

Every state variable denotes a quantity the simulator provides (:mod:`rpllearn.catalog`),
in a unit of its dimension (an acceleration for a command the `Robot` gives in acceleration
mode); commands are controllable and percepts observable; no quantity is denoted twice.
The units found here are the context of every expression of the other documents.
"""

from __future__ import annotations

from typing import Any, Final

import pint

from rpllearn import catalog
from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext, article, did_you_mean
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.units import dimension_name

__all__ = ["check_state"]


def check_state(ctx: CheckContext, doc: Checked[m.StateVariables]) -> None:
    """Every check of the project's state variables; their units go to `ctx`."""
    for i, var in enumerate(doc.model.variables):
        _variable(ctx, doc, ("variables", i), var)
    _composites(ctx, doc)
    _vectors(ctx, doc)


def _variable(ctx: CheckContext, doc: Checked[Any], path: PathT, var: m.StateVariable) -> None:
    """One state variable: a new name, its unit, its meaning, observable or controllable,
    its bounds."""
    if var.name in ctx.state or var.name in ("t", "t_start"):
        ctx.err(doc, "E020", f"state variable '{var.name}' is defined twice", (*path, "name"))
        return
    ctx.state[var.name] = var
    unit = ctx.unit(doc, var.unit, (*path, "unit"))
    if unit is None:
        return
    ctx.units[var.name] = unit
    check_meaning(ctx, doc, path, var, unit)
    if not (var.observable or var.controllable):
        ctx.err(
            doc, "E034", f"'{var.name}' is neither observable nor controllable", (*path, "name")
        )
    if var.bounds is not None and not var.bounds[0] < var.bounds[1]:
        ctx.err(
            doc,
            "E035",
            f"bounds {list(var.bounds)} are empty or inverted: write [low, high]",
            (*path, "bounds"),
        )


def _composites(ctx: CheckContext, doc: Checked[m.StateVariables]) -> None:
    """A composite has a name of its own and is made of state variables."""
    for i, comp in enumerate(doc.model.composites):
        what = ctx.taken(comp.name)
        if what is not None:
            ctx.err(doc, "E020", f"'{comp.name}' is already {what}", ("composites", i, "name"))
        for j, part in enumerate(comp.of):
            if part in comp.of[:j]:
                ctx.err(
                    doc,
                    "E020",
                    f"'{part}' is a part of composite '{comp.name}' twice",
                    ("composites", i, "of", j),
                )
            else:
                ctx.var_ref(doc, ("composites", i, "of", j), part)
        ctx.composites.setdefault(comp.name, tuple(comp.of))


#: Each vector of the document, the code of its error, what it is called and what each of
#: its variables must be.
_VECTORS: Final = (
    ("percept_vector", "E032", "the percept vector", "observable"),
    ("control_vector", "E033", "the control signal vector", "controllable"),
)


def _vectors(ctx: CheckContext, doc: Checked[m.StateVariables]) -> None:
    """The percept vector holds observable variables, the control vector controllable ones."""
    for key, code, vector, needed in _VECTORS:
        for j, name in enumerate(getattr(doc.model, key)):
            var = ctx.var_ref(doc, (key, j), name)
            if var is not None and not getattr(var, needed):
                ctx.err(
                    doc,
                    code,
                    f"'{name}' is in {vector} but is not {needed}",
                    (key, j),
                    length=len(name),
                )


def check_meaning(
    ctx: CheckContext, doc: Checked[Any], path: PathT, var: m.StateVariable, unit: pint.Unit
) -> None:
    """The meaning must be one the simulator provides (rpllearn.catalog), in its units."""
    q = _simulated(ctx, doc, path, var)
    if q is None:
        return
    world = ctx.p.one(m.World)
    if q.entity == "ball" and (world is None or world.model.ball is None):
        where = f"World '{world.name}'" if world else "the default World"
        ctx.err(
            doc,
            "E030",
            f"'{var.name}' is a quantity of the ball, but {where} has no ball: declare one "
            "under 'ball:'",
            (*path, "meaning"),
            length=len(var.meaning),
        )
    _unit_fits(ctx, doc, path, var, unit, q)
    _commanded_or_perceived(ctx, doc, path, var, q)
    first = ctx.roles.setdefault(q.role, var.name)
    if first != var.name:
        ctx.err(
            doc,
            "E020",
            f"'{var.name}' denotes {q.meaning} like '{first}': one state variable a quantity",
            (*path, "meaning"),
        )


def _simulated(
    ctx: CheckContext, doc: Checked[Any], path: PathT, var: m.StateVariable
) -> catalog.Quantity | None:
    """The simulated quantity the meaning (and dim) names; None after an E030."""
    parts = catalog.parse_meaning(var.meaning)
    kinds = list(dict.fromkeys(q.quantity for q in catalog.QUANTITIES))
    mpath: PathT = (*path, "meaning")
    if parts is None or parts[0] not in kinds:
        quantity = parts[0] if parts else var.meaning
        alias = catalog.MEANING_HINTS.get(quantity)
        hint = f"; did you mean '{alias}'?" if alias else did_you_mean(quantity, kinds)
        ctx.err(
            doc,
            "E030",
            f"unknown physical meaning '{var.meaning}'; write quantity(entity) with one "
            f"of: {', '.join(kinds)}{hint}",
            mpath,
            length=len(var.meaning),
        )
        return None
    quantity, entity = parts
    if entity not in catalog.ENTITIES:
        hint = did_you_mean(entity, catalog.ENTITIES)
        ctx.err(
            doc,
            "E030",
            f"the simulator knows no entity '{entity}'{hint} (entities: "
            f"{', '.join(catalog.ENTITIES)})",
            mpath,
            length=len(var.meaning),
        )
        return None
    q = catalog.role_of(quantity, entity, var.dim)
    if q is None:
        same = [c.meaning for c in catalog.QUANTITIES if c.entity == entity]
        dim = f" with dim '{var.dim}'" if var.dim else " without a dim"
        ctx.err(
            doc,
            "E030",
            f"the simulator provides no {quantity}({entity}){dim}; of the {entity} it "
            f"provides: {'; '.join(same)}",
            (*path, "dim" if var.dim is not None else "meaning"),
        )
    return q


def _unit_fits(
    ctx: CheckContext,
    doc: Checked[Any],
    path: PathT,
    var: m.StateVariable,
    unit: pint.Unit,
    q: catalog.Quantity,
) -> None:
    """The unit is of the quantity's dimension (for a command, in the Robot's mode)."""
    expected = q.dimension
    robot = ctx.p.one(m.Robot)
    mode_field = catalog.COMMAND_MODES.get(q.role)
    accelerating = (
        mode_field is not None
        and robot is not None
        and getattr(robot.model, mode_field) == "acceleration"
    )
    if accelerating and q.accel_dimension:
        expected = q.accel_dimension
    if dimension_name(unit) != expected:
        dim = f" ({var.dim})" if var.dim else ""
        ctx.err(
            doc,
            "E031",
            f"unit '{var.unit}' is {article(dimension_name(unit))}, but "
            f"{article(q.quantity)}{dim} is {article(expected)}",
            (*path, "unit"),
        )


def _commanded_or_perceived(
    ctx: CheckContext, doc: Checked[Any], path: PathT, var: m.StateVariable, q: catalog.Quantity
) -> None:
    """A command is controllable; a perceived quantity is not."""
    if q.command and var.observable and not var.controllable:
        ctx.err(
            doc,
            "E033",
            f"'{var.name}' is a command ({q.meaning}): declare it controllable",
            (*path, "name"),
        )
    if not q.command and var.controllable:
        ctx.err(
            doc,
            "E033",
            f"'{var.name}' ({q.meaning}) is perceived, not commanded: it cannot be controllable",
            (*path, "name"),
        )
