"""The shared parts of the spec models: the string forms and the base model."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Expr", "Ident", "QuantityText", "Unit"]

Ident = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=64)]
Expr = Annotated[str, Field(min_length=1, max_length=4000)]
Unit = Annotated[str, Field(max_length=64)]
QuantityText = Annotated[str, Field(min_length=1, max_length=64)]


class _Model(BaseModel):
    # A field's docstring is its description (in the JSON Schema and the reference).
    model_config = ConfigDict(extra="forbid", frozen=True, use_attribute_docstrings=True)


def _exactly_one(model: BaseModel, fields: tuple[str, ...]) -> None:
    given = [f for f in fields if getattr(model, f) is not None]
    if len(given) != 1:
        names = ", ".join(f"'{f}'" for f in fields)
        have = ", ".join(f"'{f}'" for f in given) or "none"
        raise ValueError(f"give exactly one of {names} (got {have})")
