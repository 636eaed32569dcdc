"""A loaded spec project: its documents with their positions, parsed expressions, quantities.

The records every later stage reads from the front end; :mod:`rpllearn.spec.check` makes them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import pint
from pydantic import BaseModel

from rpllearn.errors import ExprError
from rpllearn.spec.expr import Expr
from rpllearn.spec.loader import RawDocument
from rpllearn.spec.units import parse_unit

__all__ = ["Checked", "PathT", "Quantity", "SpecProject", "parse_quantity"]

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

    def of_kind(self, model: type[T]) -> dict[str, Checked[T]]:
        """The documents of one kind by name, in spec order."""
        return {d.name: d for d in self.documents if isinstance(d.model, model)}

    def get(self, model: type[T], name: str) -> Checked[T]:
        return self.of_kind(model)[name]

    def one(self, model: type[T]) -> Checked[T] | None:
        docs = list(self.of_kind(model).values())
        return docs[0] if docs else None

    def expr(self, doc: Checked[Any], path: Sequence[str | int]) -> Expr:
        """The parsed expression at `path` of a document."""
        return self.exprs[(doc.name, tuple(path))]

    @property
    def n_documents(self) -> int:
        return len(self.documents)
