"""Golden files of the generated plan packages.

Regenerate with `RPLLEARN_UPDATE_GOLDEN=1 pytest tests/compiler/test_golden.py` and review the
diff; the golden directory of each test is `tests/golden/<test name>/`.
"""

from __future__ import annotations

import difflib
import os
import re
import shutil
from typing import Any

import pytest

from rpllearn.compiler.pipeline import Compiled

UPDATE = os.environ.get("RPLLEARN_UPDATE_GOLDEN") == "1"


def _golden_dir(request: pytest.FixtureRequest, root: Any) -> Any:
    name = re.sub(r"\W+", "_", request.node.name).strip("_")
    return root / "tests" / "golden" / name


@pytest.mark.parametrize("project", ["agilo", "spin_skill", "kitchen_sink"])
def test_golden(
    project: str,
    packages: dict[str, Compiled],
    repo_compile: Any,
    request: pytest.FixtureRequest,
) -> None:
    files = packages[project].files
    golden = _golden_dir(request, repo_compile.root)
    if UPDATE:
        shutil.rmtree(golden, ignore_errors=True)
        golden.mkdir(parents=True)
        for name, text in files.items():
            (golden / name).write_text(text, encoding="utf-8")
        return
    assert golden.is_dir(), f"no golden files in {golden}; run with RPLLEARN_UPDATE_GOLDEN=1"
    on_disk = {p.name for p in golden.iterdir() if p.is_file()}
    problems = []
    if on_disk != set(files):
        problems.append(
            f"file sets differ: missing {sorted(set(files) - on_disk)}, "
            f"unexpected {sorted(on_disk - set(files))}"
        )
    for name in sorted(set(files) & on_disk):
        expected = (golden / name).read_text(encoding="utf-8")
        if expected != files[name]:
            diff = difflib.unified_diff(
                expected.splitlines(keepends=True),
                files[name].splitlines(keepends=True),
                f"golden/{name}",
                f"generated/{name}",
            )
            problems.append("".join(diff))
    assert not problems, (
        "generated files differ from the golden files "
        "(RPLLEARN_UPDATE_GOLDEN=1 to accept):\n" + "\n".join(problems)
    )
