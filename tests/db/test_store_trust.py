"""Trust: rpllearn writes only into its own episode databases, never downloads an extension,
reports damaged files clearly, and `experiences delete` leaves no stale run behind.

Every test works on real DuckDB (and SQLite) files; a refused file must stay byte-identical.
"""

from __future__ import annotations

import contextlib
import sqlite3
import subprocess
from collections.abc import Callable
from pathlib import Path

import duckdb
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import StorageError
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import collect, collect_passive
from tests.commandline import clear_error, cli

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"
SPIN_RUN = "active:spin_experience/paired_spins/seed=0"


@pytest.fixture(scope="module")
def spin() -> Compiled:
    return ensure_compiled([SPIN])


def collect_spin(work: Path, db: Path, *more: str) -> subprocess.CompletedProcess[str]:
    args = ("collect", str(SPIN), "-e", "spin_experience", "-d", "paired_spins", "--db", str(db))
    return cli(work, *args, *more)


def spin_db(spin: Compiled, db: Path, lanes: int = 8) -> Path:
    collect(spin, db, "spin_experience", "paired_spins", options=CollectOptions(lanes=lanes))
    return db


def table_names(db: Path) -> set[str]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return {r[0] for r in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()}


def customers_only(db: Path, spin: Compiled) -> None:
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute("CREATE TABLE customers (id INTEGER, name VARCHAR)")
        con.execute("INSERT INTO customers VALUES (1, 'Ada'), (2, 'Grace')")


def customers_beside_episodes(db: Path, spin: Compiled) -> None:
    spin_db(spin, db)
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute("CREATE TABLE customers (id INTEGER, name VARCHAR)")


def a_view_only(db: Path, spin: Compiled) -> None:
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute("CREATE VIEW customers AS SELECT 1 AS id")


# --- 1. a DuckDB file that is not (only) rpllearn's is refused, byte-identical --------------


@pytest.mark.slow
@pytest.mark.parametrize(
    ("make", "fragments"),
    [
        (customers_only, ("not an rpllearn episode database", "table customers")),
        (customers_beside_episodes, ("beside rpllearn's tables", "table customers")),
        (a_view_only, ("not an rpllearn episode database", "view customers")),
    ],
    ids=["customers", "customers-beside-episodes", "view"],
)
def test_every_command_refuses_a_database_that_is_not_rpllearns_and_leaves_it_byte_identical(
    work: Path,
    spin: Compiled,
    make: Callable[[Path, Compiled], None],
    fragments: tuple[str, ...],
) -> None:
    db = work / "shop.duckdb"
    make(db, spin)
    before = db.read_bytes()
    tables_before = table_names(db)
    log = work / "recorded.jsonl"
    log.write_text("", encoding="utf-8")

    commands = [
        ("collect", str(SPIN), "-e", "spin_experience"),
        ("collect", str(SPIN), "-e", "spin_experience", "--passive", str(log)),
        ("experiences", "delete", str(SPIN), "--status", "aborted"),
        ("experiences", "list", str(SPIN)),
        ("experiences", "export", str(SPIN), "--out", "out"),
    ]
    for command in commands:
        clear_error(cli(work, *command, "--db", str(db)), db.name, "another --db", *fragments)
        assert db.read_bytes() == before, command
    for read_only in (False, True):
        with pytest.raises(StorageError, match=fragments[0]):
            EpisodeStore(db, spin.ir, read_only=read_only)
    with pytest.raises(StorageError, match=fragments[0]):
        collect_passive(spin, db, "spin_experience", log)
    assert db.read_bytes() == before
    assert table_names(db) == tables_before
    assert not (work / "shop.duckdb.wal").exists()


@pytest.mark.slow
def test_an_empty_duckdb_file_or_a_missing_one_becomes_an_episode_database(
    work: Path, spin: Compiled
) -> None:
    empty = work / "empty.duckdb"
    duckdb.connect(str(empty)).close()
    for db in (empty, work / "missing.duckdb"):
        assert collect_spin(work, db).returncode == 0
        assert "runs" in table_names(db)
    with EpisodeStore(empty, spin.ir, read_only=True) as store:
        assert store.query("SELECT count(*) FROM episodes") == [(5,)]


# --- 2. no extension is installed or loaded; a non-DuckDB file is named as such ------------


def test_connections_never_install_or_load_an_extension(work: Path, spin: Compiled) -> None:
    for read_only in (False, True):
        with EpisodeStore(work / "e.duckdb", spin.ir, read_only=read_only) as store:
            settings = store.query(
                "SELECT current_setting('autoinstall_known_extensions'), "
                "current_setting('autoload_known_extensions')"
            )
            assert settings == [(False, False)]


@pytest.mark.slow
def test_a_sqlite_file_is_not_a_duckdb_database_and_is_left_untouched(
    work: Path, spin: Compiled
) -> None:
    db = work / "shop.sqlite"
    with contextlib.closing(sqlite3.connect(db)) as con:
        con.execute("CREATE TABLE customers (id INTEGER)")
        con.commit()
    before = db.read_bytes()
    for command in (
        ("collect", str(SPIN), "-e", "spin_experience"),
        ("experiences", "delete", str(SPIN), "--status", "aborted"),
        ("experiences", "list", str(SPIN)),
    ):
        err = clear_error(cli(work, *command, "--db", str(db)), f"{db.name} is not a DuckDB")
        assert "SQLite" in err
        assert "extension" not in err and "download" not in err.lower()
        assert db.read_bytes() == before
    for read_only in (False, True):
        with pytest.raises(StorageError, match="is not a DuckDB database"):
            EpisodeStore(db, spin.ir, read_only=read_only)
    assert db.read_bytes() == before
    assert sorted(p.name for p in work.iterdir() if p.name.startswith("shop")) == [db.name]


# --- 3. damaged files: a clear error; a 0-byte file is no database yet ---------------------


@pytest.mark.slow
def test_a_truncated_database_is_reported_as_damaged_and_left_as_it_is(
    work: Path, spin: Compiled
) -> None:
    db = spin_db(spin, work / "cut.duckdb")
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])
    before = db.read_bytes()
    for command in (
        ("collect", str(SPIN), "-e", "spin_experience", "-d", "spins"),
        ("experiences", "list", str(SPIN)),
        ("experiences", "delete", str(SPIN), "--run", SPIN_RUN),
    ):
        clear_error(cli(work, *command, "--db", str(db)), db.name, "is damaged", "move it away")
        assert db.read_bytes() == before
    with pytest.raises(StorageError, match="is damaged"):
        EpisodeStore(db, spin.ir)


@pytest.mark.slow
def test_a_damaged_block_is_a_clear_error_not_an_internal_one(work: Path, spin: Compiled) -> None:
    db = spin_db(spin, work / "flipped.duckdb")
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        blocks = con.execute(
            "SELECT DISTINCT block_id FROM pragma_storage_info('episodes') WHERE block_id >= 0"
        ).fetchall()
        alloc = con.execute("SELECT block_size FROM pragma_database_size()").fetchone()
    assert blocks and alloc is not None
    data = bytearray(db.read_bytes())
    for (block,) in blocks:  # the episodes' data, not the catalog: opening still works
        start = 3 * 4096 + int(block) * int(alloc[0]) + 8
        data[start : start + 256] = bytes(256)
    db.write_bytes(bytes(data))
    before = db.read_bytes()
    proc = collect_spin(work, db, "--lanes", "8")  # resumes the run: reads its episodes
    clear_error(proc, db.name, "is damaged", "restore it from a backup")
    assert db.read_bytes() == before


@pytest.mark.slow
def test_a_zero_byte_file_is_no_database_yet(work: Path, spin: Compiled) -> None:
    db = work / "failed_first.duckdb"
    db.touch()
    clear_error(cli(work, "experiences", "list", str(SPIN), "--db", str(db)), "no episode database")
    assert db.stat().st_size == 0
    with pytest.raises(StorageError, match="no episode database"):
        EpisodeStore(db, spin.ir, read_only=True)

    proc = collect_spin(work, db)
    assert proc.returncode == 0, proc.stderr
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        assert store.query("SELECT count(*) FROM episodes") == [(5,)]


# --- 4. delete removes the runs it leaves empty; a filter of unknown names is an error -----


@pytest.mark.slow
def test_deleting_a_run_lets_the_advised_retry_collect_it_with_other_options(
    work: Path, spin: Compiled, typed: Callable[[Path, str, str], subprocess.CompletedProcess[str]]
) -> None:
    db = spin_db(spin, work / "e.duckdb", lanes=8)
    refused = clear_error(collect_spin(work, db, "--lanes", "4"), "--lanes 8")
    advice = f"rpllearn experiences delete {SPIN} --db {db} --run {SPIN_RUN}"
    assert "it is complete (the same options collect nothing more)" in refused
    assert refused.rstrip().endswith(f"delete it first: {advice}")

    proc = typed(work, advice, "y\n")  # as printed, in a terminal, confirmed
    assert proc.returncode == 0, proc.stderr
    assert "deleted 5 episodes" in proc.stdout
    assert f"deleted run {SPIN_RUN} (no episodes left)" in proc.stdout

    again = collect_spin(work, db, "--lanes", "4")
    assert again.returncode == 0, again.stderr
    assert "stored 5 episodes" in again.stdout
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        [(options,)] = store.query("SELECT options FROM runs")
        assert "--lanes 4" in options
        assert store.query("SELECT count(*) FROM episodes") == [(5,)]


def test_deleting_what_matches_nothing_says_so_with_or_without_asking(
    work: Path, spin: Compiled
) -> None:
    db = work / "e.duckdb"
    with EpisodeStore(db, spin.ir):
        pass
    for extra in (["--yes"], ["--dry-run"]):
        proc = cli(
            work, "experiences", "delete", str(SPIN), "--db", str(db), "--status", "aborted",
            *extra,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == "nothing to delete: no episode matches"


@pytest.mark.slow
def test_deleting_a_run_without_episodes_removes_it(work: Path, spin: Compiled) -> None:
    """A run killed before its first shard has a runs row and no episodes."""
    db = work / "e.duckdb"
    with EpisodeStore(db, spin.ir) as store:
        store.run_ordinal(SPIN_RUN, "spin_experience", "paired_spins", 0, options="--lanes 8")
    assert clear_error(collect_spin(work, db, "--lanes", "4"), "--lanes 8")
    proc = cli(
        work, "experiences", "delete", str(SPIN), "--db", str(db), "--run", SPIN_RUN, "--yes"
    )
    assert proc.returncode == 0, proc.stderr
    assert "deleted 0 episodes" in proc.stdout
    assert f"deleted run {SPIN_RUN}" in proc.stdout
    assert collect_spin(work, db, "--lanes", "4").returncode == 0


@pytest.mark.slow
def test_deleting_part_of_a_run_keeps_the_run(work: Path, spin: Compiled) -> None:
    db = spin_db(spin, work / "e.duckdb")
    with EpisodeStore(db, spin.ir) as store:
        store.query("UPDATE episodes SET status = 'aborted' WHERE param_index = 0")
    proc = cli(
        work, "experiences", "delete", str(SPIN), "--db", str(db), "--status", "aborted", "--yes"
    )
    assert proc.returncode == 0, proc.stderr
    assert "deleted 1 episode from" in proc.stdout
    assert "deleted run" not in proc.stdout
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        assert store.query("SELECT run_id FROM runs") == [(SPIN_RUN,)]

    # the rest of it, chosen by status: now the run has no episodes left and goes too
    proc = cli(
        work, "experiences", "delete", str(SPIN), "--db", str(db), "--status", "succeeded", "-y"
    )
    assert proc.returncode == 0, proc.stderr
    assert "deleted 4 episodes" in proc.stdout
    assert f"deleted run {SPIN_RUN} (no episodes left)" in proc.stdout
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        assert store.query("SELECT count(*) FROM runs") == [(0,)]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--status", "succeded", "no status 'succeded'"),
        ("--experience-class", "spin_experiense", "no experience class 'spin_experiense'"),
        ("--run", "active:spin_experience/paired_spins/seed=1", "no run 'active:spin_"),
    ],
)
def test_deleting_by_a_name_that_does_not_exist_is_an_error(
    work: Path, spin: Compiled, option: str, value: str, message: str
) -> None:
    db = spin_db(spin, work / "e.duckdb")
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        before = [store.query(f"SELECT count(*) FROM {t}") for t in ("runs", "episodes")]
    proc = cli(work, "experiences", "delete", str(SPIN), "--db", str(db), option, value)
    clear_error(proc, message, "nothing deleted")
    assert "deleted" not in proc.stdout
    with EpisodeStore(db, spin.ir, read_only=True) as store:
        assert [store.query(f"SELECT count(*) FROM {t}") for t in ("runs", "episodes")] == before
