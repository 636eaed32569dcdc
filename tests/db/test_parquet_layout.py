"""The Parquet layout of the episode database, on real DuckDB and Parquet files.

Every shard is published as Parquet files and named by a manifest row; the episode tables
are views over the published files. The same collection gives the same rows as the
single-file layout; files without a manifest row are never read and are removed by the
next opening for writing; deleting episodes removes (or rewrites) their files.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.db.export import delete_episodes, export, list_runs
from rpllearn.db.shards import TMP_MARK
from rpllearn.db.store import EpisodeStore, default_data_dir
from rpllearn.defaults import StorageLayout
from rpllearn.errors import StorageError
from rpllearn.learn.problem import select_training_set
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import CollectReport, collect, collect_passive
from tests.episodes import dump_project

AGILO = Path(__file__).resolve().parents[2] / "specs" / "agilo"
RUN = "active:nav_experience/medium_curves_fast/seed=0"
SHARD = 100  # six shards of medium_curves_fast (533 parameterizations)


def run(
    compiled: Compiled, db: Path, layout: str | None = None, data_dir: Path | None = None
) -> CollectReport:
    """medium_curves_fast in shards of SHARD."""
    return collect(
        compiled,
        db,
        "nav_experience",
        "medium_curves_fast",
        shard_size=SHARD,
        options=CollectOptions(lanes=SHARD),
        layout=layout,
        data_dir=data_dir,
    )


def files(db: Path) -> list[Path]:
    return sorted(p for p in default_data_dir(db).rglob("*") if p.is_file())


def manifest(compiled: Compiled, db: Path) -> list[tuple[object, ...]]:
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        return store.query("SELECT run_id, shard, table_name, path, rows FROM shard_files")


def test_parquet_layout_stores_the_rows_of_the_single_file_layout(
    compiled: Compiled, work: Path
) -> None:
    single, parquet = work / "single.duckdb", work / "parquet.duckdb"
    a = run(compiled, single)
    b = run(compiled, parquet, layout="parquet")
    assert a.stored == b.stored == 533 and a.status == b.status
    reference = dump_project(compiled, single)
    assert dump_project(compiled, parquet) == reference
    # One file per shard and stored table (episodes and raw steps x 6 shards), each named
    # by a manifest row; the abstract experiences are views over them.
    stored = files(parquet)
    assert len(stored) == 12 and all(p.suffix == ".parquet" for p in stored)
    rows = manifest(compiled, parquet)
    assert len(rows) == 12 and {r[1] for r in rows} == set(range(6))
    with EpisodeStore(parquet, compiled.ir, read_only=True) as store:
        assert store.layout is StorageLayout.parquet
        kinds = dict(store.query("SELECT view_name, 'view' FROM duckdb_views() WHERE NOT internal"))
        assert set(kinds) == {"episodes", "raw_steps", *(n for n in reference if "abstract" in n)}
        (summary,) = list_runs(store)
        assert (summary.key, summary.mode, summary.episodes) == (RUN, "active", 533)
    # Resuming the finished run adds nothing; the layout need not be repeated.
    again = run(compiled, parquet)
    assert again.stored == 0 and again.skipped == 533
    assert dump_project(compiled, parquet) == reference and len(files(parquet)) == 12


def test_selection_and_export_read_the_parquet_layout_as_the_single_file_one(
    compiled: Compiled, work: Path
) -> None:
    single, parquet = work / "single.duckdb", work / "parquet.duckdb"
    collect(compiled, single, "nav_experience", "medium_curves", shard_size=300)
    collect(compiled, parquet, "nav_experience", "medium_curves", shard_size=300, layout="parquet")
    for problem in ("variant_1", "variant_2"):
        x1, y1, _ = select_training_set(compiled, single, problem)
        x2, y2, _ = select_training_set(compiled, parquet, problem)
        assert len(x1) > 0
        assert (x1 == x2).all() and (y1 == y2).all()
    for db in (single, parquet):
        with EpisodeStore(db, compiled.ir, read_only=True) as store:
            export(compiled, store, work / f"out_{db.stem}", "jsonl")
    jsonl = [(work / f"out_{n}" / "experiences.jsonl").read_text() for n in ("single", "parquet")]
    assert jsonl[0] == jsonl[1] and jsonl[0]


def test_files_without_a_manifest_row_are_ignored_then_removed(
    compiled: Compiled, work: Path
) -> None:
    db = work / "parquet.duckdb"
    run(compiled, db, layout="parquet")
    reference = dump_project(compiled, db)
    episodes = sorted(f for f in files(db) if f.parent.name == "episodes")
    # A writer killed mid-write leaves a temporary file; one killed after its rename but
    # before its commit leaves a published name that no manifest row names.
    stray_tmp = episodes[0].with_name(episodes[0].name + f"{TMP_MARK}999-deadbeef")
    stray_tmp.write_bytes(b"PAR1 half a file")
    unpublished = episodes[0].with_name("shard-00000099.parquet")
    shutil.copyfile(episodes[0], unpublished)
    assert dump_project(compiled, db) == reference  # read-only: nothing is read or removed
    assert stray_tmp.exists() and unpublished.exists()
    with EpisodeStore(db, compiled.ir):  # opening for writing cleans up
        pass
    assert not stray_tmp.exists() and not unpublished.exists()
    assert dump_project(compiled, db) == reference and len(files(db)) == 12


def test_deleting_a_run_removes_its_files_and_manifest_rows(compiled: Compiled, work: Path) -> None:
    db, single = work / "parquet.duckdb", work / "single.duckdb"
    run(compiled, db, layout="parquet")
    with EpisodeStore(db, compiled.ir) as store:
        deleted = delete_episodes(store, run=RUN)
    assert deleted.episodes == 533 and deleted.runs == [RUN]
    assert files(db) == [] and manifest(compiled, db) == []
    assert all(
        rows == [] for name, rows in dump_project(compiled, db).items() if name != "schema_version"
    )
    # Collected anew, the run is the single-file layout's run again.
    assert run(compiled, db).stored == 533
    run(compiled, single)
    assert dump_project(compiled, db) == dump_project(compiled, single)


@pytest.fixture
def aborting(work: Path) -> Compiled:
    """A copy of agilo whose time-out (3 s) aborts the slow curves."""
    spec = work / "agilo_3s"
    spec.mkdir()
    for f in AGILO.glob("*.yaml"):
        text = f.read_text(encoding="utf-8")
        if f.name == "experience.yaml":
            text = text.replace("t - t_start > 12 s", "t - t_start > 3 s")
        (spec / f.name).write_text(text, encoding="utf-8")
    return ensure_compiled([spec])


def test_deleting_some_episodes_rewrites_their_shards_as_the_single_file_delete(
    aborting: Compiled, work: Path
) -> None:
    single, parquet = work / "single.duckdb", work / "parquet.duckdb"
    report = run(aborting, single)
    run(aborting, parquet, layout="parquet")
    assert 0 < report.status["aborted"] < 533
    for db in (single, parquet):
        with EpisodeStore(db, aborting.ir) as store:
            assert delete_episodes(store, status="aborted").episodes == report.status["aborted"]
    assert dump_project(aborting, parquet) == dump_project(aborting, single)
    # Every file on disk is named by the manifest: the old versions of rewritten ones went.
    (root,) = default_data_dir(parquet).iterdir()  # the database's own directory
    named = {root / str(r[3]) for r in manifest(aborting, parquet)}
    assert named and set(files(parquet)) == named
    with EpisodeStore(single, aborting.ir) as store:
        assert delete_episodes(store, status="succeeded").runs == [RUN]
    with EpisodeStore(parquet, aborting.ir) as store:
        assert delete_episodes(store, status="succeeded").runs == [RUN]
    assert files(parquet) == [] and dump_project(aborting, parquet) == dump_project(
        aborting, single
    )


def test_a_database_keeps_its_layout(compiled: Compiled, work: Path) -> None:
    single, parquet = work / "single.duckdb", work / "parquet.duckdb"
    run(compiled, single)
    with pytest.raises(StorageError, match="single-file layout"):
        run(compiled, single, layout="parquet")
    elsewhere = work / "elsewhere"
    run(compiled, parquet, data_dir=elsewhere)
    assert any(elsewhere.rglob("*.parquet")) and not default_data_dir(parquet).exists()
    with pytest.raises(StorageError, match="the Parquet layout"):
        run(compiled, parquet, layout="single")
    with pytest.raises(StorageError, match=f"--data-dir {elsewhere}"):
        run(compiled, parquet, data_dir=work / "other")
    assert run(compiled, parquet, data_dir=elsewhere).skipped == 533


def test_collect_and_delete_on_the_command_line(work: Path) -> None:
    from typer.testing import CliRunner

    from rpllearn.cli import app

    db, data = work / "e.duckdb", work / "shards"
    options = ["--db", str(db), "--shard-size", str(SHARD), "--data-dir", str(data)]
    collected = CliRunner().invoke(
        app, ["collect", str(AGILO), "-e", "nav_experience", "-d", "medium_curves_fast", *options]
    )
    assert collected.exit_code == 0, collected.output
    assert "stored 533 episodes" in collected.output
    assert len(list(data.rglob("*.parquet"))) == 12
    listed = CliRunner().invoke(app, ["experiences", "list", str(AGILO), "--db", str(db)])
    assert listed.exit_code == 0 and "533" in listed.output
    deleted = CliRunner().invoke(
        app, ["experiences", "delete", str(AGILO), "--db", str(db), "--run", RUN, "--yes"]
    )
    assert deleted.exit_code == 0, deleted.output
    assert "deleted 533 episodes" in deleted.output
    assert list(data.rglob("*.parquet")) == []
    # the run's directories go with its files; the database's own directory stays
    (own,) = data.iterdir()
    assert list(data.rglob("*")) == [own] and own.is_dir()


def test_passive_collection_into_the_parquet_layout_stores_the_single_file_rows(
    compiled: Compiled, work: Path
) -> None:
    active = work / "active.duckdb"
    run(compiled, active)
    with EpisodeStore(active, compiled.ir, read_only=True) as store:
        (log,) = export(compiled, store, work / "logs", "jsonl")
    single, parquet = work / "single.duckdb", work / "parquet.duckdb"
    a = collect_passive(compiled, single, "nav_experience", log)
    b = collect_passive(compiled, parquet, "nav_experience", log, layout="parquet")
    assert a.stored == b.stored > 0
    assert dump_project(compiled, parquet) == dump_project(compiled, single)
    assert len(manifest(compiled, parquet)) == 2  # one batch: shard 0, two stored tables
    again = collect_passive(compiled, parquet, "nav_experience", log)
    assert again.stored == 0 and again.skipped == b.stored


def test_a_database_with_missing_parquet_files_is_refused(compiled: Compiled, work: Path) -> None:
    db = work / "parquet.duckdb"
    run(compiled, db, layout="parquet")
    (gone,) = [
        f for f in files(db) if "raw_steps" in f.parts and f.name.startswith("shard-00000003")
    ]
    gone.unlink()
    for read_only in (True, False):  # without it the views would skip its rows
        with pytest.raises(StorageError, match=r"1 of its Parquet files .* are missing"):
            EpisodeStore(db, compiled.ir, read_only=read_only)
    shutil.rmtree(default_data_dir(db))
    with pytest.raises(StorageError, match=r"12 of its Parquet files .* are missing"):
        EpisodeStore(db, compiled.ir, read_only=True)
