"""What every document kind's lowerer shares: the unit tables, name resolution and the
compilation of an expression to its IR record.

One :class:`LowerContext` lowers one checked project. It also collects what only the whole
project knows: the names some expression evaluated on experiences reads through ``initial()``
or ``final()``, which abstraction must gather at the start and end of each episode.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any, Final

import pint

from rpllearn.compiler.ir import ExprIR
from rpllearn.spec import models as m
from rpllearn.spec.expr import (
    check_expr,
    emit_numpy,
    final_names_used,
    initial_names_used,
    names_used,
)
from rpllearn.spec.project import Checked, SpecProject
from rpllearn.spec.units import UnitEnv, format_unit, parse_unit, ureg

__all__ = ["SECOND", "LowerContext", "name_map"]

SECOND: Final = ureg.parse_units("s")


def name_map(
    state: Sequence[str],
    params: Sequence[str] = (),
    features: Sequence[str] = (),
    goal: Sequence[str] = (),
    feature_prefix: str = "f.",
) -> dict[str, str]:
    """How generated code spells each name: `s.x`, `s0.x` for initial(x), `sf.x` for
    final(x), `tf` for final(t), `p.x`, `f.d`, `g.x`."""
    names: dict[str, str] = {"t": "t", "t_start": "t_start"}
    for n in state:
        names[n] = f"s.{n}"
        names[f"initial({n})"] = f"s0.{n}"
        names[f"final({n})"] = f"sf.{n}"
    names["initial(t)"] = "t_start"
    names["final(t)"] = "tf"
    names.update({n: f"p.{n}" for n in params})
    names.update({n: f"{feature_prefix}{n}" for n in features})
    names.update({n: f"g.{n}" for n in goal})
    return names


class LowerContext:
    """The project being lowered, its state variables with their units, and the collected
    ``initial()``/``final()`` names."""

    def __init__(self, project: SpecProject) -> None:
        self.project = project
        state = project.one(m.StateVariables)
        assert state is not None  # the checker requires one
        self.state = state
        self.units: dict[str, pint.Unit] = {
            v.name: parse_unit(v.unit) for v in state.model.variables
        }
        self.units["t"] = SECOND
        self.units["t_start"] = SECOND
        self.state_names = [v.name for v in state.model.variables]
        # Read as initial(name) by an expression evaluated on experiences (features,
        # reflections, the critic): abstraction gathers the episode-start values of these.
        self.initial_names: set[str] = set()
        self.final_names: set[str] = set()  # read as final(name): gathered from the last step
        self.on_experiences = True

    @contextmanager
    def evaluated_on_experiences(self, on_experiences: bool) -> Iterator[None]:
        """Lower within it the expressions of a document that are (or, as a control task's,
        are not) evaluated on experiences, so that only those add initial and final names."""
        before = self.on_experiences
        self.on_experiences = on_experiences
        try:
            yield
        finally:
            self.on_experiences = before

    def expr(
        self,
        doc: Checked[Any],
        path: Sequence[str | int],
        env: UnitEnv,
        names: Mapping[str, str],
    ) -> ExprIR:
        """The checked expression at `path` of `doc`, compiled over the units in `env` and
        spelled with the generated `names`."""
        parsed = self.project.expr(doc, path)
        typ = check_expr(parsed, env)
        source = _get(doc.model, path)
        pos = doc.raw.pos(tuple(path))
        initial = tuple(initial_names_used(parsed))
        if self.on_experiences:
            self.initial_names.update(initial)
            self.final_names.update(final_names_used(parsed))
        return ExprIR(
            source=source,
            python=emit_numpy(parsed, env, names),
            names=tuple(names_used(parsed)),
            initial_names=initial,
            unit="" if typ.is_bool or typ.unit is None else format_unit(typ.unit),
            is_bool=typ.is_bool,
            file=pos.file,
            line=pos.line,
            tree=parsed,
            final_names=tuple(final_names_used(parsed)),
        )

    def feature_units(self, language: str) -> dict[str, pint.Unit]:
        """The unit of each feature of a feature language."""
        doc = self.project.get(m.FeatureLanguage, language)
        return {f.name: parse_unit(f.unit) for f in doc.model.features}

    def feature_unit_text(self, name: str) -> str:
        """A feature's unit as written in its feature language."""
        for doc in self.project.of_kind(m.FeatureLanguage).values():
            for f in doc.model.features:
                if f.name == name:
                    return f.unit
        raise KeyError(name)

    def param_units(self, name: str) -> dict[str, pint.Unit]:
        """The unit of each parameter of a DistributionParameters document."""
        doc = self.project.get(m.DistributionParameters, name)
        return {n: parse_unit(s.unit) for n, s in doc.model.parameters.items()}


def _get(model: Any, path: Sequence[str | int]) -> str:
    """The text at `path` of a document model (list items by index, mappings by key)."""
    obj = model
    for part in path:
        obj = obj[part] if isinstance(part, int) or isinstance(obj, dict) else getattr(obj, part)
    return str(obj)
