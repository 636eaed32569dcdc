"""Opening the episode database: locks, foreign and corrupt files give clear errors (exit 2)."""

from __future__ import annotations

import contextlib
import os
import random
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import StorageError
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect
from tests.commandline import clear_error, cli

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"


@pytest.mark.slow
def test_collect_into_a_locked_database_names_the_holder(work: Path) -> None:
    db = work / "held.duckdb"
    with contextlib.closing(duckdb.connect(str(db))) as _held:
        proc = cli(work, "collect", str(AGILO), "-e", "nav_experience", "--db", str(db))
    clear_error(proc, "locked", f"process {os.getpid()}", "another --db")


def test_locked_database_in_process_raises_storage_error_not_duckdb_error(
    work: Path,
) -> None:
    compiled = ensure_compiled([AGILO])
    db = work / "held.duckdb"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import duckdb, sys; c = duckdb.connect(sys.argv[1]); print('held', flush=True); "
            "sys.stdin.read()",
            str(db),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "held"
        with pytest.raises(StorageError, match=rf"locked by process {proc.pid}"):
            EpisodeStore(db, compiled.ir)
    finally:
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait(timeout=30)
        assert proc.stdout is not None
        proc.stdout.close()


@pytest.mark.slow
def test_corrupt_database_file_is_a_clear_error(work: Path) -> None:
    db = work / "noise.duckdb"
    db.write_bytes(random.Random(0).randbytes(64 * 1024))
    before = db.read_bytes()
    proc = cli(work, "collect", str(AGILO), "-e", "nav_experience", "--db", str(db))
    clear_error(proc, str(db.name), "not a valid DuckDB database")
    proc = cli(work, "experiences", "list", str(AGILO), "--db", str(db))
    clear_error(proc, "not a valid DuckDB database")
    assert db.read_bytes() == before  # left untouched


@pytest.mark.slow
def test_database_of_another_project_is_a_clear_error(work: Path) -> None:
    db = work / "spin.duckdb"
    spin = ensure_compiled([SPIN])
    collect(spin, db, "spin_experience", "paired_spins", options=CollectOptions(lanes=8))
    agilo = ensure_compiled([AGILO])
    for read_only in (False, True):
        with pytest.raises(StorageError, match="made by other specs"):
            EpisodeStore(db, agilo.ir, read_only=read_only)
    # the failed opens released the file: it can be opened again at once
    with EpisodeStore(db, spin.ir) as store:
        assert store.query("SELECT count(*) FROM episodes") == [(5,)]

    proc = cli(work, "collect", str(AGILO), "-e", "nav_experience", "--db", str(db))
    clear_error(proc, "made by other specs", "use another --db")
    proc = cli(work, "experiences", "list", str(AGILO), "--db", str(db))
    clear_error(proc, "made by other specs")
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        tables = {r[0] for r in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()}
        assert not any("nav_experience" in t for t in tables)  # nothing of agilo was created
        assert con.execute("SELECT count(*) FROM episodes").fetchone() == (5,)


def test_duckdb_file_that_is_no_episode_database_is_a_clear_error(work: Path) -> None:
    db = work / "other.duckdb"
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute("CREATE TABLE sales (id INTEGER)")
    agilo = ensure_compiled([AGILO])
    with pytest.raises(StorageError, match="not an rpllearn episode database"):
        EpisodeStore(db, agilo.ir, read_only=True)


@pytest.mark.slow
def test_missing_database_read_only_is_a_clear_error(work: Path) -> None:
    proc = cli(work, "experiences", "list", str(AGILO), "--db", str(work / "none.duckdb"))
    clear_error(proc, "no episode database", "rpllearn collect")
    assert not (work / "none.duckdb").exists()


def test_a_batch_is_stored_whole_or_not_at_all(work: Path) -> None:
    from rpllearn.db.store import run_key
    from rpllearn.runtime.collect import collect_shard
    from rpllearn.runtime.generator import shards

    compiled = ensure_compiled([SPIN])
    size = compiled.ir.distribution("spins").size
    shard = shards(size, size, 0)[0]
    batch = collect_shard(compiled, "spin_experience", "spins", shard)
    key = run_key("spin_experience", "spins", 0)

    def counts(store: EpisodeStore) -> list[int]:
        names = ["episodes", "raw_steps", *(f"abstract_spin_experience__{a}" for a in
                 ("by_turn", "mirrored"))]  # fmt: skip
        return [store.query(f'SELECT count(*) FROM "{t}"')[0][0] for t in names]

    with EpisodeStore(work / "e.duckdb", compiled.ir) as store:
        ordinal = store.run_ordinal(key, "spin_experience", "spins", 0)
        # Episodes and raw steps are in, the transaction is still open: a rollback (an
        # error in between) leaves nothing of the batch, nor of its abstract views.
        store.begin_batch(key, ordinal, batch)
        store.rollback()
        assert counts(store) == [0, 0, 0, 0]
        with pytest.raises(StorageError, match="without begin_batch"):
            store.commit_batch(key, ordinal, batch)

        store.begin_batch(key, ordinal, batch)
        with pytest.raises(StorageError, match="already being stored"):
            store.begin_batch(key, ordinal, batch)
        assert store.commit_batch(key, ordinal, batch) == batch.n_episodes
        stored = counts(store)
        assert stored[0] == batch.n_episodes and min(stored) > 0

        # Storing the same episodes again fails as a whole, and the store stays usable.
        with pytest.raises(StorageError, match="already stored"):
            store.write_batch(key, ordinal, batch)
        assert counts(store) == stored
    with EpisodeStore(work / "e.duckdb", compiled.ir, read_only=True) as store:
        assert counts(store) == stored
