"""Plan steps that wait for events (`until`) and features over the episode's end
(`final()`), through the generated code and a real collection, against hand-written numpy.

The brake skill (tests/data/brake_skill) drives until its speed reaches a cruise speed,
holds it until x passes the brake point, then brakes until at rest; its feature
`stop_dist = final(x) - initial(x)` is the distance the braking took, `to_go = final(t) - t`
the time it had left. The kick skill's
`roll` is how far the ball rolled.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import duckdb
import numpy as np
import pytest

from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.runtime.executor import collect

REPO = Path(__file__).resolve().parents[2]
BRAKE = REPO / "tests" / "data" / "brake_skill"
KICK = REPO / "tests" / "data" / "kick_skill"


@pytest.fixture(scope="module")
def brake(tmp_path_factory: pytest.TempPathFactory) -> Compiled:
    return ensure_compiled([BRAKE], tmp_path_factory.mktemp("plans") / "brake_skill")


def _state(compiled: Compiled, **values: np.ndarray) -> object:
    names = compiled.module("state").VARIABLES
    n = len(next(iter(values.values())))
    full = {v: values.get(v, np.zeros(n)) for v in names}
    return compiled.module("state").state_from_mapping(full)


def test_generated_until_conditions_equal_numpy(brake: Compiled) -> None:
    exp = brake.module("experience_brake_experience")
    plan = exp.PLAN
    leaves = plan.children
    assert [leaf.op for leaf in leaves] == ["go_to", "drive", "drive", "drive", "drive"]
    assert [leaf.until is not None for leaf in leaves] == [False, True, True, True, False]
    rng = np.random.default_rng(0)
    n = 50
    x, speed = rng.uniform(-6, 0, n), rng.uniform(0, 1.5, n)
    cruise, x_brake = rng.uniform(0.3, 1.2, n), rng.uniform(-4, -2, n)
    s = _state(brake, x=x, speed=speed)
    p = exp.params_from_mapping(
        {"x_s": np.full(n, -5.0), "x_brake": x_brake, "cruise": cruise, "decel": np.ones(n)}
    )
    t = np.zeros(n)
    np.testing.assert_array_equal(leaves[1].until(s, p, t), speed >= cruise)
    np.testing.assert_array_equal(leaves[2].until(s, p, t), x >= x_brake)
    np.testing.assert_array_equal(leaves[3].until(s, p, t), speed < 0.01)


def test_generated_features_read_final_values(brake: Compiled) -> None:
    features = brake.module("features")
    rng = np.random.default_rng(1)
    n = 20
    now, start, end = (
        {"x": rng.uniform(-5, 5, n), "speed": rng.uniform(0, 1, n)} for _ in range(3)
    )
    s, s0, sf = (_state(brake, **v) for v in (now, start, end))
    t, t0, tf = np.full(n, 3.0), np.full(n, 1.0), rng.uniform(3, 9, n)
    f = features.brake_features(s, s0, t, t0, sf, tf)
    np.testing.assert_array_equal(f.stop_dist, end["x"] - start["x"])
    np.testing.assert_array_equal(f.v0, start["speed"])
    np.testing.assert_array_equal(f.took, t - t0)
    np.testing.assert_array_equal(f.to_go, tf - t)
    # without a final state and time (a routine's goal), the current state and time are
    # the end
    g = features.brake_features(s, s0, t, t0)
    np.testing.assert_array_equal(g.stop_dist, now["x"] - start["x"])
    np.testing.assert_array_equal(g.to_go, np.zeros(n))


def _rows(db: Path, sql: str) -> list[tuple[object, ...]]:
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        return con.execute(sql).fetchall()


def test_a_collection_brakes_where_until_says_and_abstracts_the_final_state(
    brake: Compiled, tmp_path: Path
) -> None:
    db = tmp_path / "brake.duckdb"
    with contextlib.chdir(tmp_path):
        report = collect(brake, db, "brake_experience", "brakes")
    assert report.status == {"succeeded": 297}
    # Each episode starts with the brake command: the robot cruised past the brake point
    # (x_brake = -3 m) at its cruise speed, and it ends at rest.
    first = _rows(
        db,
        "SELECT e.param_cruise, e.param_decel, r.x, r.speed, r.accel FROM raw_steps r "
        "JOIN episodes e USING (episode_id) WHERE r.step = 0",
    )
    for cruise, decel, x, speed, accel in first:
        # it passed the point at most two cycles (seeing it, then the command) before
        assert -3.0 <= x <= -3.0 + 2 * 0.1 * speed + 0.02
        # cruising: the speed-up at 1 m/s**2 ends when the perceived speed reaches the
        # cruise speed; seeing it and the command in flight (latency) take up to 4 cycles;
        # holding it with no acceleration, the actuation noise lets the speed drift a little
        assert cruise - 0.1 <= speed <= cruise + 0.45
        assert accel == pytest.approx(-decel)
    # stop_dist of every abstract row is final(x) - initial(x) of its episode
    got = _rows(
        db,
        """
        WITH ends AS (
            SELECT episode_id, arg_min(x, step) AS x0, arg_max(x, step) AS x1
            FROM raw_steps GROUP BY episode_id
        )
        SELECT a.stop_dist, ends.x1 - ends.x0 FROM "abstract_brake_experience__braking" a
        JOIN ends USING (episode_id)
        """,
    )
    assert len(got) > 297  # every recorded step, with its episode's final state
    for stop, expected in got:
        assert stop == pytest.approx(expected, abs=1e-9)
    # to_go = final(t) - t of every row is the time its episode had left: 0 at the last
    # recorded step, and took + to_go is the episode's duration on every row
    left = _rows(
        db,
        """
        SELECT a.to_go, max(r.t) OVER (PARTITION BY r.episode_id) - r.t,
            a.took + a.to_go, max(r.t) OVER (PARTITION BY r.episode_id) - min(r.t) OVER
            (PARTITION BY r.episode_id), a.step = max(a.step) OVER (PARTITION BY a.episode_id)
        FROM "abstract_brake_experience__braking" a JOIN raw_steps r USING (episode_id, step)
        """,
    )
    assert len(left) == len(got)
    for to_go, expected, duration, expected_duration, last in left:
        assert to_go == pytest.approx(expected, abs=1e-9)
        assert duration == pytest.approx(expected_duration, abs=1e-9)
        assert (to_go == 0.0) == last
    # and the physics: v0^2 / (2 decel) from where the brake began, less half a cycle at v0
    # (each cycle moves at its end speed), to within what the actuation noise adds up to
    # (accelerations integrate it into the speed: 10-15 %). The noise has a tail: with the
    # seeds 0-5, zero to two of the 297 episodes strayed further (with the ziggurat draws of
    # numpy's standard_normal as with the Box-Muller ones), and the median error is -1.5 %.
    stops = _rows(
        db,
        'SELECT e.param_decel, a.v0, a.stop_dist FROM "abstract_brake_experience__braking" a '
        "JOIN episodes e USING (episode_id) WHERE a.took = 0",
    )
    errors, strays = [], 0
    for decel, v0, stop in stops:
        expected = v0 * v0 / (2 * decel) - v0 * 0.1 / 2
        errors.append((stop - expected) / expected)
        strays += stop != pytest.approx(expected, rel=0.2, abs=0.05)
    assert strays <= len(stops) // 100
    assert abs(float(np.median(errors))) < 0.05


def test_the_kicked_ball_rolls_as_far_as_the_feature_says(tmp_path: Path) -> None:
    kick = ensure_compiled([KICK], tmp_path / "kick_skill")
    db = tmp_path / "kick.duckdb"
    with contextlib.chdir(tmp_path):
        report = collect(kick, db, "kick_experience", "kicks")
    assert report.status == {"succeeded": 51}
    rows = _rows(
        db,
        """
        WITH ends AS (
            SELECT episode_id, arg_min(bx, step) AS b0, arg_max(bx, step) AS b1
            FROM raw_steps GROUP BY episode_id
        )
        SELECT e.param_strength, a.roll, ends.b1 - ends.b0, a.kick
        FROM "abstract_kick_experience__by_roll" a JOIN ends USING (episode_id)
        JOIN episodes e USING (episode_id) WHERE a.took = 0
        """,
    )
    assert len(rows) == 51
    for strength, roll, moved, kick in rows:
        # the ball rolled straight ahead (along x) as far as the feature says
        assert roll == pytest.approx(abs(moved), abs=0.02)
        assert kick == pytest.approx(strength)
        # v^2 / (2 a) with the rolling friction of 0.4 m/s**2, less what a cycle took
        assert roll == pytest.approx(strength**2 / (2 * 0.4), rel=0.1, abs=0.05)
