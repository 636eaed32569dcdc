"""Distributions from logs: values per logged episode, located errors, the spec hash."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import SpecError
from rpllearn.spec.check import load_project
from tests.specs import edit

REPO = Path(__file__).resolve().parents[2]
KICK = REPO / "tests" / "data" / "kick_skill"


def _copy(tmp_path: Path) -> Path:
    spec = tmp_path / "kick_skill"
    shutil.copytree(KICK, spec)
    return spec


def _logged_kicks(log: Path) -> list[float]:
    out, first = [], True
    for line in log.read_text(encoding="utf-8").splitlines():
        rec = json.loads(line)
        if rec["record"] == "start":
            first = True
        elif rec["record"] == "step" and first:
            out.append(rec["kick"])
            first = False
    return out


def test_a_distribution_takes_one_parameterization_from_each_logged_episode(
    tmp_path: Path,
) -> None:
    project = load_project([KICK])
    values = project.log_values["game_kicks"]
    assert values == {"strength": tuple(_logged_kicks(KICK / "logs" / "game.jsonl"))}
    compiled = ensure_compiled([KICK], tmp_path / "plan")
    dists = compiled.module("distributions")
    assert dists.SIZES["game_kicks"] == 8
    cols = dists.game_kicks()
    assert list(cols["strength"]) == list(values["strength"])
    assert set(cols["gap"]) == {0.05}  # the constant parameter


def test_the_log_is_part_of_the_specs_hash(tmp_path: Path) -> None:
    spec = _copy(tmp_path)
    before = load_project([spec])
    edit(spec / "logs" / "game.jsonl", '"kick": 0.45', '"kick": 0.5')
    after = load_project([spec])
    assert after.sha256 != before.sha256
    assert after.log_values["game_kicks"]["strength"][0] == 0.5


def _errors(spec: Path) -> list[str]:
    with pytest.raises(SpecError) as err:
        load_project([spec])
    return [d.render_short() for d in err.value.diagnostics]


def test_a_missing_or_malformed_log_is_a_located_error(tmp_path: Path) -> None:
    spec = _copy(tmp_path)
    kick = spec / "kick.yaml"
    edit(kick, "file: logs/game.jsonl", "file: logs/nowhere.jsonl")
    (msg,) = _errors(spec)
    assert "kick.yaml:" in msg and "error[E074]: cannot read the log" in msg
    assert "nowhere.jsonl" in msg
    edit(kick, "file: logs/nowhere.jsonl", "file: logs/game.jsonl")
    log = spec / "logs" / "game.jsonl"
    lines = log.read_text(encoding="utf-8").splitlines()
    lines[2] = lines[2].replace('"bx"', '"bxx"')
    log.write_text("\n".join(lines) + "\n", encoding="utf-8")
    (msg,) = _errors(spec)
    assert "error[E074]" in msg and "game.jsonl:3:" in msg and "unknown key 'bxx'" in msg


@pytest.mark.parametrize(
    ("old", "new", "code", "says"),
    [
        ("strength: initial(kick)", "strength: kick", "E107", "'kick': an episode of the log"),
        ("strength: initial(kick)", "strength: initial(kick) * 10", "E050", "outside its range"),
        ("strength: initial(kick)", "strength: initial(bx)", "E108", "expected m/s"),
        ("strength: initial(kick)", "gap: initial(bx)", "E053", "is constant"),
    ],
)
def test_values_from_a_log_are_checked(
    tmp_path: Path, old: str, new: str, code: str, says: str
) -> None:
    spec = _copy(tmp_path)
    edit(spec / "kick.yaml", old, new)
    msgs = _errors(spec)
    assert any(f"error[{code}]" in m and says in m for m in msgs), msgs


def test_values_and_from_log_exclude_each_other(tmp_path: Path) -> None:
    spec = _copy(tmp_path)
    edit(
        spec / "kick.yaml",
        "from_log:\n  file: logs/game.jsonl",
        "values:\n  strength: {list: [1.0]}\nfrom_log:\n  file: logs/game.jsonl",
    )
    (msg,) = _errors(spec)
    assert "error[E012]" in msg and "give 'values' or 'from_log'" in msg
