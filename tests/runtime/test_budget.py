"""A collection's shard must fit the collecting machine's memory; the distribution need not.

The estimate is parameterizations x the most steps an episode records (the class's time-out
over the control cycle, else the episode bound) x the bytes of a recorded step's rows x
`MEMORY_FACTOR`; a shard that does not fit is refused before anything is stored, with the
shard size that fits.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import SimError
from rpllearn.runtime import executor
from rpllearn.runtime.budget import (
    MEMORY_FACTOR,
    physical_memory,
    shard_budget,
    shard_memory_error,
    time_limit,
)
from rpllearn.runtime.collect import CollectOptions
from rpllearn.spec.expr import parse_expr

AGILO = Path(__file__).resolve().parents[2] / "specs" / "agilo"


def test_the_budget_of_a_shard_follows_the_time_out_and_the_row_widths(
    compiled: Compiled,
) -> None:
    budget = shard_budget(compiled.ir, "nav_experience", 1000, 2000)
    # 't - t_start > 12 s' at a 0.1 s cycle: 121 steps; a row of 76 bytes a step (a raw
    # row of 5 percepts + 2 commands with id, step and time; the abstractions are views)
    assert (budget.steps, budget.step_bytes) == (121, 76)
    assert "'t - t_start > 12 s' at a 0.1 s control cycle" in budget.why
    assert budget.in_memory == int(1000 * 121 * 76 * MEMORY_FACTOR)
    # the episode bound is the limit when it is shorter than the time-out
    bounded = shard_budget(compiled.ir, "nav_experience", 1000, 50)
    assert bounded.steps == 50
    assert bounded.why == (
        "the collector's bound of 50 steps an episode, shorter than its time-out "
        "'t - t_start > 12 s'"
    )


def test_a_shard_that_does_not_fit_is_refused_with_the_size_that_fits(
    compiled: Compiled,
) -> None:
    budget = shard_budget(compiled.ir, "nav_experience", 1, 2000)
    memory = 100 * budget.in_memory + budget.in_memory // 2  # room for 100 parameterizations
    ir = compiled.ir
    msg = shard_memory_error(ir, "nav_experience", "medium_curves", 861, 2000, memory)
    assert msg is not None
    assert "a shard of 861 parameterizations of 'medium_curves'" in msg
    assert "121 steps an episode" in msg and f"x 76 bytes a step x {MEMORY_FACTOR:g} in" in msg
    assert "Collect with --shard-size 100 or fewer" in msg
    assert shard_memory_error(ir, "nav_experience", "medium_curves", 100, 2000, memory) is None
    assert shard_memory_error(ir, "nav_experience", "medium_curves", 101, 2000, memory)
    # the shard is at most the distribution: a large shard size of a small one fits
    fits = 861 * budget.in_memory
    assert shard_memory_error(ir, "nav_experience", "medium_curves", 10**6, 2000, fits) is None
    assert shard_memory_error(ir, "nav_experience", "medium_curves", 861, 2000, None) is None


def test_without_a_time_out_the_episode_bound_is_the_estimate(
    work: Path,
) -> None:
    spec = work / "agilo"
    shutil.copytree(AGILO, spec)
    exp = spec / "experience.yaml"
    text = exp.read_text(encoding="utf-8")
    time_out = "    - name: time_out\n      when: t - t_start > 12 s\n      handler: abort\n"
    assert time_out in text
    exp.write_text(text.replace(time_out, ""), encoding="utf-8")
    budget = shard_budget(ensure_compiled([spec]).ir, "nav_experience", 10, 2000)
    assert budget.steps == 2000
    assert budget.why == (
        "the collector's bound of 2000 steps an episode: it has no time-out such as "
        "'t - t_start > 10 s'"
    )


def test_collect_refuses_a_shard_too_large_before_storing_anything(
    compiled: Compiled, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(executor, "_machine_memory", lambda: 10**6)
    db = work / "x.duckdb"
    with pytest.raises(SimError, match=r"more than this machine's 1\.0 MB"):
        executor.collect(compiled, db, "nav_experience", "medium_curves")
    assert not db.exists()
    # the size the message names collects
    fits = shard_budget(compiled.ir, "nav_experience", 1, 2000).largest_shard(10**6)
    report = executor.collect(
        compiled,
        db,
        "nav_experience",
        "medium_curves",
        shard_size=fits,
        options=CollectOptions(lanes=fits),
        max_shards=1,
    )
    assert report.stored == fits


def test_a_complete_collection_is_not_refused_for_its_shard_size(
    compiled: Compiled, work: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    db = work / "x.duckdb"
    executor.collect(compiled, db, "nav_experience", "medium_curves")
    monkeypatch.setattr(executor, "_machine_memory", lambda: 10**6)
    report = executor.collect(compiled, db, "nav_experience", "medium_curves")
    assert (report.stored, report.skipped) == (0, 861)
    # with shards left to collect, the same shard size is refused
    with pytest.raises(SimError, match="Collect with --shard-size"):
        executor.collect(compiled, db, "nav_experience", "medium_curves_fast")


def test_sizes_at_the_boundary_are_told_apart(compiled: Compiled) -> None:
    need = shard_budget(compiled.ir, "nav_experience", 861, 2000).in_memory
    msg = shard_memory_error(compiled.ir, "nav_experience", "medium_curves", 861, 2000, need - 1)
    found = re.search(r"about ([\d.]+ \w+), more than this machine's ([\d.]+ \w+)\.", msg or "")
    assert found is not None and found[1] != found[2], msg


@pytest.mark.parametrize(
    ("condition", "seconds"),
    [
        ("t - t_start > 10 s", 10.0),
        ("t - t_start >= 2 min", 120.0),
        ("5 s < t - t_start", 5.0),
        ("abs(x) > 6 m or t - t_start > 30 s or t - t_start > 20 s", 20.0),
        ("abs(x) > 6 m", None),
        ("t - t_start > 3 m", None),
        ("t > 10 s", None),
    ],
)
def test_time_limits_are_read_from_failure_conditions(
    condition: str, seconds: float | None
) -> None:
    assert time_limit(parse_expr(condition)) == seconds


def test_this_machine_tells_its_memory() -> None:
    memory = physical_memory()
    assert memory is not None and memory > 10**8
