"""A learned routine runs from the source checked against its artifact, never from bytecode.

`load_routine` compares `routine_<p>.py` with the source exported from the verified artifact;
the import system would then prefer a `__pycache__/routine_<p>.*.pyc` whose header matches
the file, which nothing checked.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled
from rpllearn.learn.problem import LearnedRoutine, load_routine, routine_source
from tests.planting import plant_pyc

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"


def _inputs(n: int = 16) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.column_stack([rng.uniform(0.0, 3.0, n), rng.uniform(-180.0, 180.0, n)])  # m, deg


@pytest.mark.parametrize("problem", ["variant_1", "variant_2"])
def test_planted_bytecode_next_to_the_routine_does_not_run(
    compiled: Compiled, models: Path, work: Path, problem: str
) -> None:
    routine = load_routine(compiled, problem, models)
    text = routine.module_path.read_text(encoding="utf-8")
    marker = work / "ran"
    planted = f"{text}\nPLANTED = True\nopen({str(marker)!r}, 'w').close()\n"
    plant_pyc(routine.module_path, planted)
    # loading again still accepts the (unchanged) routine file; running it ignores the .pyc
    for r in (routine, load_routine(compiled, problem, models)):
        mod = r.module()
        assert not hasattr(mod, "PLANTED")
        assert not marker.exists()
        assert mod.command(_inputs()).shape == (16, len(r.metadata["outputs"]))


def test_the_routine_runs_its_verified_source(
    compiled: Compiled, models: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "dont_write_bytecode", False)  # as a user's Python would
    routine = load_routine(compiled, "variant_2", models)
    expected = routine_source(compiled, "variant_2", routine.net)
    assert routine.source == expected == routine.module_path.read_text(encoding="utf-8")
    mod = routine.module()
    assert sys.modules[mod.__name__] is mod
    assert mod.__name__.startswith("rpllearn_routine_variant_2_")
    assert mod.__file__ == str(routine.module_path)
    assert mod.__spec__ is None  # not imported: no loader read (or wrote) bytecode
    assert not (models / "__pycache__").exists()
    assert "source" not in repr(routine)
    # a fresh module each time, under the same name
    again = routine.module()
    assert again is not mod and sys.modules[mod.__name__] is again
    x = _inputs()
    assert np.array_equal(again.command(x), mod.command(x))


def test_a_routine_that_fails_to_run_is_not_left_registered(
    compiled: Compiled, models: Path
) -> None:
    routine = load_routine(compiled, "variant_2", models)
    name = routine.module().__name__
    broken = LearnedRoutine(
        routine.problem,
        routine.artifact,
        routine.module_path,
        routine.net,
        routine.metadata,
        "raise RuntimeError('boom')\n",
    )
    with pytest.raises(RuntimeError, match="boom"):
        broken.module()
    assert name not in sys.modules
    assert routine.module().command(_inputs()).shape == (16, len(routine.metadata["outputs"]))
