"""A composite's name is taken like a state variable's, and its parts are state variables."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rpllearn.errors import SpecError
from rpllearn.spec.check import load_project

AGILO = Path(__file__).resolve().parents[2] / "specs" / "agilo"


def _errors_after(tmp_path: Path, file: str, old: str, new: str) -> list[str]:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    path = spec / file
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(SpecError) as err:
        load_project([spec])
    return [d.render_short() for d in err.value.diagnostics]


def test_a_feature_may_not_take_a_composites_name(tmp_path: Path) -> None:
    # agilo's composites are pos (x, y) and pose (x, y, theta)
    msgs = _errors_after(tmp_path, "features.yaml", "  - name: d\n", "  - name: pose\n")
    shadows = [m for m in msgs if "features.yaml:7:" in m]
    assert len(shadows) == 1, msgs
    assert "error[E020]: feature 'pose' shadows a composite of state variables" in shadows[0]


def test_a_parameter_may_not_take_a_composites_name(tmp_path: Path) -> None:
    (msg, *_) = _errors_after(tmp_path, "distributions.yaml", "  x_s: {", "  pos: {")
    assert "error[E020]: parameter 'pos' shadows a composite of state variables" in msg


def test_a_composite_is_made_of_state_variables_each_once(tmp_path: Path) -> None:
    old = "    of: [x, y, theta]\n"
    (msg,) = _errors_after(tmp_path, "state.yaml", old, "    of: [pos, theta]\n")
    assert (
        "error[E021]: no state variable named 'pos' ('pos' is a composite: name its parts, x, y)"
        in msg
    )
    (msg,) = _errors_after(tmp_path / "again", "state.yaml", old, "    of: [x, y, x]\n")
    assert "error[E020]: 'x' is a part of composite 'pose' twice" in msg
