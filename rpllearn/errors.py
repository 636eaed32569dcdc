"""The one exception hierarchy of rpllearn."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rpllearn.diagnostics import Diagnostic

__all__ = [
    "CompileError",
    "ExprError",
    "RpllearnError",
    "SimError",
    "SpecError",
    "StorageError",
    "TrainError",
]


class RpllearnError(Exception):
    """Base of every error rpllearn reports to a user."""


class SpecError(RpllearnError):
    """A spec project is malformed; carries every located diagnostic found."""

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics = list(diagnostics)
        first = self.diagnostics[0].render_short() if self.diagnostics else "invalid spec"
        more = f" (+{len(self.diagnostics) - 1} more)" if len(self.diagnostics) > 1 else ""
        super().__init__(first + more)


class ExprError(RpllearnError):
    """An expression is rejected; located by a character offset into its source string."""

    def __init__(self, code: str, message: str, offset: int = 0, length: int = 1) -> None:
        self.code = code
        self.message = message
        self.offset = offset
        self.length = max(1, length)
        super().__init__(f"{code}: {message} (at offset {offset})")


class CompileError(RpllearnError):
    """The compiler could not turn a checked spec into a generated package."""


class SimError(RpllearnError):
    """The simulator was given an impossible configuration or state."""


class StorageError(RpllearnError):
    """The episode database or an artifact file cannot be used."""


class TrainError(RpllearnError):
    """A learning element cannot be trained on the selected experiences."""
