"""The same specs give byte-identical files, whatever the hash seed and however often."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from typing import Any

import pytest

from rpllearn.compiler.pipeline import Compiled

# Compiles every project named on the command line and prints {project: {file: sha256}}.
_SCRIPT = """
import hashlib, json, sys
from pathlib import Path
from rpllearn.compiler.pipeline import compile_project
out = {}
for spec in sys.argv[1:]:
    files = compile_project([Path(spec)]).files
    out[spec] = {n: hashlib.sha256(t.encode()).hexdigest() for n, t in files.items()}
print(json.dumps(out, sort_keys=True))
"""


def _digests(packages: dict[str, Compiled], repo_compile: Any) -> dict[str, dict[str, str]]:
    return {
        repo_compile.projects[name]: {
            n: hashlib.sha256(t.encode()).hexdigest() for n, t in c.files.items()
        }
        for name, c in packages.items()
    }


@pytest.mark.slow
@pytest.mark.parametrize("seed", ["0", "1", "12345"])
def test_hash_seed_does_not_change_output(
    seed: str, packages: dict[str, Compiled], repo_compile: Any
) -> None:
    env = {**os.environ, "PYTHONHASHSEED": seed}
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT, *repo_compile.projects.values()],
        cwd=repo_compile.root,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(proc.stdout) == _digests(packages, repo_compile)


@pytest.mark.parametrize("project", ["agilo", "spin_skill", "kitchen_sink"])
def test_compiling_twice_gives_the_same_files(
    project: str, packages: dict[str, Compiled], repo_compile: Any
) -> None:
    again = repo_compile.run(project)
    assert again.files == packages[project].files
    assert again.ir == packages[project].ir


def test_no_timestamps_or_absolute_paths(packages: dict[str, Compiled], repo_compile: Any) -> None:
    for compiled in packages.values():
        for name, text in compiled.files.items():
            assert str(repo_compile.root) not in text, name
            first = text.splitlines()[0] if text else ""
            if name != "py.typed":
                assert f"(sha256:{compiled.ir.sha256}). Do not edit." in first, name
