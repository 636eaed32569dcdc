"""The abstract experiences a database computes are those the generated abstraction computes.

The database stores raw steps only; each abstraction is a view over them
(`rpllearn.compiler.views`). For projects of every kind of feature (initial and final
values, reflections, unit conversions, a ball, angles wrapped), in both storage layouts,
every view row equals the row the generated numpy abstraction (`abstract_episodes`)
computes from the same collected batch: bit for bit, except features through `hypot`,
which agree within one unit in the last place in SI, two once converted to a declared unit.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.runtime.abstraction import abstract_episodes
from rpllearn.runtime.collect import collect_shard
from rpllearn.runtime.executor import collect
from rpllearn.runtime.generator import shards

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data"

# project, experience class, distribution
CASES = [
    (REPO / "specs" / "agilo", "nav_experience", "medium_curves_fast"),
    (DATA / "spin_skill", "spin_experience", "spins"),
    (DATA / "brake_skill", "brake_experience", "brakes"),
    (DATA / "kick_skill", "kick_experience", "kicks"),
    (DATA / "cruise_skill", "speed_change", "speed_steps"),
]


@pytest.mark.parametrize("layout", ["single", "parquet"])
@pytest.mark.parametrize(("project", "cls", "dist"), CASES, ids=[c[0].name for c in CASES])
def test_every_view_row_equals_the_generated_abstraction(
    tmp_path: Path, project: Path, cls: str, dist: str, layout: str
) -> None:
    with contextlib.chdir(tmp_path):
        compiled = ensure_compiled([project], tmp_path / "plans")
        size = compiled.ir.distribution(dist).size
        db = tmp_path / "e.duckdb"
        collect(compiled, db, cls, dist, shard_size=size, layout=layout)
        batch = collect_shard(compiled, cls, dist, shards(size, size, 0)[0])
        abstract_episodes(compiled, batch)
        ids = (np.int64(1) << 32) | np.asarray(batch.episodes["param_index"], np.int64)
        language = compiled.ir.language(compiled.ir.experience_class(cls).language)
        through_hypot = {f.name for f in language.features if "hypot" in f.expr.python}
        with EpisodeStore(db, compiled.ir, read_only=True) as store:
            for ab in compiled.ir.experience_class(cls).abstractions:
                name = compiled.ir.experience_class(cls).abstract_table(ab.name)
                view = store.arrays(f'SELECT * FROM "{name}" ORDER BY episode_id, step')
                rows = batch.abstract[ab.name]
                order = np.lexsort((rows["step"], ids[rows["episode"]]))
                assert len(view["step"]) == len(order) > 0, name
                np.testing.assert_array_equal(view["episode_id"], ids[rows["episode"]][order])
                np.testing.assert_array_equal(view["step"], rows["step"][order])
                for e in ab.elements:
                    want = np.asarray(rows[e.name], np.float64)[order]
                    got = view[e.name]
                    if e.name in through_hypot:
                        assert np.all(np.abs(got - want) <= 2 * np.spacing(np.abs(want))), e.name
                    else:
                        np.testing.assert_array_equal(got, want, err_msg=f"{name}.{e.name}")


def test_an_opening_for_writing_brings_the_views_up_to_date_with_its_specs(
    tmp_path: Path,
) -> None:
    """A feature edited after a collection: a read-only opening leaves the file (and its
    views) as they are; an opening for writing with the edited specs replaces the views,
    which a plain DuckDB connection then reads."""
    import duckdb

    from tests.specs import edit, spec_copy

    view = "abstract_spin_experience__by_turn"
    with contextlib.chdir(tmp_path):
        before = ensure_compiled([DATA / "spin_skill"], tmp_path / "before")
        db = tmp_path / "e.duckdb"
        collect(before, db, "spin_experience", "spins")
        specs = spec_copy(DATA / "spin_skill", tmp_path / "edited")
        edit(specs / "model.yaml", '"t - t_start", unit: ms', '"2 * (t - t_start)", unit: ms')
        after = ensure_compiled([specs], tmp_path / "after")

        def plain() -> np.ndarray:
            with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
                rows = con.execute(f"SELECT duration FROM {view} ORDER BY episode_id, step")
                return np.array([r[0] for r in rows.fetchall()])

        first = plain()
        stored = db.read_bytes()
        with EpisodeStore(db, after.ir, read_only=True):
            pass
        assert db.read_bytes() == stored
        with EpisodeStore(db, before.ir):  # the same specs: nothing to write
            pass
        assert db.read_bytes() == stored
        np.testing.assert_array_equal(plain(), first)
        with EpisodeStore(db, after.ir):
            pass
        np.testing.assert_array_equal(plain(), 2 * first)
