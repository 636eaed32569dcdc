"""schema.sql: executes in DuckDB (twice), has every table, and column comments carry units."""

from __future__ import annotations

import duckdb
import pytest

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled


@pytest.fixture(params=["agilo", "spin_skill", "kitchen_sink"])
def project(request: pytest.FixtureRequest, packages: dict[str, Compiled]) -> Compiled:
    compiled: Compiled = packages[request.param]
    return compiled


def _db(compiled: Compiled) -> duckdb.DuckDBPyConnection:
    con = duckdb.connect(":memory:")
    sql = compiled.files["schema.sql"]
    con.execute(sql)
    con.execute(sql)  # IF NOT EXISTS: applying the schema again is a no-op
    return con


def test_schema_executes_and_has_every_table_and_every_abstraction_as_a_view(
    project: Compiled,
) -> None:
    con = _db(project)
    names = {r[0] for r in con.execute("SELECT table_name FROM duckdb_tables()").fetchall()}
    views = {
        r[0]
        for r in con.execute("SELECT view_name FROM duckdb_views() WHERE NOT internal").fetchall()
    }
    assert names == {"runs", "episodes", "raw_steps", "schema_version"}
    expected = {cls.abstract_table(a.name) for cls in project.ir.classes for a in cls.abstractions}
    assert views == expected
    assert names | views == {t.name for t in tables(project.ir)}
    assert {t.name for t in tables(project.ir) if not t.stored} == views


def test_columns_follow_the_ir_with_units(project: Compiled) -> None:
    con = _db(project)
    rows = con.execute(
        "SELECT table_name, column_name, data_type, comment, is_nullable "
        "FROM duckdb_columns() ORDER BY table_name, column_index"
    ).fetchall()
    cols: dict[str, dict[str, tuple[str, str | None, bool]]] = {}
    for table, column, typ, comment, nullable in rows:
        cols.setdefault(table, {})[column] = (typ, comment, nullable)
    ir = project.ir
    raw = cols["raw_steps"]
    assert list(raw) == ["episode_id", "step", "t", *ir.raw_columns]
    for v in ir.variables:
        if v.name in ir.raw_columns:
            typ, comment, nullable = raw[v.name]
            assert typ == "DOUBLE" and not nullable
            assert comment == f"{v.name} [{v.unit}]"
    assert raw["t"][1] == "time since the episode started [s]"
    for cls in ir.classes:
        for ab in cls.abstractions:
            table = cols[cls.abstract_table(ab.name)]
            assert list(table) == ["episode_id", "step", *(e.name for e in ab.elements)]
            for e in ab.elements:
                assert table[e.name][1] == f"{e.name} [{e.unit or '1'}]"
    episodes = cols["episodes"]
    for d in ir.distributions:
        for p in d.parameters:
            assert episodes[f"param_{p.name}"][1] == f"parameter {p.name} [{p.unit or '1'}]"


def test_agilo_units_in_comments(packages: dict[str, Compiled]) -> None:
    con = _db(packages["agilo"])
    comments = dict(
        con.execute(
            "SELECT column_name, comment FROM duckdb_columns() "
            "WHERE table_name = 'abstract_nav_experience__reflected'"
        ).fetchall()
    )
    assert comments["phi"] == "phi [deg]"
    assert comments["c_rot"] == "c_rot [deg/s]"
    assert comments["d"] == "d [m]"


def test_primary_keys_are_enforced(packages: dict[str, Compiled]) -> None:
    # Episodes are keyed; their steps are unique by construction (no index: bulk inserts).
    con = _db(packages["spin_skill"])
    row = "(1, 'run', 'spin_experience', 0, 0, 0, 0, 1, 1, 'succeeded', NULL, 1, true, 3, 0.2)"
    con.execute(f"INSERT INTO episodes VALUES {row}")
    with pytest.raises(duckdb.ConstraintException):
        con.execute(f"INSERT INTO episodes VALUES {row}")
