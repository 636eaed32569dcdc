"""Active collection end to end: generated collect plans, the critic and the episode database.

Every test collects into a real DuckDB file. Projects compile into `build/<project>` under
the working directory, and the spec hash names the spec files relative to it, so each test
runs in its own temporary directory (and stays there while it uses the compiled package).
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator
from pathlib import Path

import duckdb
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.runtime.collect import CollectOptions
from rpllearn.runtime.executor import CollectReport, collect
from tests.episodes import dump, table_names, unmatched_abstract_rows
from tests.specs import edit, spec_copy

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
SPIN = REPO / "tests" / "data" / "spin_skill"

PLAIN = "abstract_nav_experience__plain"
REFLECTED = "abstract_nav_experience__reflected"

# Two parameterizations: enough to exercise the handlers, fast to collect.
TINY = """\
kind: Distribution
name: tiny
of: nav_distribution
values:
  rotation: {list: [30.0, 40.0]}
  translation: {list: [0.5]}
"""


# A restart failure placed before agilo's own, hit one second into every attempt.
SLIPPED = """\
  failures:
    - name: slipped
      when: "t - t_start > 1 s"
      handler: restart
"""


def run(
    spec: Path,
    db: Path,
    experience_class: str,
    distribution: str,
    *,
    seed: int = 0,
    lanes: int = 4096,
    shard_size: int = 256,
) -> tuple[Compiled, CollectReport]:
    compiled = ensure_compiled([spec])
    report = collect(
        compiled,
        db,
        experience_class,
        distribution,
        seed=seed,
        shard_size=shard_size,
        options=CollectOptions(lanes=lanes),
    )
    return compiled, report


@contextlib.contextmanager
def reading(db: Path) -> Iterator[duckdb.DuckDBPyConnection]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        yield con


def test_agilo_medium_curves_stores_every_parameterization_with_raw_and_abstract_rows(
    work: Path,
) -> None:
    db = work / "agilo.duckdb"
    _, report = run(AGILO, db, "nav_experience", "medium_curves")
    assert (report.total, report.stored, report.skipped) == (861, 861, 0)
    # The two widest, fastest curves (20 deg/s at 1.2 and 1.15 m/s, radii 3.4 and 3.3 m)
    # nominally reach y = 4.4 and 4.1 m before their end heading of 170 deg and leave the
    # field; the start-up and the noise decide whether the narrower one stays in (it does in
    # some attempts, depending on the seed, the shard size and the draws: here it does).
    assert report.status == {"succeeded": 860, "failed": 1}
    with reading(db) as con:
        rows = con.execute(
            "SELECT status, failure, attempts, informative, count(*) FROM episodes GROUP BY ALL "
            "ORDER BY ALL"
        ).fetchall()
        assert rows == [
            ("failed", "out_of_bounds", 3, False, 1),
            ("succeeded", None, 1, True, 860),
        ]
        # raw steps: exactly n_steps per episode, numbered 0..n_steps-1
        bad = con.execute(
            """
            SELECT e.episode_id FROM episodes e LEFT JOIN raw_steps r USING (episode_id)
            GROUP BY e.episode_id, e.n_steps
            HAVING count(r.step) <> e.n_steps OR min(r.step) <> 0
                OR max(r.step) <> e.n_steps - 1 OR e.n_steps = 0
            """
        ).fetchall()
        assert bad == []
        # one abstract row per raw step of an informative episode, in both abstractions
        for table in (PLAIN, REFLECTED):
            assert unmatched_abstract_rows(con, table) == 0, table
        # the 41 x 21 grid of rotation [deg/s] and translation [m/s], each point once
        grid = con.execute(
            "SELECT round(param_rotation, 9), round(param_translation, 9) FROM episodes"
        ).fetchall()
        expected = [
            (float(r), round(0.2 + 0.05 * k, 9)) for r in range(20, 181, 4) for k in range(21)
        ]
        assert sorted(grid) == sorted(expected)
        assert con.execute("SELECT count(DISTINCT param_index) FROM episodes").fetchone() == (861,)


def test_reflected_abstraction_mirrors_right_turns_of_the_plain_one(work: Path) -> None:
    db = work / "agilo.duckdb"
    run(AGILO, db, "nav_experience", "medium_curves_fast")
    with reading(db) as con:
        pairs = con.execute(
            f"""
            SELECT p.d, p.phi, p.c_trans, p.c_rot, p.elapsed, p.dtheta,
                   r.d, r.phi, r.c_trans, r.c_rot, r.elapsed, r.dtheta
            FROM "{PLAIN}" p JOIN "{REFLECTED}" r USING (episode_id, step)
            """
        ).fetchall()
    assert len(pairs) > 0
    mirrored = [row for row in pairs if row[1] < 0]
    assert mirrored, "no plain row with phi < 0: the reflection is not exercised"
    for d, phi, ct, cr, el, dth, rd, rphi, rct, rcr, rel, rdth in pairs:
        assert rphi >= 0
        sign = -1.0 if phi < 0 else 1.0
        assert (rd, rphi, rct, rcr, rel, rdth) == (d, sign * phi, ct, sign * cr, el, sign * dth)


def test_spin_skill_spins_stores_its_90_episodes(work: Path) -> None:
    db = work / "spin.duckdb"
    _, report = run(SPIN, db, "spin_experience", "spins")
    assert report.stored == 90
    with reading(db) as con:
        sql = "SELECT count(*), count(DISTINCT param_index) FROM episodes"
        assert con.execute(sql).fetchone() == (90, 90)
        assert con.execute(
            "SELECT count(*) FROM episodes WHERE status = 'succeeded' AND informative"
        ).fetchone() == (90,)
        for table in ("abstract_spin_experience__by_turn", "abstract_spin_experience__mirrored"):
            n = con.execute(f'SELECT count(*) FROM "{table}"').fetchone()
            assert n == con.execute("SELECT count(*) FROM raw_steps").fetchone()


@pytest.mark.slow
def test_same_seed_gives_the_same_database_and_another_seed_other_raw_steps(work: Path) -> None:
    a, b, c = work / "a.duckdb", work / "b.duckdb", work / "c.duckdb"
    run(SPIN, a, "spin_experience", "spins", seed=7, shard_size=32)
    run(SPIN, b, "spin_experience", "spins", seed=7, shard_size=32)
    run(SPIN, c, "spin_experience", "spins", seed=8, shard_size=32)
    da, db_, dc = dump(a), dump(b), dump(c)
    assert set(da) == {
        "schema_version",
        "runs",
        "run_specs",
        "episodes",
        "raw_steps",
        "abstract_spin_experience__by_turn",
        "abstract_spin_experience__mirrored",
    }
    for table in da:
        assert da[table] == db_[table], f"table {table} differs between two runs of seed 7"
    assert len(da["raw_steps"]) > 0
    # raw steps compared without the episode id (it carries the run ordinal, not the seed)
    assert [r[1:] for r in da["raw_steps"]] != [r[1:] for r in dc["raw_steps"]]


@pytest.mark.slow
def test_without_noise_episodes_do_not_depend_on_how_many_lanes_run_at_once(
    work: Path,
) -> None:
    # 50 lanes are refilled from the queue; 533 lanes run every parameterization at once
    # and drop finished lanes from the simulator (PioneerSim.select) as they idle. With a
    # noise-free robot the lane layout must not change a single stored value.
    spec = spec_copy(AGILO, work / "quiet")
    robot = spec / "robot.yaml"
    for old, new in (
        ("actuation_noise: 0.02", "actuation_noise: 0"),
        ("perception_noise_xy: 0.005 m", "perception_noise_xy: 0 m"),
        ("perception_noise_theta: 0.1 deg", "perception_noise_theta: 0 deg"),
        ("perception_noise_v: 0.005 m/s", "perception_noise_v: 0 m/s"),
        ("perception_noise_omega: 0.3 deg/s", "perception_noise_omega: 0 deg/s"),
    ):
        edit(robot, old, new)
    few, many = work / "few.duckdb", work / "many.duckdb"
    run(spec, few, "nav_experience", "medium_curves_fast", lanes=50, shard_size=533)
    run(spec, many, "nav_experience", "medium_curves_fast", lanes=533, shard_size=533)
    a, b = dump(few), dump(many)
    for table in ("episodes", "raw_steps", PLAIN, REFLECTED):
        assert len(a[table]) > 0
        assert a[table] == b[table], f"{table} depends on the number of lanes"


def test_non_finite_drive_command_fails_its_episodes_and_never_stores_nan(work: Path) -> None:
    spec = spec_copy(SPIN, work / "nan_spin")
    # NaN for run_time 1.0 s (sqrt of -0.2), finite for 1.5 s and 2.0 s
    edit(
        spec / "spin.yaml",
        "cmd_turn: spin}",
        'cmd_turn: "spin * sqrt(run_time / (1 s) - 1.2)"}',
    )
    db = work / "nan.duckdb"
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # detected by the simulator, not warned
        _, report = run(spec, db, "spin_experience", "spins")
    assert report.stored == 90
    with reading(db) as con:
        rows = con.execute(
            "SELECT param_run_time, status, failure, count(*) FROM episodes GROUP BY ALL ORDER BY 1"
        ).fetchall()
        assert rows == [
            (1.0, "failed", "non-finite command", 30),
            (1.5, "succeeded", None, 30),
            (2.0, "succeeded", None, 30),
        ]
        assert con.execute(
            "SELECT count(*) FROM episodes WHERE status = 'failed' AND informative"
        ).fetchone() == (0,)
        for table in table_names(con):
            cols = [
                r[0]
                for r in con.execute(
                    "SELECT column_name FROM duckdb_columns() "
                    "WHERE table_name = ? AND data_type = 'DOUBLE'",
                    [table],
                ).fetchall()
            ]
            if not cols:
                continue
            cond = " OR ".join(f'NOT isfinite("{c}")' for c in cols)
            bad = con.execute(f'SELECT count(*) FROM "{table}" WHERE {cond}').fetchone()
            assert bad == (0,), f"non-finite value in {table}"
        abstract = con.execute("SELECT count(*) FROM abstract_spin_experience__by_turn").fetchone()
        succeeded = con.execute(
            "SELECT sum(n_steps) FROM episodes WHERE status = 'succeeded'"
        ).fetchone()
        assert abstract is not None and succeeded is not None
        assert abstract[0] == succeeded[0] > 0


def test_restart_handler_retries_with_a_perturbed_start_then_fails(work: Path) -> None:
    spec = spec_copy(AGILO, work / "slipping")
    (spec / "tiny.yaml").write_text(TINY, encoding="utf-8")
    edit(
        spec / "experience.yaml",
        "  failures:\n",
        SLIPPED,
    )
    db = work / "slip.duckdb"
    _, report = run(spec, db, "nav_experience", "tiny")
    assert report.stored == 2
    assert report.restarted == 2
    with reading(db) as con:
        rows = con.execute(
            "SELECT status, failure, attempts, informative, param_x_s, param_y_s, "
            "episode_id FROM episodes ORDER BY param_index"
        ).fetchall()
        assert [r[:4] for r in rows] == [("failed", "slipped", 3, False)] * 2
        for *_, x_s, y_s, eid in rows:
            # the stored start is the last attempt's, perturbed (sd 0.1 m) away from (-5, -2.5)
            assert (x_s, y_s) != (-5.0, -2.5)
            start = con.execute(
                "SELECT x, y FROM raw_steps WHERE episode_id = ? AND step = 0", [eid]
            ).fetchone()
            assert start is not None
            x0, y0 = start
            assert math.hypot(x0 - x_s, y0 - y_s) < 0.05  # it started where it was put
        # the recording of the last attempt is kept, to the cycle its failure held: the
        # first past 1 s on the episode's clock, which counts 10 Hz cycles exactly
        durations = con.execute("SELECT n_steps, duration FROM episodes").fetchall()
        assert durations == [(12, 1.1)] * 2
        for table in (PLAIN, REFLECTED):
            assert con.execute(f'SELECT count(*) FROM "{table}"').fetchone() == (0,)


def test_abort_handler_ends_the_episode_at_the_first_attempt(work: Path) -> None:
    spec = spec_copy(AGILO, work / "impatient")
    (spec / "tiny.yaml").write_text(TINY, encoding="utf-8")
    edit(spec / "experience.yaml", "t - t_start > 12 s", "t - t_start > 1 s")
    db = work / "abort.duckdb"
    _, report = run(spec, db, "nav_experience", "tiny")
    assert report.stored == 2
    assert report.restarted == 0
    with reading(db) as con:
        rows = con.execute(
            "SELECT status, failure, attempts, informative, param_x_s, param_y_s FROM episodes"
        ).fetchall()
        assert rows == [("aborted", "time_out", 1, False, -5.0, -2.5)] * 2
        for table in (PLAIN, REFLECTED):
            assert con.execute(f'SELECT count(*) FROM "{table}"').fetchone() == (0,)
