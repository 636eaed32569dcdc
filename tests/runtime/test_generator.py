"""The problem generator: a shard's parameterizations are computed for the shard alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import SimError
from rpllearn.runtime.generator import parameterizations, shards

REPO = Path(__file__).resolve().parents[2]
PROJECTS = {
    "agilo": REPO / "specs" / "agilo",
    "spin_skill": REPO / "tests" / "data" / "spin_skill",
    # random values, lists, joint groups and unit factors
    "kitchen_sink": REPO / "tests" / "compiler" / "data" / "kitchen_sink",
}


@pytest.fixture(scope="module")
def projects(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Compiled]:
    root = tmp_path_factory.mktemp("plans")
    return {name: ensure_compiled([path], root / name) for name, path in PROJECTS.items()}


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_any_range_of_a_distribution_equals_that_part_of_all_of_it(
    projects: dict[str, Compiled], data: st.DataObject
) -> None:
    project = data.draw(st.sampled_from(sorted(projects)))
    compiled = projects[project]
    dist = data.draw(st.sampled_from([d.name for d in compiled.ir.distributions]))
    fn = compiled.distributions().DISTRIBUTIONS[dist]
    size = compiled.ir.distribution(dist).size
    start = data.draw(st.integers(0, size))
    stop = data.draw(st.integers(start, size))
    everything, part = fn(0, size), fn(start, stop)
    assert list(part) == list(everything)
    for name, values in everything.items():
        assert part[name].shape == (stop - start,)
        np.testing.assert_array_equal(part[name], values[start:stop], err_msg=name)


def test_the_default_range_is_the_whole_distribution(projects: dict[str, Compiled]) -> None:
    for compiled in projects.values():
        for d in compiled.ir.distributions:
            fn = compiled.distributions().DISTRIBUTIONS[d.name]
            whole = fn()  # type: ignore[call-arg]
            for name, values in fn(0, d.size).items():
                assert whole[name].tobytes() == values.tobytes()


def test_shards_cover_the_distribution_in_order(projects: dict[str, Compiled]) -> None:
    compiled = projects["agilo"]
    cls, dist = "nav_experience", "medium_curves"
    everything = parameterizations(compiled, cls, dist)
    pieces = [parameterizations(compiled, cls, dist, *sh.range) for sh in shards(861, 100, 0)]
    for name, values in everything.items():
        np.testing.assert_array_equal(np.concatenate([p[name] for p in pieces]), values)


@pytest.mark.parametrize(("start", "stop"), [(-1, 3), (5, 4), (0, 862)])
def test_a_range_outside_the_distribution_raises(
    projects: dict[str, Compiled], start: int, stop: int
) -> None:
    with pytest.raises(SimError, match="not within the 861 of 'medium_curves'"):
        parameterizations(projects["agilo"], "nav_experience", "medium_curves", start, stop)
