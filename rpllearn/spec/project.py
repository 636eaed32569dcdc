"""A loaded spec project: its documents with their positions, parsed expressions, quantities.

The records every later stage reads from the front end; :mod:`rpllearn.spec.check` makes them.
A project indexes its documents by kind and by name once, so that resolving a reference
costs the same in a project of ten documents as in one of thousands. What the checks and the
compiler both read of a document is here too: the dimension of each quantity of a `Robot`
and its ball, a `Robot`'s quantities in SI, and the simulated quantity a state variable
denotes.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Final, Generic, TypeVar

import pint
from pydantic import BaseModel

from rpllearn import catalog
from rpllearn.errors import ExprError
from rpllearn.spec import models as m
from rpllearn.spec.expr import Expr
from rpllearn.spec.loader import RawDocument
from rpllearn.spec.units import parse_unit

if TYPE_CHECKING:
    from rpllearn.spec.check.digest import SpecDigests

__all__ = [
    "BALL_FIELDS",
    "ROBOT_FIELDS",
    "Checked",
    "PathT",
    "Quantity",
    "SpecProject",
    "parse_quantity",
    "robot_si",
    "variable_role",
]

_QUANTITY_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")

T = TypeVar("T", bound=BaseModel)
M = TypeVar("M", bound=BaseModel)
PathT = tuple[str | int, ...]


@dataclass(frozen=True)
class Quantity:
    """A number with its unit, as written in a spec."""

    value: float
    unit: pint.Unit

    @property
    def si(self) -> float:
        return float((self.value * self.unit).to_root_units().magnitude)


def parse_quantity(text: str | float) -> Quantity:
    """Parse `0.1 s` or `6 rad/s**2`; a bare number is dimensionless. Raises ExprError."""
    if isinstance(text, int | float):
        return Quantity(float(text), parse_unit(""))
    match = _QUANTITY_RE.match(text)
    if match is None:
        raise ExprError("E012", f"'{text}' is not a quantity such as '0.1 s'", 0, len(text))
    value = float(match.group(1))
    unit_text = match.group(2)
    try:
        unit = parse_unit(unit_text)
    except ExprError as exc:
        raise ExprError(exc.code, exc.message, match.start(2) + exc.offset, exc.length) from None
    return Quantity(value, unit)


@dataclass(frozen=True)
class Checked(Generic[M]):
    """A validated document with its source positions."""

    raw: RawDocument
    model: M

    @property
    def name(self) -> str:
        return self.raw.name


@dataclass
class SpecProject:
    """A loaded, consistent spec project: every document, its parsed expressions and units."""

    root: str
    files: tuple[str, ...]
    sha256: str
    documents: list[Checked[Any]]
    exprs: dict[tuple[str, PathT], Expr] = field(default_factory=dict)
    # distributions from logs: distribution -> parameter -> values (declared units)
    log_values: dict[str, dict[str, tuple[float, ...]]] = field(default_factory=dict)
    log_files: list[tuple[str, bytes]] = field(default_factory=list)  # read while checking
    digests: SpecDigests | None = None  # per file and document: what changed, if the hash did

    # Built on first use from `documents`, which are complete when the project is made;
    # plain dicts, so that a project pickles (Ray workers receive it with the package).
    _kinds: dict[type[BaseModel], Mapping[str, Checked[Any]]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )
    _names: dict[str, Checked[Any]] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def of_kind(self, model: type[T]) -> Mapping[str, Checked[T]]:
        """The documents of one kind by name, in spec order (of two of the same name, the
        later one, at the place of the first)."""
        found = self._kinds.get(model)
        if found is None:
            found = {d.name: d for d in self.documents if isinstance(d.model, model)}
            self._kinds[model] = found
        return found

    def named(self, name: str) -> Checked[Any] | None:
        """The first document of any kind with this name."""
        if self._names is None:
            self._names = {}
            for d in self.documents:
                self._names.setdefault(d.name, d)
        return self._names.get(name)

    def get(self, model: type[T], name: str) -> Checked[T]:
        return self.of_kind(model)[name]

    def one(self, model: type[T]) -> Checked[T] | None:
        """The first document of a kind there is one of (StateVariables, Robot, World)."""
        return next(iter(self.of_kind(model).values()), None)

    def expr(self, doc: Checked[Any], path: Sequence[str | int]) -> Expr:
        """The parsed expression at `path` of a document."""
        return self.exprs[(doc.name, tuple(path))]

    @property
    def n_documents(self) -> int:
        return len(self.documents)


#: The quantities of a `Robot` document with their dimensions.
ROBOT_FIELDS: Final[Mapping[str, str]] = MappingProxyType(
    {
        "control_cycle": "time",
        "wheel_base": "length",
        "max_wheel_speed": "length/time",
        "max_trans_accel": "length/time**2",
        "max_rot_accel": "angle/time**2",
        "command_latency": "time",
        "perception_noise_xy": "length",
        "perception_noise_theta": "angle",
        "perception_noise_v": "length/time",
        "perception_noise_omega": "angle/time",
        "robot_radius": "length",
        "kick_reach": "length",
        "kick_angle": "angle",
        "max_kick_speed": "length/time",
    }
)
#: The quantities of a `World`'s ball with their dimensions.
BALL_FIELDS: Final[Mapping[str, str]] = MappingProxyType(
    {
        "radius": "length",
        "rolling_friction": "length/time**2",
        "perception_noise": "length",
    }
)


def variable_role(var: m.StateVariable) -> catalog.Quantity | None:
    """The simulated quantity a state variable denotes, if any."""
    parts = catalog.parse_meaning(var.meaning)
    return catalog.role_of(parts[0], parts[1], var.dim) if parts else None


def robot_si(robot: m.Robot | None) -> dict[str, float] | None:
    """The `Robot` document's quantities in SI (defaults if none); None if one is malformed."""
    r = robot or m.Robot(kind="Robot", name="pioneer_default")
    try:
        return {f: parse_quantity(getattr(r, f)).si for f in ROBOT_FIELDS}
    except ExprError:
        return None
