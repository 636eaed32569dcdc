"""The programmed go_to routine, and resuming a run with other collection options."""

from __future__ import annotations

import shutil
from pathlib import Path

import duckdb
import numpy as np
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import StorageError
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect

REPO = Path(__file__).resolve().parents[2]
SMALL = """\
---
kind: Distribution
name: small
of: nav_distribution
values:
  rotation: {list: [25.0, 40.0, 55.0]}
  translation: {list: [0.4, 0.8]}
"""


@pytest.fixture
def agilo_by_routine(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """agilo whose collect plan drives to the start pose instead of teleporting."""
    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "agilo"
    shutil.copytree(REPO / "specs" / "agilo", spec)
    exp = spec / "experience.yaml"
    text = exp.read_text()
    old = "          pose: {x: x_s, y: y_s, theta: theta_s}\n"
    assert old in text
    exp.write_text(text.replace(old, old + "          via: routine\n          tolerance: 0.03 m\n"))
    with (spec / "distributions.yaml").open("a") as fh:
        fh.write(SMALL)
    return spec


def test_go_to_by_routine_drives_to_the_start_pose(agilo_by_routine: Path, tmp_path: Path) -> None:
    compiled = ensure_compiled([Path("agilo")])
    db = tmp_path / "e.duckdb"
    report = collect(compiled, db, "nav_experience", "small")
    assert report.status == {"succeeded": 6}
    con = duckdb.connect(str(db), read_only=True)
    first = con.execute(
        "SELECT x, y, theta, v_trans FROM raw_steps WHERE step = 0 ORDER BY episode_id"
    ).fetchall()
    assert len(first) == 6
    for x, y, theta, v in first:
        # The robots started at the origin and drove there: at the pose, at rest.
        assert np.hypot(x + 5.0, y + 2.5) < 0.05
        assert abs(theta) < 2.0
        assert abs(v) < 0.05
    # Driving there takes time: far more robot-steps than the recorded ones.
    recorded = con.execute("SELECT count(*) FROM raw_steps").fetchone()
    assert recorded is not None and report.robot_steps > 3 * recorded[0]


def test_resume_with_other_options_is_refused(agilo_by_routine: Path, tmp_path: Path) -> None:
    compiled = ensure_compiled([Path("agilo")])
    db = tmp_path / "e.duckdb"
    collect(compiled, db, "nav_experience", "small", shard_size=3, max_shards=1)
    with pytest.raises(StorageError, match="resume it with the same options") as info:
        collect(
            compiled, db, "nav_experience", "small", shard_size=3, options=CollectOptions(lanes=2)
        )
    # the message names the options a user gives, not the limits of the run
    assert "was collected with --shard-size 3 --lanes 4096;" in str(info.value)
    assert "(not --shard-size 3 --lanes 2)" in str(info.value)
    assert "max_episode_steps" not in str(info.value)
    # The same options resume it.
    again = collect(compiled, db, "nav_experience", "small", shard_size=3)
    assert again.stored == 3 and again.skipped == 3
    # A complete run with other options would be another run: refused, saying it is complete.
    with pytest.raises(StorageError, match="it is complete"):
        collect(compiled, db, "nav_experience", "small", shard_size=2)
