"""Checks of `FeatureLanguage` documents: each feature's expression in its declared unit.

A feature reads the state, t, t_start and the features before it (and `final(x)`, since a
feature is computed of a whole episode); its units are what experience classes and learning
problems of the language read.
"""

from __future__ import annotations

import pint

from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext
from rpllearn.spec.project import Checked, PathT
from rpllearn.spec.units import dimension_name, format_unit

__all__ = ["check_language"]


def check_language(ctx: CheckContext, doc: Checked[m.FeatureLanguage]) -> None:
    """Every feature of one language; the language's units go to `ctx`."""
    env = ctx.base_env()
    units: dict[str, pint.Unit] = {}
    for i, feat in enumerate(doc.model.features):
        path: PathT = ("features", i)
        what = "a name already defined" if feat.name in env else ctx.taken(feat.name)
        if what is not None:
            ctx.err(doc, "E020", f"feature '{feat.name}' shadows {what}", (*path, "name"))
            continue
        unit = ctx.unit(doc, feat.unit, (*path, "unit"))
        if unit is None:
            continue
        got = ctx.expression(doc, (*path, "expr"), feat.expr, env, final=True)
        if got is not None and not ctx.fits(got, unit):
            ctx.err(
                doc,
                "E044",
                f"feature '{feat.name}' is declared in {feat.unit} ({dimension_name(unit)}) "
                f"but its expression is in {format_unit(got)} ({dimension_name(got)})",
                (*path, "unit"),
                length=len(feat.unit),
            )
        env[feat.name] = unit
        units[feat.name] = unit
    ctx.features[doc.name] = units
