"""Model files: a `TrainedNet` plus JSON metadata in one self-checking ``.npz`` file.

The file holds only plain numeric arrays (written with `np.savez`, read back with
``allow_pickle=False``; nothing is ever unpickled):

- ``__format__``: the ASCII magic ``rpllearn-trained-net`` as uint8,
- ``__version__``: int64 ``[FORMAT_VERSION]``,
- ``__net__``: JSON ``{"activation": ..., "layers": L}`` as UTF-8 uint8,
- ``__metadata__``: the caller's JSON metadata as UTF-8 uint8,
- ``w0 .. w{L-1}``, ``b0 .. b{L-1}``, ``x_mean``, ``x_std``, ``y_mean``, ``y_std``: float64,
- ``history``: float64 (cycles, 2),
- ``__digest__``: the ASCII hex sha256 over every other entry (name, dtype, shape, bytes, in
  sorted name order).

numpy only: loading a model must not need torch.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import StorageError
from rpllearn.fileio import write_atomic
from rpllearn.learn import TrainedNet

__all__ = ["FORMAT_VERSION", "JSONValue", "load_artifact", "save_artifact"]

JSONValue: TypeAlias = "bool | int | float | str | list[JSONValue] | dict[str, JSONValue] | None"

FORMAT_VERSION = 1
_MAGIC = b"rpllearn-trained-net"
_FORMAT, _VERSION, _NET, _METADATA, _DIGEST = (
    "__format__",
    "__version__",
    "__net__",
    "__metadata__",
    "__digest__",
)
_NORM = ("x_mean", "x_std", "y_mean", "y_std")


def _bytes_array(data: bytes) -> NDArray[np.uint8]:
    return np.frombuffer(data, dtype=np.uint8).copy()


def _digest(arrays: Mapping[str, NDArray[Any]]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == _DIGEST:
            continue
        arr = np.ascontiguousarray(arrays[name])
        head = f"{name}\0{arr.dtype.str}\0{arr.shape}\0".encode()
        h.update(len(head).to_bytes(8, "little"))
        h.update(head)
        h.update(arr.nbytes.to_bytes(8, "little"))
        h.update(arr.tobytes())
    return h.hexdigest()


def save_artifact(path: Path, net: TrainedNet, metadata: Mapping[str, JSONValue]) -> None:
    """Write ``net`` and ``metadata`` to ``path`` atomically (temp file + `os.replace`).

    Raises `StorageError` if the metadata is not JSON-serialisable or the file cannot be
    written.
    """
    path = Path(path)
    try:
        meta_json = json.dumps(dict(metadata), sort_keys=True, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise StorageError(f"{path}: metadata is not valid JSON: {exc}") from exc
    net_json = json.dumps({"activation": net.activation, "layers": len(net.weights)})
    arrays: dict[str, NDArray[Any]] = {
        _FORMAT: _bytes_array(_MAGIC),
        _VERSION: np.array([FORMAT_VERSION], dtype=np.int64),
        _NET: _bytes_array(net_json.encode("utf-8")),
        _METADATA: _bytes_array(meta_json.encode("utf-8")),
        "history": np.array(net.history, dtype=np.float64).reshape(len(net.history), 2),
    }
    for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        arrays[f"w{i}"] = np.ascontiguousarray(w, dtype=np.float64)
        arrays[f"b{i}"] = np.ascontiguousarray(b, dtype=np.float64)
    for name in _NORM:
        arrays[name] = np.ascontiguousarray(getattr(net, name), dtype=np.float64)
    arrays[_DIGEST] = _bytes_array(_digest(arrays).encode("ascii"))

    try:
        write_atomic(path, lambda fh: np.savez(fh, allow_pickle=False, **arrays))
    except OSError as exc:
        raise StorageError(f"{path}: cannot write artifact: {exc}") from exc


def _read_arrays(path: Path) -> dict[str, NDArray[Any]]:
    # A damaged zip makes zipfile/numpy raise almost anything (BadZipFile, EOFError,
    # NotImplementedError, UnicodeDecodeError, struct.error, zlib.error, ...), so every
    # failure while reading is reported as a StorageError naming the file.
    try:
        loaded = np.load(path, allow_pickle=False)
    except FileNotFoundError as exc:
        raise StorageError(f"{path}: artifact file does not exist") from exc
    except ValueError as exc:
        # np.load's fallback for unknown content is unpickling, which allow_pickle=False
        # refuses: text files, legacy torch pickles, ...
        raise StorageError(f"{path}: not an rpllearn artifact (not an .npz file)") from exc
    except Exception as exc:
        raise StorageError(f"{path}: unreadable or truncated artifact: {exc!r}") from exc
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise StorageError(f"{path}: not an rpllearn artifact (a bare .npy array, not .npz)")
    with loaded:
        if _FORMAT not in loaded.files:
            raise StorageError(f"{path}: not an rpllearn artifact (no {_FORMAT} entry)")
        arrays: dict[str, NDArray[Any]] = {}
        for name in loaded.files:
            try:
                value = loaded[name]
            except Exception as exc:
                raise StorageError(
                    f"{path}: corrupted or truncated artifact (entry {name!r}: {exc!r})"
                ) from exc
            if not isinstance(value, np.ndarray):
                raise StorageError(
                    f"{path}: not an rpllearn artifact (entry {name!r} is not an array)"
                )
            arrays[name] = value
    return arrays


def _text(arrays: Mapping[str, NDArray[Any]], name: str, path: Path) -> str:
    arr = arrays.get(name)
    if arr is None or arr.dtype != np.uint8 or arr.ndim != 1:
        raise StorageError(f"{path}: malformed artifact (entry {name!r} missing or not bytes)")
    try:
        return arr.tobytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StorageError(f"{path}: malformed artifact (entry {name!r} is not UTF-8)") from exc


def _float_array(arrays: Mapping[str, NDArray[Any]], name: str, path: Path) -> NDArray[Any]:
    arr = arrays.get(name)
    if arr is None:
        raise StorageError(f"{path}: malformed artifact (entry {name!r} missing)")
    if arr.dtype != np.float64:
        raise StorageError(f"{path}: malformed artifact (entry {name!r} is {arr.dtype})")
    return arr


def load_artifact(path: Path) -> tuple[TrainedNet, dict[str, Any]]:
    """Read a file written by `save_artifact` and return ``(net, metadata)``.

    Raises `StorageError` naming the file if it is missing, truncated, not an rpllearn
    artifact (any other file, e.g. text or a torch pickle), of another format version, or
    fails its sha256 check (tampered).
    """
    path = Path(path)
    arrays = _read_arrays(path)
    if _text(arrays, _FORMAT, path).encode("utf-8") != _MAGIC:
        raise StorageError(f"{path}: not an rpllearn artifact (wrong format marker)")
    version = arrays.get(_VERSION)
    if version is None or version.dtype != np.int64 or version.shape != (1,):
        raise StorageError(f"{path}: malformed artifact (no readable format version)")
    if int(version[0]) != FORMAT_VERSION:
        raise StorageError(
            f"{path}: artifact format version {int(version[0])} is not supported "
            f"(this rpllearn reads version {FORMAT_VERSION})"
        )
    stored = _text(arrays, _DIGEST, path)
    actual = _digest(arrays)
    if stored != actual:
        raise StorageError(
            f"{path}: artifact digest mismatch (stored sha256 {stored[:16]}..., "
            f"content {actual[:16]}...): the file was modified or corrupted"
        )
    try:
        header = json.loads(_text(arrays, _NET, path))
        metadata = json.loads(_text(arrays, _METADATA, path))
        activation = header["activation"]
        layers = int(header["layers"])
    except (ValueError, KeyError, TypeError) as exc:
        raise StorageError(f"{path}: malformed artifact header: {exc}") from exc
    if not isinstance(metadata, dict):
        raise StorageError(f"{path}: malformed artifact (metadata is not a JSON object)")
    try:
        net = TrainedNet(
            weights=tuple(_float_array(arrays, f"w{i}", path) for i in range(layers)),
            biases=tuple(_float_array(arrays, f"b{i}", path) for i in range(layers)),
            activation=str(activation),
            x_mean=_float_array(arrays, "x_mean", path),
            x_std=_float_array(arrays, "x_std", path),
            y_mean=_float_array(arrays, "y_mean", path),
            y_std=_float_array(arrays, "y_std", path),
            history=tuple(
                (float(t), float(v))
                for t, v in _float_array(arrays, "history", path).reshape(-1, 2)
            ),
        )
    except ValueError as exc:
        raise StorageError(f"{path}: inconsistent artifact: {exc}") from exc
    bad = [
        name
        for name, arr in (
            *((f"w{i}", w) for i, w in enumerate(net.weights)),
            *((f"b{i}", b) for i, b in enumerate(net.biases)),
            *((n, getattr(net, n)) for n in _NORM),
        )
        if not np.isfinite(arr).all()
    ]
    if bad:
        # A digest proves the file is what was written, not that what was written is a net.
        raise StorageError(
            f"{path}: the net holds non-finite values (in {', '.join(bad)}); it cannot be "
            "run: learn the problem again"
        )
    return net, metadata
