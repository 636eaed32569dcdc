"""Learning a problem: the generated routine is the model, and damaged models are refused.

The agilo experiences (`medium_curves`, `medium_curves_fast`) and the learned `variant_2`
are made once per session under pytest's base temporary directory and shared; every test
works in a temporary directory of its own (commands compile into `build/<project>` there).
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import Compiled, ensure_compiled
from rpllearn.errors import RpllearnError, StorageError, TrainError
from rpllearn.learn import TrainedNet
from rpllearn.learn.problem import LearnedRoutine, learn_problem, load_routine, routine_source

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
VENV_BIN = Path(sys.executable).parent


@pytest.fixture
def variant_2(compiled: Compiled, models: Path) -> LearnedRoutine:
    return load_routine(compiled, "variant_2", models)


def _inputs(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0.0, 3.0, n), rng.uniform(-180.0, 180.0, n)])  # m, deg


def _torch_forward(net: TrainedNet, x: np.ndarray) -> np.ndarray:
    """The same weights as a torch module: normalise, Linear + logistic, linear output."""
    layers: list[torch.nn.Module] = []
    for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        lin = torch.nn.Linear(w.shape[1], w.shape[0], dtype=torch.float64)
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(np.array(w)))
            lin.bias.copy_(torch.from_numpy(np.array(b)))
        layers.append(lin)
        if i < len(net.weights) - 1:
            assert net.activation == "logistic"
            layers.append(torch.nn.Sigmoid())
    module = torch.nn.Sequential(*layers)
    xt = (torch.from_numpy(x) - torch.from_numpy(np.array(net.x_mean))) / torch.from_numpy(
        np.array(net.x_std)
    )
    with torch.no_grad():
        y = module(xt) * torch.from_numpy(np.array(net.y_std)) + torch.from_numpy(
            np.array(net.y_mean)
        )
    return y.numpy()


# --- the generated routine is the model -----------------------------------------------------


@pytest.mark.slow
def test_learning_variant_2_records_what_it_learned_from(
    compiled: Compiled, agilo_db: Path, work: Path
) -> None:
    routine = learn_problem(compiled, agilo_db, "variant_2", work / "fresh")
    meta = routine.metadata
    assert meta["spec_sha256"] == compiled.ir.sha256
    assert (meta["inputs"], meta["outputs"]) == (["d", "phi"], ["c_trans", "c_rot"])
    assert meta["units"]["phi"] == "deg"
    assert meta["n_selected"] > 500
    assert "row_number()" in meta["query"]
    assert routine.artifact.exists() and routine.module_path.exists()
    # training is seeded: the same problem learned twice gives the same module, byte for byte
    again = learn_problem(compiled, agilo_db, "variant_2", work / "again")
    assert again.module_path.read_bytes() == routine.module_path.read_bytes()


@pytest.mark.slow
def test_generated_predict_equals_the_net_and_a_torch_forward_pass(
    variant_2: LearnedRoutine,
) -> None:
    mod = variant_2.module()
    x = _inputs(500)
    got = mod.predict(x)
    net = variant_2.net
    np.testing.assert_allclose(got, net.predict(x), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got, _torch_forward(net, x), rtol=0, atol=1e-12)
    assert mod.INPUTS == ("d", "phi") and mod.OUTPUTS == ("c_trans", "c_rot")
    assert mod.predict_one(1.0, 30.0) == pytest.approx(
        tuple(net.predict(np.array([[1.0, 30.0]]))[0])
    )


@pytest.mark.slow
def test_command_reflects_right_turns_into_mirrored_left_turns(variant_2: LearnedRoutine) -> None:
    mod = variant_2.module()
    net = variant_2.net
    x = _inputs(400, seed=1)
    right = x[:, 1] < 0
    assert 100 < right.sum() < 300
    mirrored = x * np.array([1.0, -1.0])
    y = mod.command(x)
    np.testing.assert_array_equal(mod.reflect_mask(x), right)
    # phi < 0: the net sees the mirrored input; c_rot is negated, c_trans is not
    np.testing.assert_allclose(y[right, 1], -net.predict(mirrored[right])[:, 1], atol=1e-12)
    np.testing.assert_allclose(y[right, 0], net.predict(mirrored[right])[:, 0], atol=1e-12)
    # phi >= 0: the net itself
    np.testing.assert_allclose(y[~right], net.predict(x[~right]), atol=1e-12)
    # so the command is odd in phi for c_rot and even for c_trans
    y_m = mod.command(mirrored)
    np.testing.assert_allclose(y_m[:, 1], -y[:, 1], atol=1e-9)
    np.testing.assert_allclose(y_m[:, 0], y[:, 0], atol=1e-9)
    # an explicit mask overrides the condition; the input is not modified
    before = x.copy()
    np.testing.assert_allclose(mod.command(x, np.zeros(len(x), np.bool_)), net.predict(x))
    np.testing.assert_array_equal(x, before)


@pytest.mark.slow
def test_routine_module_imports_with_numpy_only(variant_2: LearnedRoutine) -> None:
    path = str(variant_2.module_path)
    script = (
        "import importlib.util, sys\n"
        "import numpy as np\n"
        f"spec = importlib.util.spec_from_file_location('routine', {path!r})\n"
        "mod = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(mod)\n"
        "y = mod.command(np.array([[1.0, 20.0], [2.0, -45.0]]))\n"
        "assert y.shape == (2, 2), y.shape\n"
        "heavy = sorted(m for m in ('torch', 'rpllearn', 'duckdb', 'scipy') if m in sys.modules)\n"
        "print('heavy:', heavy)\n"
    )
    # -I: the working directory and PYTHON* settings do not leak into the interpreter
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    out = subprocess.run(
        [sys.executable, "-I", "-c", script],
        capture_output=True,
        text=True,
        cwd=variant_2.module_path.parent,
        env=env,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "heavy: []"


@pytest.mark.slow
def test_routine_module_passes_mypy_strict(variant_2: LearnedRoutine, tmp_path: Path) -> None:
    out = subprocess.run(
        [
            str(VENV_BIN / "mypy"),
            "--strict",
            "--no-error-summary",
            "--cache-dir",
            str(tmp_path / "mypy_cache"),
            str(variant_2.module_path),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.slow
def test_routine_source_is_what_was_written(compiled: Compiled, variant_2: LearnedRoutine) -> None:
    text = routine_source(compiled, "variant_2", variant_2.net)
    assert variant_2.module_path.read_text(encoding="utf-8") == text
    assert text.startswith("# generated by rpllearn ")
    assert f"sha256:{compiled.ir.sha256}" in text.splitlines()[0]


# --- damaged or foreign models are refused --------------------------------------------------


@pytest.mark.slow
def test_artifact_with_a_flipped_byte_is_refused(compiled: Compiled, models: Path) -> None:
    artifact = models / "variant_2.npz"
    data = bytearray(artifact.read_bytes())
    with zipfile.ZipFile(artifact) as zf:
        info = zf.getinfo("w0.npy")
    # a byte of the stored weights: the end of the member's data, after its local header
    h = info.header_offset
    name_len = int.from_bytes(data[h + 26 : h + 28], "little")
    extra_len = int.from_bytes(data[h + 28 : h + 30], "little")
    data[h + 30 + name_len + extra_len + info.file_size - 3] ^= 0x01
    artifact.write_bytes(bytes(data))
    with pytest.raises(RpllearnError) as err:
        load_routine(compiled, "variant_2", models)
    assert isinstance(err.value, StorageError)
    assert str(artifact) in str(err.value)
    assert "corrupt" in str(err.value) or "modified" in str(err.value)


@pytest.mark.slow
def test_artifact_rewritten_with_other_weights_fails_its_digest(
    compiled: Compiled, models: Path
) -> None:
    artifact = models / "variant_2.npz"
    with np.load(artifact, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["w0"] = arrays["w0"] * 1.01  # a consistent zip, but not the weights digested
    with artifact.open("wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(StorageError, match=r"digest mismatch.*modified or corrupted"):
        load_routine(compiled, "variant_2", models)


@pytest.mark.slow
def test_evaluate_exits_2_on_a_tampered_artifact(compiled: Compiled, models: Path) -> None:
    artifact = models / "variant_2.npz"
    data = bytearray(artifact.read_bytes())
    data[len(data) // 2] ^= 0xFF
    artifact.write_bytes(bytes(data))
    result = CliRunner().invoke(
        app,
        ["evaluate", str(AGILO), "--problems", "variant_2", "--tasks", "3", "--models",
         str(models), "--out", "report"],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    assert "error:" in result.output and str(artifact) in result.output
    assert "Traceback" not in result.output
    assert not Path("report/report.md").exists()


@pytest.mark.slow
def test_edited_routine_module_is_refused_and_a_deleted_one_regenerated(
    compiled: Compiled, models: Path
) -> None:
    module = models / "routine_variant_2.py"
    original = module.read_text(encoding="utf-8")
    module.write_text(original.replace("dtype=np.float64,", "dtype=np.float32,", 1), "utf-8")
    with pytest.raises(TrainError, match="does not match"):
        load_routine(compiled, "variant_2", models)
    module.unlink()
    routine = load_routine(compiled, "variant_2", models)
    assert routine.module_path.read_text(encoding="utf-8") == original


@pytest.mark.slow
def test_artifact_learned_from_other_specs_is_refused(agilo_db: Path, work: Path) -> None:
    spec = work / "agilo"
    spec.mkdir()
    for f in AGILO.glob("*.yaml"):
        (spec / f.name).write_text(f.read_text(encoding="utf-8"), encoding="utf-8")
    compiled = ensure_compiled([spec])
    learn_problem(compiled, agilo_db, "variant_2", work / "models")
    assert load_routine(compiled, "variant_2", work / "models").problem == "variant_2"
    # a changed comment changes the specs' hash but no document: the model still loads
    features = spec / "features.yaml"
    text = features.read_text(encoding="utf-8")
    features.write_text(text.replace("# The feature language", "# The feature languages", 1))
    commented = ensure_compiled([spec])
    assert commented.ir.sha256 != compiled.ir.sha256
    assert load_routine(commented, "variant_2", work / "models").problem == "variant_2"
    # so does a changed description: free text, which no model follows from
    text = features.read_text(encoding="utf-8")
    features.write_text(text.replace("heading change since the start", "heading change", 1))
    described = ensure_compiled([spec])
    assert load_routine(described, "variant_2", work / "models").problem == "variant_2"
    # a changed feature is what the model was learned from
    text = features.read_text(encoding="utf-8")
    assert "    unit: deg\n  - name: dtheta" in text
    features.write_text(
        text.replace("    unit: deg\n  - name: dtheta", "    unit: rad\n  - name: dtheta", 1)
    )
    edited = ensure_compiled([spec])
    with pytest.raises(TrainError, match="learned from other specs"):
        load_routine(edited, "variant_2", work / "models")
    result = CliRunner().invoke(
        app, ["evaluate", str(spec), "--problems", "variant_2", "--models", str(work / "models")]
    )
    assert result.exit_code == 2
    assert "learned from other specs" in result.output


def test_missing_routine_names_the_learn_command(compiled: Compiled, work: Path) -> None:
    with pytest.raises(TrainError, match=r"run: rpllearn learn \S+ --problem variant_3 --models"):
        load_routine(compiled, "variant_3", work / "nothing")
