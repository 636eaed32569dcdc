"""What each diagnostic code means, how to fix it, and a spec that fails with it.

`rpllearn explain E108` prints one of these (as `rustc --explain` does), and `rpllearn docs`
writes all of them into `docs/diagnostics.md`. The failing example of a code is taken from
the invalid spec corpus (`tests/data/specs/invalid/<case>/`): lines of the file around the
one the error points at, and the error `rpllearn validate` reports for it; a test validates
every case and checks that its example and error are still what the corpus gives.
"""

from __future__ import annotations

import textwrap
from typing import Final

from rpllearn.explanations import EXPLANATIONS, Explanation
from rpllearn.spec.loader import MAX_FILE_BYTES

__all__ = [
    "CORPUS",
    "EXPLANATIONS",
    "GENERATED_EXAMPLES",
    "Explanation",
    "explain",
    "normalise_code",
]

#: Where the failing examples come from, relative to the repository.
CORPUS: Final = "tests/data/specs/invalid"


def normalise_code(text: str) -> str | None:
    """The code `text` names (`E108`, `e108`, `108`), or None if there is no such code."""
    digits = text.strip().upper().removeprefix("E")
    code = f"E{digits.zfill(3)}" if digits.isdigit() else text.strip().upper()
    return code if code in EXPLANATIONS else None


def explain(code: str) -> str:
    """The explanation of one code as plain text, for the command line."""
    e = EXPLANATIONS[code]
    out = [f"{e.code}: {e.title}", ""]
    if e.case is not None:
        where = f"{CORPUS}/{e.case}/{e.file}" if e.file else f"{CORPUS}/{e.case}"
        out.append(f"Example ({where}):")
        out.append("")
        out.extend(f"    {line}" for line in e.example.splitlines())
        if e.example:
            out.append("")
        out.append(f"    {e.error}")
    else:
        what, errors = GENERATED_EXAMPLES[e.code]
        out.append(textwrap.fill(f"Example: {what}", width=88))
        out.append("")
        out.extend(f"    {error}" for error in errors)
    out += ["", textwrap.fill(f"Fix: {e.fix}", width=88)]
    return "\n".join(out) + "\n"


#: Codes whose failing input cannot be kept in the corpus: what produces them instead, and
#: the errors `rpllearn validate` reports.
GENERATED_EXAMPLES: Final[dict[str, tuple[str, tuple[str, ...]]]] = {
    "E001": (
        "a spec file larger than the limit, or one that cannot be read (it does not exist, "
        "or is not a regular file).",
        (
            f"error[E001]: file is {MAX_FILE_BYTES + 1} bytes, more than the limit of "
            f"{MAX_FILE_BYTES} bytes",
            "error[E001]: no such file or directory: give spec project directories or YAML files",
        ),
    ),
}
