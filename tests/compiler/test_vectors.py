"""The generated percept and control signal vector types follow the vector declarations."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.pipeline import ensure_compiled

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("project", ["specs/agilo", "tests/data/spin_skill"])
def test_vectors_are_the_declared_ones(
    project: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    state = ensure_compiled([REPO / project]).module("state")
    values = {n: np.full(3, float(i)) for i, n in enumerate(state.VARIABLES)}
    s = state.state_from_mapping(values)
    percept = state.percept_of(s)
    control = state.control_of(s)
    assert tuple(f.name for f in dataclasses.fields(percept)) == state.PERCEPT
    assert tuple(f.name for f in dataclasses.fields(control)) == state.CONTROL
    for name in state.PERCEPT:
        assert getattr(percept, name) is values[name]
    for name in state.CONTROL:
        assert getattr(control, name) is values[name]
