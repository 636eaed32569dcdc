"""Checks of the project as a whole: every document name once, one document of a singleton.

Documents refer to each other by name, so a name is defined once over all kinds; the
project has exactly one `StateVariables` document and at most one `Robot` and one `World`
(the simulator's defaults stand in for those left out).
"""

from __future__ import annotations

from typing import Any

from rpllearn.diagnostics import Diagnostic, SourcePos
from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext
from rpllearn.spec.project import Checked

__all__ = ["SINGLETONS", "check_names", "check_singletons"]

#: The kinds a project holds one document of, and whether it must.
SINGLETONS: tuple[tuple[type[Any], bool], ...] = (
    (m.StateVariables, True),
    (m.Robot, False),
    (m.World, False),
)


def check_names(ctx: CheckContext) -> None:
    """No two documents have the same name."""
    seen: dict[str, Checked[Any]] = {}
    for doc in ctx.p.documents:
        first = seen.get(doc.name)
        if first is not None:
            ctx.err(
                doc,
                "E020",
                f"'{doc.name}' is already defined at {first.raw.pos(('name',))}",
                ("name",),
                length=len(doc.name),
            )
        else:
            seen[doc.name] = doc


def check_singletons(ctx: CheckContext) -> None:
    """One StateVariables document, at most one Robot and one World."""
    for kind, required in SINGLETONS:
        docs = list(ctx.p.of_kind(kind).values())
        if required and not docs:
            where = SourcePos(ctx.p.files[0], 1, 1)
            ctx.diags.append(
                Diagnostic("E023", f"the project needs one {kind.__name__} document", where)
            )
        for extra in docs[1:]:
            ctx.err(
                extra,
                "E023",
                f"only one {kind.__name__} document is allowed; the first is "
                f"'{docs[0].name}' at {docs[0].raw.pos(('name',))}",
                ("name",),
            )
