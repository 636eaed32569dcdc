"""The record of one diagnostic code's explanation."""

from __future__ import annotations

from dataclasses import dataclass

from rpllearn.diagnostics import CODES

__all__ = ["Explanation"]


@dataclass(frozen=True)
class Explanation:
    """A diagnostic code: how to fix it, and where a spec fails with it."""

    code: str
    fix: str
    case: str | None = None  # the corpus case whose spec fails with the code
    file: str | None = None  # the file of the case the error points into
    example: str = ""  # the lines of `file` around the one the error points at
    error: str = ""  # what `rpllearn validate` reports, without the file:line:col

    @property
    def title(self) -> str:
        return CODES[self.code]
