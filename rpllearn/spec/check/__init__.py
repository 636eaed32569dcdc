"""Load and check a spec project: schema, names, references, units and expressions.

`load_project` is the whole front end: it reads the YAML documents, validates each with
its pydantic model (:mod:`.documents`), then checks every reference across documents and
dimension-checks every expression and quantity, with the checker of each document kind
(:mod:`.registry`). All errors are collected and raised together as one `InvalidProject`
(a `SpecError` that also says how many documents were read); a project that loads is
consistent, so later stages need not re-check.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rpllearn.defaults import MAX_EPISODE_STEPS as MAX_EPISODE_STEPS
from rpllearn.diagnostics import Diagnostic, SourcePos
from rpllearn.errors import SpecError
from rpllearn.spec.check.digest import file_record, project_root, relative_to, spec_digests
from rpllearn.spec.check.documents import validate_document
from rpllearn.spec.check.registry import CHECKERS, DocumentChecker, check_documents
from rpllearn.spec.context import CheckContext
from rpllearn.spec.loader import RawDocument, discover, display_path, load_files, printable_path
from rpllearn.spec.project import Checked, Quantity, SpecProject, parse_quantity

__all__ = [
    "CHECKERS",
    "Checked",
    "DocumentChecker",
    "InvalidProject",
    "Quantity",
    "SpecProject",
    "load_project",
    "parse_quantity",
]


class InvalidProject(SpecError):
    """A spec project has errors: every diagnostic, and how many documents were read."""

    def __init__(self, diagnostics: Sequence[Diagnostic], n_documents: int) -> None:
        super().__init__(diagnostics)
        self.n_documents = n_documents


def load_project(paths: Sequence[Path]) -> SpecProject:
    """Load and check the spec project in `paths`; raise SpecError with every error.

    The project's hash depends only on its contents and its files' paths relative to the
    project root (the directory given, or the common parent of what is given), not on the
    working directory or how the paths were written.
    """
    bad = [name for name in map(printable_path, paths) if name is not None]
    if bad:
        msg = "the path is not valid UTF-8; rename it in UTF-8 (or give a UTF-8 path to it)"
        raise InvalidProject([Diagnostic("E001", msg, SourcePos(name, 1, 1)) for name in bad], 0)
    files = discover(paths)
    root = ", ".join(display_path(p) for p in paths)
    if not files:
        diag = Diagnostic("E009", f"no .yaml files in {root}", SourcePos(root, 1, 1))
        raise InvalidProject([diag], 0)
    contents: dict[Path, bytes] = {}  # the bytes the loader read: files are read once
    raws, diags = load_files(files, contents)
    base = project_root(paths)
    digest = hashlib.sha256()
    for f in files:
        digest.update(file_record(relative_to(f, base), contents.get(f, b"")))
    documents: list[Checked[Any]] = []
    well_formed = not diags  # the checks across documents need every document
    for raw in raws:
        validated = validate_document(raw)
        diags.extend(validated.diags)
        if validated.doc is not None:
            documents.append(validated.doc)
        else:
            well_formed = False
    project = SpecProject(
        root, tuple(display_path(f) for f in files), digest.hexdigest(), documents
    )
    if well_formed:
        diags.extend(check_documents(CheckContext(project)))
    if diags:
        # The documents read, also those with errors: the summary counts what was loaded.
        raise InvalidProject(_in_definition_order(diags, raws), len(raws))
    if project.log_files:  # the logs distributions are taken from are part of the specs
        for name, data in project.log_files:
            digest.update(file_record(relative_to(Path(name), base), data))
        project.sha256 = digest.hexdigest()
    names = {display_path(f): relative_to(f, base) for f in files}
    project.digests = spec_digests(
        base,
        [display_path(p) for p in paths],
        [(names[display_path(f)], contents.get(f, b"")) for f in files],
        [(relative_to(Path(name), base), data) for name, data in project.log_files],
        [(names.get(d.raw.file, d.raw.file), d.raw.kind, d.name, d.raw.data) for d in documents],
    )
    return project


#: The document kinds in the order they build on each other. A project's errors are listed
#: file by file in this order (a file by the first kind it holds; a file that did not load
#: first), so the error of a definition comes before those it causes where it is used.
DEFINITION_ORDER = (
    "StateVariables",
    "Robot",
    "World",
    "FeatureLanguage",
    "DistributionParameters",
    "ExperienceClass",
    "Distribution",
    "ControlTask",
    "LearningElement",
    "LearningProblem",
)


def _in_definition_order(diags: list[Diagnostic], raws: list[RawDocument]) -> list[Diagnostic]:
    rank = {kind: k for k, kind in enumerate(DEFINITION_ORDER)}
    file_rank: dict[str, int] = {}
    for raw in raws:
        r = rank.get(raw.kind, len(rank))
        file_rank[raw.file] = min(file_rank.get(raw.file, r), r)

    def key(d: Diagnostic) -> tuple[int, tuple[str, int, int, str]]:
        return (file_rank.get(d.pos.file, -1) if d.pos is not None else -1, d.sort_key())

    return sorted(diags, key=key)
