"""`rpllearn learn`: errors a user can act on, exit codes, and the files it writes."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.store import EpisodeStore
from rpllearn.errors import TrainError
from rpllearn.learn.artifact import load_artifact
from rpllearn.learn.problem import learn_problem
from rpllearn.progress import mse_text
from rpllearn.runtime.executor import collect

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
RPLLEARN = Path(sys.executable).parent / "rpllearn"


@pytest.fixture
def fast_only(compiled: Compiled, work: Path) -> Path:
    """A database holding only `medium_curves_fast`: variant_3's experiences, not variant_1's."""
    db = work / "fast.duckdb"
    collect(compiled, db, "nav_experience", "medium_curves_fast")
    return db


@pytest.mark.slow
def test_no_selected_experiences_is_a_train_error_naming_the_collect_command(
    compiled: Compiled, fast_only: Path
) -> None:
    with pytest.raises(TrainError) as err:
        learn_problem(compiled, fast_only, "variant_1")
    message = str(err.value)
    assert "no experiences selected for learning problem 'variant_1'" in message
    advice = f"rpllearn collect {AGILO} --db {fast_only} -e nav_experience -d medium_curves"
    assert advice in message
    assert not message.endswith("medium_curves_fast")


@pytest.mark.slow
def test_learn_exits_2_without_a_traceback_when_nothing_is_selected(
    compiled: Compiled, fast_only: Path, work: Path
) -> None:
    out = subprocess.run(
        [str(RPLLEARN), "learn", str(AGILO), "--problem", "variant_1", "--db", str(fast_only)],
        capture_output=True,
        text=True,
        cwd=work,
        check=False,
    )
    assert out.returncode == 2, out.stdout + out.stderr
    assert "error: no experiences selected for learning problem 'variant_1'" in out.stderr
    assert "-e nav_experience -d medium_curves" in out.stderr
    assert "Traceback" not in out.stderr + out.stdout
    assert not (work / "runs" / "agilo" / "models" / "variant_1.npz").exists()


def test_learn_on_a_database_with_only_the_schema_exits_2(compiled: Compiled, work: Path) -> None:
    db = work / "empty.duckdb"
    with EpisodeStore(db, compiled.ir):
        pass
    result = CliRunner().invoke(app, ["learn", str(AGILO), "-p", "variant_3", "--db", str(db)])
    assert result.exit_code == 2
    assert "-e nav_experience -d medium_curves_fast" in result.output
    assert "rpllearn collect <specs>" not in result.output
    assert "Traceback" not in result.output


def test_learn_without_a_database_exits_2(compiled: Compiled, work: Path) -> None:
    result = CliRunner().invoke(
        app, ["learn", str(AGILO), "-p", "variant_2", "--db", str(work / "missing.duckdb")]
    )
    assert result.exit_code == 2
    assert "no episode database" in result.output and "rpllearn collect" in result.output


def test_learn_refuses_models_under_a_missing_directory(compiled: Compiled, work: Path) -> None:
    models = work / "no" / "such" / "models"
    result = CliRunner().invoke(
        app,
        ["learn", str(AGILO), "-p", "variant_2", "--models", str(models)],
        env={"COLUMNS": "300"},
    )
    assert result.exit_code == 2
    text = re.sub(r"[\s\u2500-\u257f]+", " ", result.output)  # the error box unwrapped
    assert f"{models.parent} does not exist" in text
    assert not (work / "no").exists()


@pytest.mark.slow
def test_learn_unknown_problem_exits_2(compiled: Compiled, fast_only: Path) -> None:
    result = CliRunner().invoke(
        app, ["learn", str(AGILO), "-p", "variant_9", "--db", str(fast_only)]
    )
    assert result.exit_code == 2, result.output
    assert "variant_9" in result.output
    assert "Traceback" not in result.output


@pytest.mark.slow
def test_learn_writes_the_artifact_and_the_routine_module(
    compiled: Compiled, fast_only: Path, work: Path
) -> None:
    result = CliRunner().invoke(
        app,
        ["learn", str(AGILO), "-p", "variant_3", "--db", str(fast_only), "--models", "m"],
    )
    assert result.exit_code == 0, result.output
    assert "variant_3: " in result.output and " experiences, train mse " in result.output
    # the held-out fifth's error (validation_fraction 0.2 by default), as the artifact has it
    shown = re.search(
        r", validation mse (\d+\.\d{4}) \(of outputs scaled to variance 1\); validation rmse "
        r"c_trans (\S+) m/s, c_rot (\S+) deg/s -> ",
        result.output,
    )
    assert shown is not None, result.output
    _, metadata = load_artifact(work / "m" / "variant_3.npz")
    assert shown.group(1) == f"{metadata['val_mse']:.4f}"
    # each output's held-out error in its declared unit, as the artifact records it
    rmse = metadata["val_rmse"]
    assert set(rmse) == {"c_trans", "c_rot"}
    assert (shown.group(2), shown.group(3)) == (f"{rmse['c_trans']:.4g}", f"{rmse['c_rot']:.4g}")
    assert 0.0 < rmse["c_trans"] < 1.2 and 0.0 < rmse["c_rot"] < 400.0
    assert (work / "m" / "variant_3.npz").is_file()
    assert (work / "m" / "routine_variant_3.py").is_file()


def test_the_errors_say_their_scale_and_when_they_are_no_better_than_the_mean() -> None:
    assert mse_text(0.01234, 0.02) == (
        "train mse 0.0123, validation mse 0.0200 (of outputs scaled to variance 1)"
    )
    assert mse_text(0.5, None) == "train mse 0.5000 (of outputs scaled to variance 1)"
    # z-normalised outputs: an error of 1 is what predicting their mean scores
    for train, val in ((0.3, 1.2), (1.0, None)):
        assert mse_text(train, val).endswith(
            "; no better than their mean: check the selection and the inputs)"
        )
