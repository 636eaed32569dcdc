"""Lowering a FeatureLanguage: each feature's expression, which may read earlier features."""

from __future__ import annotations

from rpllearn.compiler.ir import FeatureIR, LanguageIR
from rpllearn.compiler.lower.context import LowerContext, name_map
from rpllearn.spec import models as m
from rpllearn.spec.project import Checked
from rpllearn.spec.units import parse_unit, si_factor

__all__ = ["lower_language"]


def lower_language(ctx: LowerContext, doc: Checked[m.FeatureLanguage]) -> LanguageIR:
    """The features in order; generated code spells an earlier feature `f_<name>`."""
    env = dict(ctx.units)
    feats: list[FeatureIR] = []
    done: list[str] = []
    for i, feat in enumerate(doc.model.features):
        names = name_map(ctx.state_names, features=done, feature_prefix="f_")
        e = ctx.expr(doc, ("features", i, "expr"), env, names)
        unit = parse_unit(feat.unit)
        feats.append(FeatureIR(feat.name, feat.unit, si_factor(unit), e))
        env[feat.name] = unit
        done.append(feat.name)
    return LanguageIR(doc.name, tuple(feats))
