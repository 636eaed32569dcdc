"""Databases of schema version 1 are refused with the command that upgrades them, and the
upgrade keeps everything but the stored abstract rows, which the views compute again.

The fixtures are databases rpllearn wrote at schema version 1 (before the abstract
experiences became views): `collect` of the spin skill's `spins` (90 episodes), in the
single-file layout (`spin_v1.duckdb.gz`) and in the Parquet layout
(`spin_v1_parquet.tgz`, its data directory beside it).
"""

from __future__ import annotations

import contextlib
import gzip
import shutil
import tarfile
from pathlib import Path

import duckdb
import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.db.upgrade import upgrade
from rpllearn.errors import StorageError
from rpllearn.runtime.executor import collect
from tests.commandline import cli

REPO = Path(__file__).resolve().parents[2]
FIXTURES = REPO / "tests" / "data" / "fixtures"
SPIN = REPO / "tests" / "data" / "spin_skill"
ABSTRACT = ("abstract_spin_experience__by_turn", "abstract_spin_experience__mirrored")
STORED = ("episodes", "raw_steps", "runs")


@pytest.fixture
def compiled(tmp_path: Path) -> Compiled:
    with contextlib.chdir(tmp_path):
        return ensure_compiled([SPIN], tmp_path / "plans")


def single_v1(tmp_path: Path) -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    db = tmp_path / "spin_v1.duckdb"
    with gzip.open(FIXTURES / "spin_v1.duckdb.gz") as src, db.open("wb") as dst:
        shutil.copyfileobj(src, dst)
    return db


def parquet_v1(tmp_path: Path) -> Path:
    with tarfile.open(FIXTURES / "spin_v1_parquet.tgz") as tar:
        tar.extractall(tmp_path, filter="data")
    db = tmp_path / "spin_v1_parquet.duckdb"
    # The database names its data directory by absolute path: where it was written.
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute("UPDATE storage SET data_dir = ?", [str(tmp_path / "spin_v1_parquet.data")])
    return db


def rows(db: Path, table: str) -> list[tuple[object, ...]]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(f'SELECT * FROM "{table}" ORDER BY ALL').fetchall()


def test_a_version_1_database_is_refused_with_the_command_that_upgrades_it(
    tmp_path: Path, compiled: Compiled
) -> None:
    db = single_v1(tmp_path)
    before = db.read_bytes()
    for read_only in (True, False):
        with pytest.raises(StorageError) as info:
            EpisodeStore(db, compiled.ir, read_only=read_only)
        message = str(info.value)
        assert "schema version 1" in message and "rpllearn experiences upgrade" in message
        assert f"--db {db}" in message
    assert db.read_bytes() == before  # refused: left as it was


def test_upgrading_keeps_the_stored_rows_and_computes_the_same_abstract_ones(
    tmp_path: Path, compiled: Compiled
) -> None:
    db = single_v1(tmp_path)
    kept = {t: rows(db, t) for t in STORED}
    stored = {t: rows(db, t) for t in ABSTRACT}
    done = upgrade(db, compiled.ir)
    assert (done.version, sorted(done.tables), done.files) == (1, sorted(ABSTRACT), 0)
    assert done.rows == sum(len(r) for r in stored.values()) > 0
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        assert {t: store.query(f'SELECT * FROM "{t}" ORDER BY ALL') for t in STORED} == kept
        for t in ABSTRACT:
            view = store.query(f'SELECT * FROM "{t}" ORDER BY ALL')
            # the same rows; features through hypot within a unit or two in the last place
            got, want = np.array(view, np.float64), np.array(stored[t], np.float64)
            assert got.shape == want.shape
            np.testing.assert_allclose(got, want, rtol=4e-16, atol=0)
    # The upgraded database is collected into as one of this version: the run is complete.
    again = collect(compiled, db, "spin_experience", "spins")
    assert (again.stored, again.skipped) == (0, 90)
    assert upgrade(db, compiled.ir).tables == []  # nothing left to upgrade


def test_upgrading_the_parquet_layout_removes_the_abstract_files_and_keeps_the_rest(
    tmp_path: Path, compiled: Compiled
) -> None:
    db = parquet_v1(tmp_path)
    with pytest.raises(StorageError, match="experiences upgrade"):
        EpisodeStore(db, compiled.ir, read_only=True)
    data = tmp_path / "spin_v1_parquet.data"
    before = sorted(p.relative_to(data) for p in data.rglob("*.parquet"))
    done = upgrade(db, compiled.ir)
    assert (done.version, sorted(done.tables), done.files) == (1, sorted(ABSTRACT), 2)
    after = sorted(p.relative_to(data) for p in data.rglob("*.parquet"))
    assert after == [p for p in before if not p.parts[2].startswith("abstract_")]
    assert len(after) == 2  # the shard's episodes and raw steps
    # The same rows as the single-file fixture upgraded: both come from one collection.
    single = single_v1(tmp_path / "single")
    upgrade(single, compiled.ir)
    tables = (*STORED[:2], *ABSTRACT)
    with EpisodeStore(single, compiled.ir, read_only=True) as store:
        reference = {t: store.query(f'SELECT * FROM "{t}" ORDER BY ALL') for t in tables}
    with EpisodeStore(db, compiled.ir, read_only=True) as store:
        assert {t: store.query(f'SELECT * FROM "{t}" ORDER BY ALL') for t in tables} == reference
    again = collect(compiled, db, "spin_experience", "spins")
    assert (again.stored, again.skipped) == (0, 90)


def test_upgrade_on_the_command_line(tmp_path: Path, compiled: Compiled) -> None:
    db = single_v1(tmp_path)
    proc = cli(tmp_path, "experiences", "upgrade", str(SPIN), "--db", str(db))
    assert proc.returncode == 0, proc.stderr
    assert "upgraded" in proc.stdout and "from schema version 1 to 2" in proc.stdout
    proc = cli(tmp_path, "experiences", "upgrade", str(SPIN), "--db", str(db))
    assert proc.returncode == 0 and "nothing to upgrade" in proc.stdout
    proc = cli(tmp_path, "experiences", "list", str(SPIN), "--db", str(db))
    assert proc.returncode == 0 and "90" in proc.stdout
