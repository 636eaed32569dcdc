"""The behaviour of collection and learning against stored fixtures.

A refactoring must leave the episodes a collection stores and the model a learning problem
learns unchanged. `tests/data/fixtures/behaviour.json` holds, for the agilo `medium_curves_fast`
collection (seed 0) and the spin skill's `spins`, every table's row count and each numeric
column's sum (rounded to 9 significant digits, so that the last bits of sin/cos on another CPU
do not matter), and the learned `variant_3` weights' sum. Regenerate with
`RPLLEARN_UPDATE_FIXTURES=1` only after a change meant to alter them.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any

import duckdb
import numpy as np

from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.learn.problem import learn_problem
from rpllearn.runtime.executor import collect

REPO = Path(__file__).resolve().parents[2]
FIXTURE = REPO / "tests" / "data" / "fixtures" / "behaviour.json"
UPDATE = os.environ.get("RPLLEARN_UPDATE_FIXTURES") == "1"


def _sig(x: float) -> float:
    return float(f"{x:.9g}")


def _tables(db: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with contextlib.closing(duckdb.connect(str(db), read_only=True)) as con:
        # the abstract experiences are views over the raw steps: their rows count too
        names = [
            r[0]
            for r in con.execute(
                "SELECT table_name FROM duckdb_tables() UNION ALL "
                "SELECT view_name FROM duckdb_views() WHERE NOT internal ORDER BY 1"
            ).fetchall()
        ]
        for name in names:
            if name in ("runs", "run_specs"):  # provenance, not behaviour
                continue
            cols = con.execute(
                "SELECT column_name, data_type FROM duckdb_columns() WHERE table_name = ? "
                "ORDER BY column_index",
                [name],
            ).fetchall()
            numeric = [c for c, t in cols if t in ("DOUBLE", "INTEGER", "BIGINT", "BOOLEAN")]
            numeric = [c for c in numeric if c not in ("episode_id", "run_id")]
            (count,) = con.execute(f'SELECT count(*) FROM "{name}"').fetchone() or (0,)
            sums = {}
            for c in numeric:
                (value,) = con.execute(f'SELECT sum("{c}"::DOUBLE) FROM "{name}"').fetchone() or (
                    0,
                )
                sums[c] = _sig(float(value or 0.0))
            out[name] = {"rows": int(count), "sums": sums}
    return out


def _measure(tmp_path: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with contextlib.chdir(tmp_path):
        agilo = ensure_compiled([REPO / "specs" / "agilo"], tmp_path / "agilo")
        db = tmp_path / "agilo.duckdb"
        collect(agilo, db, "nav_experience", "medium_curves_fast")
        out["agilo"] = _tables(db)
        routine = learn_problem(agilo, db, "variant_3", tmp_path / "models")
        weights = [np.asarray(w) for w in routine.net.weights]
        out["variant_3"] = {"weights_sum": _sig(float(sum(w.sum() for w in weights)))}
        spin = ensure_compiled([REPO / "tests" / "data" / "spin_skill"], tmp_path / "spin")
        db = tmp_path / "spin.duckdb"
        collect(spin, db, "spin_experience", "spins")
        out["spin_skill"] = _tables(db)
    return out


def test_collection_and_learning_match_the_stored_fixture(tmp_path: Path) -> None:
    got = _measure(tmp_path)
    if UPDATE:
        FIXTURE.parent.mkdir(parents=True, exist_ok=True)
        FIXTURE.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    expected = json.loads(FIXTURE.read_text(encoding="utf-8"))
    assert got == expected
