"""The abstract experiences a database computes are those the generated abstraction computes.

The database stores raw steps only; each abstraction is a view over them
(`rpllearn.compiler.views`). For projects of every kind of feature (initial and final
values, reflections, unit conversions, a ball, angles wrapped), in both storage layouts,
every view row equals the row the generated numpy abstraction (`abstract_episodes`)
computes from the same collected batch: bit for bit (the sign of every zero included),
except features computed from a `hypot`, directly or through other features, which carry
its rounding (one unit in the last place of the hypot) along.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.runtime.abstraction import abstract_episodes
from rpllearn.runtime.collect import CollectOptions, collect_shard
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
    (DATA / "sidestep_skill", "sidestep", "swerves"),  # every function, nan, inf, -0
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
        with np.errstate(all="ignore"):  # nan and infinities are what some features test
            abstract_episodes(compiled, batch)
        ids = (np.int64(1) << 32) | np.asarray(batch.episodes["param_index"], np.int64)
        language = compiled.ir.language(compiled.ir.experience_class(cls).language)
        through_hypot: set[str] = set()  # features computed from a hypot, directly or not
        for f in language.features:
            if "hypot" in f.expr.python or through_hypot & set(f.expr.names):
                through_hypot.add(f.name)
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
                    if e.name in through_hypot:  # hypot's rounding, carried along
                        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
                    else:
                        np.testing.assert_array_equal(got, want, err_msg=f"{name}.{e.name}")
                        numbers = ~np.isnan(want)
                        np.testing.assert_array_equal(
                            np.signbit(got[numbers]), np.signbit(want[numbers]), err_msg=e.name
                        )


def _plain(db: Path, sql: str) -> list[tuple[object, ...]]:
    import duckdb

    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(sql).fetchall()


def _durations(db: Path, source: str) -> np.ndarray:
    rows = _plain(db, f"SELECT duration FROM {source} ORDER BY episode_id, step")
    return np.array([r[0] for r in rows])


def test_a_run_stored_brings_the_views_to_its_specs_and_reads_follow_the_reading_specs(
    tmp_path: Path,
) -> None:
    """A feature edited after a collection. Openings that store nothing (read-only, a
    refused resume) leave the file as it is; a run of the edited specs replaces the
    database's views; rpllearn's own reads compute each abstraction as the specs they are
    given say, whichever specs the database's views follow."""
    from rpllearn.compiler.ddl import tables
    from rpllearn.errors import StorageError
    from tests.specs import edit, spec_copy

    view = "abstract_spin_experience__by_turn"
    with contextlib.chdir(tmp_path):
        before = ensure_compiled([DATA / "spin_skill"], tmp_path / "before")
        db = tmp_path / "e.duckdb"
        collect(before, db, "spin_experience", "spins")
        specs = spec_copy(DATA / "spin_skill", tmp_path / "edited")
        edit(specs / "model.yaml", '"t - t_start", unit: ms', '"2 * (t - t_start)", unit: ms')
        after = ensure_compiled([specs], tmp_path / "after")
        old_rows, new_rows = (
            next(t for t in tables(c.ir) if t.name == view).source for c in (before, after)
        )

        first = _durations(db, view)
        stored = db.read_bytes()
        with EpisodeStore(db, after.ir, read_only=True):
            pass
        with EpisodeStore(db, after.ir):  # opened for writing, nothing stored
            pass
        with pytest.raises(StorageError, match="was collected with --shard-size"):
            collect(after, db, "spin_experience", "spins", options=CollectOptions(lanes=7))
        assert db.read_bytes() == stored
        np.testing.assert_array_equal(_durations(db, new_rows), 2 * first)

        collect(after, db, "spin_experience", "spins", seed=1)  # a run of the edited specs
        np.testing.assert_array_equal(_durations(db, view)[: len(first)], 2 * first)
        np.testing.assert_array_equal(_durations(db, old_rows)[: len(first)], first)


@pytest.mark.parametrize("layout", ["single", "parquet"])
def test_abstractions_added_or_removed_after_a_collection(tmp_path: Path, layout: str) -> None:
    """An abstraction added to the specs is read (and exported) at once, before any run of
    them is stored, and gets its view with the next run; one removed leaves a view that
    does not lock the database, dropped by the next run."""
    from rpllearn.db.export import export
    from tests.specs import edit, spec_copy

    added = "abstract_spin_experience__by_drift"
    with contextlib.chdir(tmp_path):
        before = ensure_compiled([DATA / "spin_skill"], tmp_path / "before")
        db = tmp_path / "e.duckdb"
        collect(before, db, "spin_experience", "spins", layout=layout)
        specs = spec_copy(DATA / "spin_skill", tmp_path / "more")
        edit(
            specs / "spin.yaml",
            "abstractions:\n",
            "abstractions:\n  - {name: by_drift, inputs: [drift], outputs: [cmd_turn]}\n",
        )
        more = ensure_compiled([specs], tmp_path / "more_plans")
        with EpisodeStore(db, more.ir, read_only=True) as store:
            files = export(more, store, tmp_path / "out", "parquet")
        import pyarrow.parquet as pq

        exported = pq.read_table(tmp_path / "out" / f"{added}.parquet")
        by_turn = pq.read_table(tmp_path / "out" / "abstract_spin_experience__by_turn.parquet")
        assert exported.num_rows == by_turn.num_rows > 0 and len(files) >= 6
        assert added not in {r[0] for r in _plain(db, "SELECT view_name FROM duckdb_views()")}

        collect(more, db, "spin_experience", "spins", seed=1)
        with EpisodeStore(db, more.ir, read_only=True) as store:
            assert store.query(f"SELECT count(*) FROM {added}")[0][0] == 2 * exported.num_rows

        # Back to the specs without it: the database opens; the next run drops its view.
        with EpisodeStore(db, before.ir, read_only=True) as store:
            assert store.query("SELECT count(*) FROM episodes")[0][0] == 180
        collect(before, db, "spin_experience", "spins", seed=2)
        views = {r[0] for r in _plain(db, "SELECT view_name FROM duckdb_views()")}
        assert added not in views and "abstract_spin_experience__by_turn" in views
