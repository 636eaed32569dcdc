"""Spec documents: loading, models, expressions and units."""
