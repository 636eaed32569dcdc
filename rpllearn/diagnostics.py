"""Located diagnostics: every spec error points at a file, line and column."""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

__all__ = ["CODES", "Diagnostic", "SourcePos", "render", "summary"]

# The stable error codes. A code never changes meaning; new codes are appended.
CODES: dict[str, str] = {
    # files and YAML
    "E001": "file cannot be read or is too large",
    "E002": "file is not valid UTF-8",
    "E003": "tab character in indentation",
    "E004": "YAML syntax error",
    "E005": "YAML anchors, aliases and merge keys are not allowed",
    "E006": "duplicate key in a mapping",
    "E007": "a document must be a mapping with 'kind' and 'name'",
    "E008": "unknown document kind",
    "E009": "no spec files found",
    # schema (pydantic)
    "E010": "unknown key",
    "E011": "missing required key",
    "E012": "value has the wrong type or form",
    # names and references
    "E020": "name defined twice",
    "E021": "unresolved reference",
    "E022": "reference to a document of the wrong kind",
    "E023": "exactly one document of this kind is required",
    # state variables and vectors
    "E030": "unknown physical meaning",
    "E031": "unit does not fit the physical meaning",
    "E032": "percept vector holds a variable that is not observable",
    "E033": "control signal vector holds a variable that is not controllable",
    "E034": "state variable is neither observable nor controllable",
    "E035": "bounds are empty or inverted",
    "E036": "unknown unit",
    # experience classes and abstractions
    "E040": "abstraction element is not a state variable or feature",
    "E041": "reflected element is not part of the abstraction",
    "E042": "detect or collect parameter is not provided by the distribution parameters",
    "E043": "collect plan is malformed",
    "E044": "feature unit does not match its expression",
    "E045": "quantity has the wrong dimension",
    "E046": "command latency is not a whole number of control cycles",
    # distributions
    "E050": "distribution value lies outside the parameter's range",
    "E051": "step must be positive",
    "E052": "random values need n > 0 and a seed",
    "E053": "a constant parameter cannot be varied",
    "E054": "a ranged parameter has no values",
    "E055": "joint group is malformed",
    "E056": "range is empty or inverted",
    "E057": "too many random values",
    "E058": "distribution has too many parameterizations",
    # learning
    "E060": "learning element sizes do not follow from the abstraction",
    "E061": "unknown learning system, function or activation",
    "E062": "selection refers to an element outside the abstraction",
    "E063": "unknown programmed routine",
    "E064": "goal binds a variable that is not a state variable",
    "E065": "unknown parameter of a programmed routine",
    # control tasks: routines and evaluation
    "E066": "a routine needs a goal or subtask its control task does not give",
    "E067": "a learned routine's problem learns another control task",
    "E068": "a routine commands what is not a command of its control task",
    "E069": "a step of a routine sequence never ends",
    "E070": "the simulator cannot set this state variable at the start of a test task",
    "E071": "goal parameter without test values, or test values of no goal parameter",
    "E072": "the test tasks cannot be drawn",
    "E073": "test tasks do not fit the field",
    "E074": "the log a distribution is taken from cannot be read",
    # expressions (from rpllearn.spec.expr)
    "E101": "expression too long",
    "E102": "expression too large or too deeply nested",
    "E103": "expression syntax error",
    "E104": "construct not allowed in expressions",
    "E105": "unknown function",
    "E106": "wrong number of arguments",
    "E107": "unknown name",
    "E108": "incompatible units",
    "E109": "unknown unit in a quantity literal",
    "E110": "boolean and quantity mixed up",
    "E111": "number out of range or exponent not allowed",
    "E112": "final() where the end of the episode is not known",
}


@dataclass(frozen=True, slots=True)
class SourcePos:
    """A 1-based position in a spec file."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """One error with its code, message and location."""

    code: str
    message: str
    pos: SourcePos | None = None
    source_line: str | None = None
    length: int = 1
    severity: str = "error"

    def render_short(self) -> str:
        where = f"{self.pos}: " if self.pos else ""
        return f"{where}{self.severity}[{self.code}]: {self.message}"

    def render_text(self) -> str:
        lines = [self.render_short()]
        shown = (self.source_line or "").rstrip("\r\n").replace("\t", " ")
        # A line with control characters is not text (a binary file given as a spec): it
        # would garble the terminal, so only the location is shown.
        if self.pos is not None and self.source_line is not None and shown.isprintable():
            lines.append(f"  {shown}")
            caret = " " * (self.pos.col - 1) + "^" * max(1, min(self.length, len(shown) + 1))
            lines.append(f"  {caret}")
        return "\n".join(lines)

    def render_github(self) -> str:
        msg = self.message.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
        if self.pos is None:
            return f"::{self.severity} title={self.code}::{msg}"
        return (
            f"::{self.severity} file={self.pos.file},line={self.pos.line},"
            f"col={self.pos.col},title={self.code}::{msg}"
        )

    def to_json(self) -> dict[str, object]:
        return {
            "code": self.code,
            "severity": self.severity,
            "message": self.message,
            "file": self.pos.file if self.pos else None,
            "line": self.pos.line if self.pos else None,
            "col": self.pos.col if self.pos else None,
        }

    def sort_key(self) -> tuple[str, int, int, str]:
        if self.pos is None:
            return ("", 0, 0, self.code)
        return (self.pos.file, self.pos.line, self.pos.col, self.code)


def summary(n_documents: int, diagnostics: Sequence[Diagnostic]) -> str:
    """The one-line summary printed after validation."""
    n = len(diagnostics)
    docs = f"{n_documents} document{'s' if n_documents != 1 else ''}"
    errs = f"{n} error{'s' if n != 1 else ''}"
    return f"{docs}, {errs}"


def render(diagnostics: Iterable[Diagnostic], fmt: str, n_documents: int) -> str:
    """Render diagnostics as text, JSON or GitHub Actions annotations, in the order given
    (a project's come in definition order: see `rpllearn.spec.check`)."""
    diags = list(diagnostics)
    if fmt == "json":
        return json.dumps(
            {"documents": n_documents, "errors": [d.to_json() for d in diags]}, indent=2
        )
    if fmt == "github":
        out = [d.render_github() for d in diags]
        out.append(summary(n_documents, diags))
        return "\n".join(out)
    if fmt == "text":
        out = [d.render_text() for d in diags]
        out.append(summary(n_documents, diags))
        return "\n".join(out)
    raise ValueError(f"unknown format {fmt!r}")
