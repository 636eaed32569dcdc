"""Fixtures shared across test directories: the agilo experiences and learned variants."""

from __future__ import annotations

import contextlib
import shutil
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.learn.problem import learn_problem
from rpllearn.runtime.executor import collect

AGILO = Path(__file__).resolve().parent.parent / "specs" / "agilo"


@pytest.fixture(scope="session")
def agilo_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The agilo experiences (medium_curves and medium_curves_fast), collected once."""
    root = tmp_path_factory.mktemp("agilo_experiences")
    db = root / "agilo.duckdb"
    with contextlib.chdir(root):
        compiled = ensure_compiled([AGILO])
        for dist in ("medium_curves", "medium_curves_fast"):
            collect(compiled, db, "nav_experience", dist)
    return db


@pytest.fixture(scope="session")
def agilo_models(tmp_path_factory: pytest.TempPathFactory, agilo_db: Path) -> Path:
    """variant_1 and variant_2 learned once from the shared experiences."""
    root = tmp_path_factory.mktemp("agilo_models")
    with contextlib.chdir(root):
        compiled = ensure_compiled([AGILO])
        for problem in ("variant_1", "variant_2"):
            learn_problem(compiled, agilo_db, problem, root / "models")
    return root / "models"


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh working directory for the test (compiled packages land under it)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def compiled(work: Path) -> Compiled:
    """The agilo specs compiled in the test's working directory."""
    return ensure_compiled([AGILO])


@pytest.fixture
def models(work: Path, agilo_models: Path) -> Path:
    """A private copy of the learned variants 1 and 2 (tests may damage it)."""
    out = work / "models"
    shutil.copytree(agilo_models, out)
    return out
