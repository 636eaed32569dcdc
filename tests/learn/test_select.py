"""Experience selection: the SQL compiled from a learning problem's `selection`.

The selection runs against a small hand-made database in the compiled schema of a copy of
the agilo specs with two probe problems; the expected rows are worked out in numpy.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any

import duckdb
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from rpllearn.compiler.ddl import tables
from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.compiler.views import macro_ddl
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import CompileError, TrainError
from rpllearn.learn.problem import select_training_set
from rpllearn.learn.select import expr_to_sql, selection_sql
from rpllearn.runtime.executor import collect
from rpllearn.spec.expr import parse_expr

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"

PROBES = """\
---
kind: LearningProblem
name: probe_where
control_task: navigate_without_orientation
experiences:
  class: nav_experience
  abstraction: plain
  distribution: medium_curves
  selection:
    where: c_trans >= 0.6 m/s and phi < 10 deg
learning_element: nav_learning_element
---
kind: LearningProblem
name: probe_best
control_task: navigate_without_orientation
experiences:
  class: nav_experience
  abstraction: plain
  distribution: medium_curves
  selection:
    where: d >= 10 cm
    most_efficient:
      by: elapsed
      cells: {d: 0.5 m, phi: 20 deg}
learning_element: nav_learning_element
"""

TABLE = "abstract_nav_experience__plain"
ELEMENTS = ("d", "phi", "c_trans", "c_rot", "elapsed", "dtheta")
RUNS = {
    # run_id: (experience class, distribution)
    "active:nav_experience/medium_curves/seed=0": ("nav_experience", "medium_curves"),
    "active:nav_experience/medium_curves/seed=1": ("nav_experience", "medium_curves"),
    "active:nav_experience/medium_curves_fast/seed=0": ("nav_experience", "medium_curves_fast"),
}
# (run, status, informative) per episode; several of each kind.
EPISODES = [
    (0, "succeeded", True),
    (0, "succeeded", True),
    (0, "succeeded", False),
    (0, "aborted", True),
    (0, "failed", True),
    (1, "succeeded", True),
    (1, "succeeded", True),
    (1, "aborted", False),
    (2, "succeeded", True),
    (2, "succeeded", True),
]
STEPS = 40


@pytest.fixture
def compiled(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Compiled:
    spec = tmp_path / "agilo"
    spec.mkdir()
    for f in AGILO.glob("*.yaml"):
        text = f.read_text(encoding="utf-8")
        (spec / f.name).write_text(text + (PROBES if f.name == "learning.yaml" else ""), "utf-8")
    monkeypatch.chdir(tmp_path)
    return ensure_compiled([spec])


def make_db(compiled: Compiled, db: Path, seed: int = 0) -> dict[str, NDArray[Any]]:
    """Fill the compiled schema by hand; returns every abstract row with its episode's facts.

    The abstraction's rows are chosen freely: a table of them stands in for the view (which
    computes its rows from raw steps), and the selection reads it (`rows_from`)."""
    with EpisodeStore(db, compiled.ir) as store:  # creates the schema
        for run_id, (cls, dist) in RUNS.items():
            store.run_ordinal(run_id, cls, dist, 0)
    rng = np.random.default_rng(seed)
    n = len(EPISODES) * STEPS
    rows: dict[str, NDArray[Any]] = {
        "episode_id": np.repeat(np.arange(len(EPISODES)) + 100, STEPS),
        "step": np.tile(np.arange(STEPS), len(EPISODES)),
        "d": rng.uniform(0.0, 3.0, n),  # m
        "phi": rng.uniform(-60.0, 60.0, n),  # deg
        "c_trans": rng.choice(np.round(np.arange(0.2, 1.01, 0.1), 2), n),  # m/s, 0.6 included
        "c_rot": rng.uniform(-60.0, 60.0, n),  # deg/s
        "elapsed": rng.uniform(0.0, 12.0, n),  # s
        "dtheta": rng.uniform(-90.0, 90.0, n),  # deg
    }
    # rows right at the boundaries of the filter: phi exactly 10 deg is out, 9.99 in
    rows["phi"][[3, 50, 210]] = [10.0, 9.99, -10.0]
    rows["c_trans"][[3, 50, 210]] = 0.6
    run_names = list(RUNS)
    ep = rows["episode_id"] - 100
    rows["run"] = np.array([EPISODES[i][0] for i in ep])
    rows["status"] = np.array([EPISODES[i][1] for i in ep])
    rows["informative"] = np.array([EPISODES[i][2] for i in ep])
    rows["distribution"] = np.array([RUNS[run_names[r]][1] for r in rows["run"]])
    with contextlib.closing(duckdb.connect(str(db))) as con:
        con.execute(f"DROP VIEW {TABLE}")
        typed = ", ".join(f"{c} DOUBLE" for c in ELEMENTS)
        con.execute(f"CREATE TABLE {TABLE} (episode_id BIGINT, step INTEGER, {typed})")
        for i, (run, status, informative) in enumerate(EPISODES):
            con.execute(
                "INSERT INTO episodes (episode_id, run_id, experience_class, param_index, "
                "status, failure, attempts, informative, n_steps, duration) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    i + 100,
                    run_names[run],
                    "nav_experience",
                    i,
                    status,
                    None if status == "succeeded" else "time_out",
                    1,
                    informative,
                    STEPS,
                    STEPS * 0.1,
                ],
            )
        cols = ["episode_id", "step", *ELEMENTS]
        values = list(zip(*(rows[c].tolist() for c in cols), strict=True))
        con.executemany(
            f"INSERT INTO {TABLE} ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})",
            values,
        )
    return rows


def select(compiled: Compiled, db: Path, problem: str) -> NDArray[np.float64]:
    sql, params = selection_sql(compiled.ir, compiled.ir.problem(problem), rows_from=TABLE)
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        got = con.execute(sql, params).fetchall()
    return np.array(got, dtype=np.float64).reshape(-1, len(ELEMENTS))


def eligible(rows: dict[str, NDArray[Any]]) -> NDArray[np.bool_]:
    """Succeeded, informative episodes of the problem's class and distribution."""
    return (
        (rows["status"] == "succeeded")
        & rows["informative"].astype(bool)
        & (rows["distribution"] == "medium_curves")
    )


def as_matrix(rows: dict[str, NDArray[Any]], keep: NDArray[np.bool_]) -> NDArray[np.float64]:
    idx = np.flatnonzero(keep)
    idx = idx[np.lexsort((rows["step"][idx], rows["episode_id"][idx]))]
    return np.column_stack([rows[c][idx] for c in ELEMENTS]).astype(np.float64)


def test_where_filter_in_other_units_keeps_exactly_the_matching_rows(
    compiled: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "hand.duckdb"
    rows = make_db(compiled, db)
    # c_trans is stored in m/s and phi in deg; the filter is compared in the same units
    keep = eligible(rows) & (rows["c_trans"] >= 0.6) & (rows["phi"] < 10.0)
    got = select(compiled, db, "probe_where")
    expected = as_matrix(rows, keep)
    assert 20 < len(expected) < eligible(rows).sum()
    np.testing.assert_array_equal(got, expected)
    # the boundary rows: phi == 10 deg is out, 9.99 deg and -10 deg with c_trans 0.6 are in
    assert eligible(rows)[[3, 50, 210]].all()
    assert 10.0 not in got[:, 1]
    assert {9.99, -10.0} <= set(got[:, 1].tolist())


def test_only_succeeded_informative_episodes_of_the_distribution_are_selected(
    compiled: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "hand.duckdb"
    rows = make_db(compiled, db)
    got = select(compiled, db, "probe_where")
    picked = {tuple(r) for r in got}
    for i in range(len(rows["step"])):
        row = tuple(float(rows[c][i]) for c in ELEMENTS)
        if not eligible(rows)[i]:
            assert row not in picked, (rows["status"][i], rows["distribution"][i])
    # both runs of medium_curves contribute, the fast distribution's run does not
    sources = {int(rows["run"][i]) for i in range(len(rows["step"])) if eligible(rows)[i]}
    assert sources == {0, 1}


def test_most_efficient_keeps_per_cell_the_row_with_the_smallest_by(
    compiled: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "hand.duckdb"
    rows = make_db(compiled, db, seed=3)
    keep = eligible(rows) & (rows["d"] >= 0.1)
    # cells: 0.5 m in d, 20 deg in phi; per cell the smallest elapsed
    cell_d = np.floor(rows["d"] / 0.5)
    cell_phi = np.floor(rows["phi"] / 20.0)
    best: dict[tuple[float, float], int] = {}
    for i in np.flatnonzero(keep):
        key = (float(cell_d[i]), float(cell_phi[i]))
        if key not in best or rows["elapsed"][i] < rows["elapsed"][best[key]]:
            best[key] = int(i)
    mask = np.zeros(len(keep), np.bool_)
    mask[list(best.values())] = True
    expected = as_matrix(rows, mask)
    got = select(compiled, db, "probe_best")
    assert len(best) > 20  # many cells, most holding several candidates
    assert keep.sum() > 3 * len(best)
    np.testing.assert_array_equal(got, expected)


def test_select_training_set_splits_inputs_and_outputs_of_the_collected_abstraction(
    compiled: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "collected.duckdb"
    collect(compiled, db, "nav_experience", "medium_curves")
    x, y, sql = select_training_set(compiled, db, "probe_where")
    query, params = selection_sql(compiled.ir, compiled.ir.problem("probe_where"))
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        got = np.array(con.execute(query, params).fetchall(), dtype=np.float64)
        # the database's own view holds the same rows: its specs are these
        view = np.array(con.execute(query.replace(_source(compiled), TABLE), params).fetchall())
    assert len(got) > 0 and sql.startswith("SELECT")
    np.testing.assert_array_equal(x, got[:, :2])  # d, phi
    np.testing.assert_array_equal(y, got[:, 2:4])  # c_trans, c_rot
    np.testing.assert_array_equal(view, got)


def _source(compiled: Compiled) -> str:
    return next(t for t in tables(compiled.ir) if t.name == TABLE).source


def test_no_selected_experience_names_the_collect_command(
    compiled: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "empty.duckdb"
    with EpisodeStore(db, compiled.ir):
        pass
    with pytest.raises(TrainError, match=r"rpllearn collect \S+ --db \S+ -e nav_experience -d "):
        select_training_set(compiled, db, "probe_best")


# --- expressions: DuckDB evaluates the SQL as numpy evaluates the features ------------------


def _wrap(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(np.remainder(a + np.pi, 2.0 * np.pi) - np.pi, dtype=np.float64)


CASES = {
    "angle_diff(a, b)": lambda a, b, c: _wrap(a - b),
    "hypot(a, b)": lambda a, b, c: np.hypot(a, b),
    "clip(a, -1, 2)": lambda a, b, c: np.clip(a, -1.0, 2.0),
    "clip(a, b, c)": lambda a, b, c: np.clip(a, b, c),
    "min(a, b, c)": lambda a, b, c: np.minimum(np.minimum(a, b), c),
    "max(a, b)": lambda a, b, c: np.maximum(a, b),
    "abs(a - b)": lambda a, b, c: np.abs(a - b),
    "max(abs(angle_diff(a, c)), min(hypot(a, b), clip(c, -0.5, 0.5))) * 3 - -b": (
        lambda a, b, c: (
            np.maximum(np.abs(_wrap(a - c)), np.minimum(np.hypot(a, b), np.clip(c, -0.5, 0.5)))
            * 3.0
            + b
        )
    ),
    "0.1 * 3 + a": lambda a, b, c: 0.1 * 3.0 + a,
}

_finite = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
_con = duckdb.connect()
for _macro in macro_ddl():  # what an episode database holds for its views and selections
    _con.execute(_macro)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    source=st.sampled_from(sorted(CASES)),
    values=st.lists(st.tuples(_finite, _finite, _finite), min_size=1, max_size=30),
)
def test_expr_to_sql_evaluates_like_numpy(
    source: str, values: list[tuple[float, float, float]]
) -> None:
    data = np.array(values, dtype=np.float64)
    a, b, c = data.T
    expected = CASES[source](a, b, c)
    sql = expr_to_sql(parse_expr(source), {"a": "t.a", "b": "t.b", "c": "t.c"})
    rows = ", ".join(f"({x!r}, {y!r}, {z!r})" for x, y, z in values)
    query = (
        f"SELECT {sql} FROM (SELECT CAST(a AS DOUBLE) a, CAST(b AS DOUBLE) b, "
        f"CAST(c AS DOUBLE) c, i FROM (SELECT *, row_number() OVER () i FROM "
        f"(VALUES {rows}) v(a, b, c))) t ORDER BY i"
    )
    got = np.array([r[0] for r in _con.execute(query).fetchall()], dtype=np.float64)
    diff = np.abs(got - expected)
    if "angle_diff" in source:
        # at the wrap-around (+-pi) rounding may pick either end: equal as angles
        diff = np.minimum(diff, np.abs(diff - 2.0 * math.pi))
    assert np.all(diff <= 1e-9 * (1.0 + np.abs(expected))), (sql, got, expected)


def test_expr_to_sql_scales_literals_to_si_and_refuses_unknown_names() -> None:
    assert _con.execute("SELECT " + expr_to_sql(parse_expr("10 deg + 5 cm"), {})).fetchone() == (
        pytest.approx(math.radians(10) + 0.05, abs=1e-15),
    )
    # constants are DOUBLE, not DECIMAL: no decimal overflow in a product of literals
    big = expr_to_sql(parse_expr("1e15 * 1e15 * 1e15"), {})
    assert _con.execute("SELECT " + big).fetchone() == (pytest.approx(1e45),)
    with pytest.raises(CompileError, match="'q' is not a column"):
        expr_to_sql(parse_expr("q > 1"), {"a": "t.a"})


def test_a_non_finite_element_is_named_with_its_abstraction_and_what_to_do(tmp_path: Path) -> None:
    from tests.specs import edit, spec_copy

    spin = REPO / "tests" / "data" / "spin_skill"
    specs = spec_copy(spin, tmp_path / "spin")
    # the turn as a feature that is nan wherever the robot has turned left
    edit(
        specs / "model.yaml",
        '"angle_diff(heading, initial(heading))"',
        '"angle_diff(heading, initial(heading))'
        ' * sqrt(-sign(angle_diff(heading, initial(heading))))"',
    )
    with contextlib.chdir(tmp_path):
        compiled = ensure_compiled([specs], tmp_path / "plans")
        db = tmp_path / "e.duckdb"
        collect(compiled, db, "spin_experience", "spins")
        with pytest.raises(TrainError) as info:
            select_training_set(compiled, db, "spin_problem")
    message = str(info.value)
    assert "element 'turned' of abstraction 'mirrored' is not finite" in message
    assert "learning problem 'spin_problem'" in message and "`where:`" in message
