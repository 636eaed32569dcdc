"""Lowering: a checked spec project to the resolved IR (SI units, names bound).

Each document kind has its lowerer in a module of this package, registered by the model type
it lowers in :mod:`.registry`; :mod:`.context` holds what they share (unit tables, the names
generated code uses, the compilation of expressions).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.lower.context import LowerContext, name_map
from rpllearn.compiler.lower.registry import lower_documents
from rpllearn.compiler.lower.robot import lower_robot
from rpllearn.compiler.lower.state import lower_composites, lower_variables
from rpllearn.spec.project import SpecProject

__all__ = ["lower", "name_map", "project_name"]


def project_name(paths: Sequence[Path]) -> str:
    """The project's name: its directory name, as a Python identifier."""
    base = paths[0].resolve()
    stem = base.name if base.is_dir() else base.stem
    ident = "".join(c if c.isalnum() else "_" for c in stem).strip("_").lower() or "project"
    return ident if not ident[0].isdigit() else f"p_{ident}"


def lower(project: SpecProject, name: str) -> ProjectIR:
    """The resolved IR of a checked project."""
    ctx = LowerContext(project)
    variables = lower_variables(ctx)
    documents = lower_documents(ctx)
    state = ctx.state
    return ProjectIR(
        name=name,
        sha256=project.sha256,
        files=project.files,
        state_name=state.name,
        variables=variables,
        percept=tuple(state.model.percept_vector),
        control=tuple(state.model.control_vector),
        robot=lower_robot(ctx),
        initial_names=frozenset(ctx.initial_names),  # every expression is lowered now
        final_names=frozenset(ctx.final_names),
        composites=lower_composites(ctx),
        **documents,
    )
