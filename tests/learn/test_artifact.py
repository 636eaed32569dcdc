"""Tests of the model file format: exact round trip and refusal of anything else."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rpllearn.errors import StorageError
from rpllearn.learn.artifact import FORMAT_VERSION, JSONValue, load_artifact, save_artifact
from rpllearn.learn.train import TrainConfig, TrainedNet, train


@pytest.fixture(scope="module")
def net() -> TrainedNet:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(60, 3))
    y = np.stack([x[:, 0] * x[:, 1], np.cos(x[:, 2])], axis=1)
    return train(x, y, TrainConfig(hidden_units=(5, 4), cycles=20, activation="tanh"))


METADATA: dict[str, JSONValue] = {
    "routine": "go_to_pose",
    "inputs": ["dx", "dy"],
    "spec_sha256": "ab" * 32,
    "nested": {"cycles": 20, "ok": True, "none": None, "f": 0.1},
}


def _assert_same_net(a: TrainedNet, b: TrainedNet) -> None:
    assert a.activation == b.activation
    assert len(a.weights) == len(b.weights)
    for xa, xb in zip(
        (*a.weights, *a.biases, a.x_mean, a.x_std, a.y_mean, a.y_std),
        (*b.weights, *b.biases, b.x_mean, b.x_std, b.y_mean, b.y_std),
        strict=True,
    ):
        assert xa.dtype == xb.dtype == np.float64
        assert np.array_equal(xa, xb)
    assert a.history == b.history


def test_round_trip_is_exact(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "model.npz"
    save_artifact(path, net, METADATA)
    loaded, metadata = load_artifact(path)
    _assert_same_net(net, loaded)
    assert metadata == METADATA
    assert np.array_equal(loaded.predict(np.ones((2, 3))), net.predict(np.ones((2, 3))))
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # no temp file left


def test_save_is_deterministic_and_overwrites(net: TrainedNet, tmp_path: Path) -> None:
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    save_artifact(a, net, METADATA)
    save_artifact(b, net, {"other": 1})
    save_artifact(b, net, METADATA)
    assert load_artifact(b)[1] == METADATA
    # numpy's zip writer stamps no times we depend on; the digest is content-only
    with np.load(a, allow_pickle=False) as za, np.load(b, allow_pickle=False) as zb:
        assert np.array_equal(za["__digest__"], zb["__digest__"])


def test_path_without_npz_suffix_is_kept(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "model.rplnet"
    save_artifact(path, net, {})
    assert path.exists()
    assert load_artifact(path)[1] == {}


def test_metadata_must_be_json(net: TrainedNet, tmp_path: Path) -> None:
    with pytest.raises(StorageError, match="metadata is not valid JSON"):
        save_artifact(tmp_path / "m.npz", net, {"x": float("nan")})
    with pytest.raises(StorageError, match="metadata is not valid JSON"):
        save_artifact(tmp_path / "m.npz", net, {"x": object()})  # type: ignore[dict-item]
    assert not list(tmp_path.iterdir())


def test_unwritable_directory_raises_storage_error(net: TrainedNet, tmp_path: Path) -> None:
    with pytest.raises(StorageError, match="cannot write"):
        save_artifact(tmp_path / "missing" / "m.npz", net, {})


json_values: st.SearchStrategy[Any] = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**62), 2**62)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4)
    ),
    max_leaves=12,
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(metadata=st.dictionaries(st.text(max_size=8), json_values, max_size=5))
def test_metadata_round_trips(net: TrainedNet, tmp_path: Path, metadata: dict[str, Any]) -> None:
    path = tmp_path / "h.npz"  # overwritten by every example, which is fine
    save_artifact(path, net, metadata)
    assert load_artifact(path)[1] == metadata


def _arrays(path: Path) -> dict[str, np.ndarray[Any, Any]]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _digest(arrays: dict[str, np.ndarray[Any, Any]]) -> np.ndarray[Any, Any]:
    # An independent re-implementation of the documented digest.
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == "__digest__":
            continue
        arr = np.ascontiguousarray(arrays[name])
        head = f"{name}\0{arr.dtype.str}\0{arr.shape}\0".encode()
        h.update(len(head).to_bytes(8, "little"))
        h.update(head)
        h.update(arr.nbytes.to_bytes(8, "little"))
        h.update(arr.tobytes())
    return np.frombuffer(h.hexdigest().encode(), dtype=np.uint8).copy()


def test_independent_digest_matches(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    arrays = _arrays(path)
    assert np.array_equal(arrays["__digest__"], _digest(arrays))


def test_tampered_array_raises_digest_mismatch(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    arrays = _arrays(path)
    arrays["w0"] = arrays["w0"].copy()
    arrays["w0"][0, 0] += 1e-9
    with path.open("wb") as fh:
        np.savez(fh, allow_pickle=False, **arrays)
    with pytest.raises(StorageError, match=r"m\.npz: artifact digest mismatch"):
        load_artifact(path)


def test_tampered_metadata_raises_digest_mismatch(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    arrays = _arrays(path)
    arrays["__metadata__"] = np.frombuffer(json.dumps({"evil": 1}).encode(), dtype=np.uint8)
    with path.open("wb") as fh:
        np.savez(fh, allow_pickle=False, **arrays)
    with pytest.raises(StorageError, match="digest mismatch"):
        load_artifact(path)


@pytest.mark.slow
def test_every_flipped_byte_is_refused(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    data = path.read_bytes()
    bad = tmp_path / "bad.npz"
    # every 7th byte plus the last ones: headers, array payloads, zip directory
    positions = sorted({*range(0, len(data), 7), *range(len(data) - 30, len(data))})
    accepted = []
    for pos in positions:
        flipped = bytearray(data)
        flipped[pos] ^= 0x5A
        bad.write_bytes(bytes(flipped))
        try:
            loaded, metadata = load_artifact(bad)
        except StorageError as exc:
            assert "bad.npz" in str(exc)
        else:
            # a flip in a zip field nobody reads (e.g. a timestamp) is harmless but must
            # still give back exactly the saved content
            _assert_same_net(net, loaded)
            assert metadata == METADATA
            accepted.append(pos)
    assert len(accepted) < len(positions) // 2


@pytest.mark.parametrize("keep", [0, 1, 10, 100, 0.5, 0.9, -1])
def test_truncated_file_raises_storage_error(net: TrainedNet, tmp_path: Path, keep: float) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    data = path.read_bytes()
    n = int(len(data) * keep) if isinstance(keep, float) else keep
    path.write_bytes(data[:n])
    with pytest.raises(StorageError, match=r"m\.npz"):
        load_artifact(path)


def test_text_file_raises_storage_error(tmp_path: Path) -> None:
    path = tmp_path / "notes.npz"
    path.write_text("weights: [1, 2, 3]\n")
    with pytest.raises(StorageError, match=r"notes\.npz: not an rpllearn artifact"):
        load_artifact(path)


def test_torch_pickle_raises_storage_error(tmp_path: Path) -> None:
    path = tmp_path / "model.pt"
    torch.save({"w": torch.ones(3)}, path)
    with pytest.raises(StorageError, match=r"model\.pt: not an rpllearn artifact"):
        load_artifact(path)
    legacy = tmp_path / "legacy.pt"
    torch.save({"w": torch.ones(3)}, legacy, _use_new_zipfile_serialization=False)
    with pytest.raises(StorageError, match=r"legacy\.pt: not an rpllearn artifact"):
        load_artifact(legacy)


def test_foreign_npz_and_npy_raise_storage_error(tmp_path: Path) -> None:
    npz = tmp_path / "other.npz"
    np.savez(npz, a=np.ones(3))
    with pytest.raises(StorageError, match="not an rpllearn artifact"):
        load_artifact(npz)
    npy = tmp_path / "other.npy"
    np.save(npy, np.ones(3))
    with pytest.raises(StorageError, match="not an rpllearn artifact"):
        load_artifact(npy)


def test_missing_file_raises_storage_error(tmp_path: Path) -> None:
    with pytest.raises(StorageError, match="does not exist"):
        load_artifact(tmp_path / "nope.npz")


def _rewrite(path: Path, **changes: np.ndarray[Any, Any]) -> None:
    arrays = _arrays(path)
    arrays.update(changes)
    arrays["__digest__"] = _digest(arrays)
    with path.open("wb") as fh:
        np.savez(fh, allow_pickle=False, **arrays)


def test_wrong_version_raises_storage_error(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    _rewrite(path, __version__=np.array([FORMAT_VERSION + 1], dtype=np.int64))
    with pytest.raises(StorageError, match=f"format version {FORMAT_VERSION + 1} is not supported"):
        load_artifact(path)


def test_wrong_magic_raises_storage_error(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    _rewrite(path, __format__=np.frombuffer(b"someone-else", dtype=np.uint8))
    with pytest.raises(StorageError, match="wrong format marker"):
        load_artifact(path)


def test_inconsistent_shapes_with_valid_digest_raise_storage_error(
    net: TrainedNet, tmp_path: Path
) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    _rewrite(path, x_mean=np.zeros(7))
    with pytest.raises(StorageError, match="inconsistent artifact: x_mean"):
        load_artifact(path)
    save_artifact(path, net, METADATA)
    _rewrite(path, w1=np.zeros((4, 5), dtype=np.float32))
    with pytest.raises(StorageError, match="'w1' is float32"):
        load_artifact(path)


def test_non_finite_parameters_with_a_valid_digest_are_refused(
    net: TrainedNet, tmp_path: Path
) -> None:
    path = tmp_path / "m.npz"
    for name in ("w0", "b1", "y_std"):
        save_artifact(path, net, METADATA)
        with np.load(path) as arrays:
            poisoned = np.array(arrays[name])
        poisoned.flat[0] = np.nan if name != "y_std" else np.inf
        _rewrite(path, **{name: poisoned})  # re-signed: the digest matches
        with pytest.raises(StorageError, match=rf"non-finite values \(in {name}\).*learn"):
            load_artifact(path)


def test_object_array_is_never_unpickled(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    arrays: dict[str, Any] = _arrays(path)
    arrays["__metadata__"] = np.array([{"a": 1}], dtype=object)
    with path.open("wb") as fh:
        np.savez(fh, allow_pickle=True, **arrays)
    with pytest.raises(StorageError, match=r"entry .__metadata__.*allow_pickle=False"):
        load_artifact(path)


@pytest.mark.slow
def test_loading_and_exporting_never_import_torch(net: TrainedNet, tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    save_artifact(path, net, METADATA)
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from rpllearn.learn.artifact import load_artifact\n"
        "from rpllearn.learn.export import render_routine_module\n"
        f"net, meta = load_artifact(Path({str(path)!r}))\n"
        "render_routine_module(net, routine_name='r', input_names=['a', 'b', 'c'],"
        " output_names=['x', 'y'], header='# h')\n"
        "assert 'torch' not in sys.modules, 'torch was imported'\n"
    )
    root = Path(__file__).resolve().parents[2]
    subprocess.run(
        [sys.executable, "-c", code], check=True, cwd=root, env={"PYTHONPATH": str(root)}
    )
