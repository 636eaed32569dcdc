"""`mypy --strict` over generated code, as the typing tests run it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import rpllearn


def mypy_strict(work: Path, *targets: str, path: Path | None = None) -> None:
    """Run `mypy --strict` on `targets` in `work` (its config and cache there too), with
    `path` beside rpllearn's source on the search path; assert that it passes."""
    config = work / "mypy.ini"
    # Generated packages import rpllearn's runtime library; an editable install is invisible
    # to mypy, so it is found by its source directory.
    search = [str(Path(rpllearn.__file__).parents[1]), *([str(path)] if path else [])]
    config.write_text(f"[mypy]\nmypy_path = {':'.join(search)}\n", encoding="utf-8")
    options = ["--strict", "--config-file", str(config), "--cache-dir", str(work / ".mypy_cache")]
    proc = subprocess.run(
        [sys.executable, "-m", "mypy", *options, *targets],
        cwd=path or work,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
