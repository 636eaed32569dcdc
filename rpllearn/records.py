"""Records built from the same-named fields of others (IR records into parameter classes).

The IR keeps what the specs declare; the simulator and the trainer take their own
parameter classes, whose fields are named as the IR's. :func:`same_named` copies them by
name, so a field added to both is carried over without another list to keep in step; a
field the sources lack is an error at once, not a default silently used.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

__all__ = ["same_named"]

_Record = TypeVar("_Record")


def same_named(cls: type[_Record], *sources: object, **given: Any) -> _Record:
    """An instance of the dataclass `cls`: every field from `given`, else from the first of
    `sources` that has an attribute of its name."""
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.name in given:
            values[f.name] = given[f.name]
            continue
        source = next((s for s in sources if hasattr(s, f.name)), None)
        if source is None:
            raise TypeError(f"{cls.__name__}.{f.name}: no source has a field of that name")
        values[f.name] = getattr(source, f.name)
    return cls(**values)
