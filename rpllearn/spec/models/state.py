"""The state variables and the feature language."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, StrictBool, StrictFloat

from rpllearn.spec.models.base import Expr, Ident, Unit, _Model

__all__ = ["CompositeVariable", "Feature", "FeatureLanguage", "StateVariable", "StateVariables"]


# --- state variables (paper 3.1) -------------------------------------------------------


class StateVariable(_Model):
    """A program variable with a physical meaning: `declare state vars`."""

    name: Ident
    """the variable's name, used in every expression"""
    meaning: str = Field(description="physical meaning, e.g. position(robot)")
    dim: str | None = Field(None, description="dimension/orientation: x, y, translational, ...")
    unit: Unit
    """the unit the spec writes the variable's values in (any unit of the meaning's dimension)"""
    observable: StrictBool = False
    """the routines and the critic perceive it"""
    controllable: StrictBool = False
    """the routines command it"""
    bounds: tuple[StrictFloat, StrictFloat] | None = None
    """[low, high] in `unit`: the values a learned routine's commands are clipped to"""
    description: str | None = None
    """free text"""


class CompositeVariable(_Model):
    """A named tuple of scalar state variables, such as a 2-D position or a pose."""

    name: Ident
    """the composite's name"""
    meaning: str | None = None
    """its physical meaning, e.g. pose(robot)"""
    of: list[Ident] = Field(min_length=2)
    """the scalar state variables it is made of, in order"""


class StateVariables(_Model):
    """The state variables with the percept and control signal vectors."""

    kind: Literal["StateVariables"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    variables: list[StateVariable] = Field(min_length=1)
    """the state variables"""
    composites: list[CompositeVariable] = Field(default=[])
    """named tuples of state variables (a 2-D position, a pose): their names are taken (no
    feature, parameter or goal may reuse one) and their parts are two or more distinct state
    variables; the generated `State` has a property of each name
    stacking its parts on a last axis (n_lanes, k), SI, and `COMPOSITES` lists its parts"""
    percept_vector: list[Ident] = Field(min_length=1)
    """the observable variables the simulator reports each control cycle"""
    control_vector: list[Ident] = Field(min_length=1)
    """the controllable variables a routine sets each control cycle"""


# --- feature language (3.2) ------------------------------------------------------------


class Feature(_Model):
    """A named feature: an expression over the state variables and earlier features."""

    name: Ident
    """the feature's name"""
    expr: Expr
    """an expression over the state variables (their initial() and final() values too), t,
    t_start and earlier features; not over parameters: a language serves every class"""
    unit: Unit
    """the unit the feature is stored in; it must fit the expression's dimension"""
    description: str | None = None
    """free text"""


class FeatureLanguage(_Model):
    """`define feature language`."""

    kind: Literal["FeatureLanguage"]
    """the document kind"""
    name: Ident
    """the document's name, unique in the project"""
    description: str | None = None
    """free text"""
    features: list[Feature] = Field(min_length=1)
    """the features, each may read the ones before it"""
