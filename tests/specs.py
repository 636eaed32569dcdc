"""Copying a spec project and editing it, as tests of changed or broken specs do."""

from __future__ import annotations

from pathlib import Path


def spec_copy(src: Path, dst: Path) -> Path:
    """A copy of the YAML documents of project `src` in the new directory `dst`."""
    dst.mkdir()
    for f in src.glob("*.yaml"):
        (dst / f.name).write_text(f.read_text(encoding="utf-8"), encoding="utf-8")
    return dst


def edit(path: Path, old: str, new: str) -> None:
    """Replace the first `old` in the file by `new`; `old` must be there."""
    text = path.read_text(encoding="utf-8")
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
