"""What the checks of every document kind share: references, units, quantities, expressions.

A :class:`CheckContext` collects diagnostics instead of raising, so that a user sees every
error at once; each kind's checker (the modules of :mod:`rpllearn.spec.check`) uses its
helpers to resolve a name with did-you-mean, parse a quantity of a dimension, and parse and
dimension-check an expression, recording its tree for the compiler. It also holds what one
kind's checks learn for the kinds checked after it: the state's units, each feature
language's and each parameter set's units, and the simulated quantities already denoted.
References resolve through the project's indexes, so checking is linear in the documents.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

import pint
from pydantic import BaseModel

from rpllearn.diagnostics import Diagnostic
from rpllearn.errors import ExprError
from rpllearn.spec import models as m
from rpllearn.spec.expr import Expr, Name, check_expr, name_uses, parse_expr
from rpllearn.spec.project import Checked, PathT, Quantity, SpecProject, parse_quantity
from rpllearn.spec.units import (
    UnitEnv,
    dimension_name,
    format_unit,
    is_compatible,
    parse_unit,
    ureg,
)

__all__ = ["CheckContext", "article", "did_you_mean", "name_nodes"]

T = TypeVar("T", bound=BaseModel)


def did_you_mean(name: str, options: Iterable[str]) -> str:
    """The closest of `options` as a hint to append to a message, or nothing."""
    close = difflib.get_close_matches(name, list(options), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def article(noun: str) -> str:
    """`noun` with its indefinite article: 'a length', 'an angle'."""
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


def name_nodes(expr: Any) -> Iterable[Name]:
    """Every name in an expression tree, with its offset into the source."""
    if isinstance(expr, Name):
        yield expr
        return
    if isinstance(expr, tuple | list):
        for item in expr:
            yield from name_nodes(item)
        return
    if dataclasses.is_dataclass(expr) and not isinstance(expr, type):
        for f in dataclasses.fields(expr):
            value = getattr(expr, f.name)
            if isinstance(value, tuple | list) or dataclasses.is_dataclass(value):
                yield from name_nodes(value)


class CheckContext:
    """What every check shares: the project, the diagnostics so far, the state's units and
    the helpers that resolve references and check quantities and expressions."""

    def __init__(self, project: SpecProject) -> None:
        self.p = project
        self.diags: list[Diagnostic] = []
        self.units: dict[str, pint.Unit] = {}  # state variable -> unit
        self.state: dict[str, m.StateVariable] = {}
        self.features: dict[str, dict[str, pint.Unit]] = {}  # language -> feature -> unit
        self.parameters: dict[str, dict[str, pint.Unit]] = {}  # parameters -> name -> unit
        self.roles: dict[str, str] = {}  # simulated quantity -> the state variable denoting it
        self.composites: dict[str, tuple[str, ...]] = {}  # composite -> its parts

    def taken(self, name: str) -> str | None:
        """What `name` already names among the state's names (a state variable, a composite,
        the clock), or None."""
        if name in self.units or name in ("t", "t_start"):
            return "a state variable"
        if name in self.composites:
            return "a composite of state variables"
        return None

    def err(self, doc: Checked[Any], code: str, msg: str, path: PathT, **kw: Any) -> None:
        """Report an error at `path` of a document (`kw`: key, offset, length)."""
        self.diags.append(doc.raw.diag(code, msg, path, **kw))

    def ref(self, doc: Checked[Any], path: PathT, name: str, kind: type[T]) -> Checked[T] | None:
        """Resolve a reference to a document of `kind`, with did-you-mean on failure."""
        wanted = self.p.of_kind(kind)
        found = wanted.get(name)
        if found is not None:
            return found
        other = self.p.named(name)
        if other is not None:
            self.err(
                doc,
                "E022",
                f"'{name}' is a {type(other.model).__name__}, not a {kind.__name__}",
                path,
                length=len(name),
            )
        else:
            hint = did_you_mean(name, wanted)
            self.err(
                doc, "E021", f"no {kind.__name__} named '{name}'{hint}", path, length=len(name)
            )
        return None

    def unit(self, doc: Checked[Any], text: str, path: PathT) -> pint.Unit | None:
        """Parse a unit; None after reporting it as E036."""
        try:
            return parse_unit(text)
        except ExprError as exc:
            self.err(doc, "E036", exc.message, path, offset=exc.offset, length=exc.length)
            return None

    def quantity(
        self, doc: Checked[Any], text: str | float, path: PathT, expected: str | pint.Unit | None
    ) -> Quantity | None:
        """Parse a quantity and check its dimension against a unit or a dimension name (any
        dimension if `expected` is None)."""
        try:
            q = parse_quantity(text)
        except ExprError as exc:
            code = "E036" if exc.code == "E109" else exc.code
            self.err(doc, code, exc.message, path, offset=exc.offset, length=exc.length)
            return None
        if expected is not None and not self.fits(q.unit, expected):
            want = expected if isinstance(expected, str) else dimension_name(expected)
            self.err(
                doc,
                "E045",
                f"'{text}' is {article(dimension_name(q.unit))}, expected {article(want)}",
                path,
                length=len(str(text)),
            )
            return None
        return q

    @staticmethod
    def fits(unit: pint.Unit, expected: str | pint.Unit) -> bool:
        """Whether `unit` is of the dimension `expected` names, or convertible to the unit
        (where an angle is expected, only an angle fits: not any dimensionless number)."""
        if isinstance(expected, str):
            return dimension_name(unit) == expected
        if dimension_name(expected) in ("angle", "angle/time", "angle/time**2"):
            return dimension_name(unit) == dimension_name(expected)
        return is_compatible(unit, expected)

    def expression(
        self,
        doc: Checked[Any],
        path: PathT,
        source: str,
        env: UnitEnv,
        *,
        condition: bool = False,
        unit: pint.Unit | None = None,
        allowed: Iterable[str] | None = None,
        unknown_code: str = "E107",
        unknown_msg: str | Callable[[str], str] = "'{name}' is not available here",
        final: bool = False,
    ) -> pint.Unit | None:
        """Parse and dimension-check one expression; record it for the compiler.

        With `allowed`, names outside it are `unknown_code` errors, `unknown_msg` saying why
        (a format of `name`, or a function of it).
        `final(x)` is allowed only with `final` (where the episode's end is known), and
        only of a state variable or of t (the time the episode ended).
        """
        try:
            expr = parse_expr(source)
            self._check_final(expr, final)
            if allowed is not None:
                _check_names(expr, set(allowed), unknown_code, unknown_msg)
            typ = check_expr(expr, env)
        except ExprError as exc:
            self.err(doc, exc.code, exc.message, path, offset=exc.offset, length=exc.length)
            return None
        if condition and not typ.is_bool:
            shown = format_unit(typ.unit) if typ.unit is not None else "1"
            self.err(
                doc,
                "E110",
                f"expected a condition, got a quantity (in {shown}) in '{source}'",
                path,
            )
            return None
        if not condition and typ.is_bool:
            self.err(doc, "E110", f"expected a quantity, got a condition in '{source}'", path)
            return None
        if unit is not None and typ.unit is not None and not self.fits(typ.unit, unit):
            self.err(
                doc,
                "E108",
                f"'{source}' is in {format_unit(typ.unit)} ({dimension_name(typ.unit)}), "
                f"expected {format_unit(unit)} ({dimension_name(unit)})",
                path,
                length=len(source),
            )
            return None
        self.p.exprs[(doc.name, path)] = expr
        return typ.unit

    def _check_final(self, expr: Expr, final: bool) -> None:
        """Raise unless every `final(x)` in `expr` may stand there (`final`) and reads a
        state variable or t."""
        for node, around in name_uses(expr):
            if around != "final":
                continue
            if not final:
                raise ExprError(
                    "E112",
                    "final() is the value at the end of an episode: known in features, "
                    "reflections and metrics, not here",
                    max(0, node.offset - len("final(")),
                    node.length + len("final()"),
                )
            if node.id not in self.state and node.id != "t":
                hint = ": t_start is the same all through an episode" * (node.id == "t_start")
                raise ExprError(
                    "E107",
                    f"final() reads a state variable or t; '{node.id}' is neither{hint}",
                    node.offset,
                    node.length,
                )

    def base_env(self) -> dict[str, pint.Unit]:
        """What an expression over the state reads: the state variables, t and t_start."""
        env = dict(self.units)
        env["t"] = ureg.parse_units("s")
        env["t_start"] = ureg.parse_units("s")
        return env

    def var_ref(self, doc: Checked[Any], path: PathT, name: str) -> m.StateVariable | None:
        """Resolve a reference to a state variable, with did-you-mean on failure."""
        var = self.state.get(name)
        if var is None:
            hint = did_you_mean(name, self.state)
            if name in self.composites:
                parts = ", ".join(self.composites[name])
                hint = f" ('{name}' is a composite: name its parts, {parts})"
            self.err(doc, "E021", f"no state variable named '{name}'{hint}", path, length=len(name))
        return var


def _check_names(expr: Expr, allowed: set[str], code: str, msg: str | Callable[[str], str]) -> None:
    """Raise `code` at the first name of `expr` outside `allowed`, `msg` saying why (a
    format of `name`, or a function of it)."""
    for node in name_nodes(expr):
        if node.id not in allowed:
            said = msg(node.id) if callable(msg) else msg.format(name=node.id)
            raise ExprError(code, said + did_you_mean(node.id, allowed), node.offset, node.length)
