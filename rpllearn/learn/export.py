"""Turn a `TrainedNet` into the source of a standalone, numpy-only Python routine module.

This is rpllearn's snns2c: the learned weights become literal constants of a module whose
``predict`` is the net's forward pass (including input/output normalisation), so a learned
routine runs without torch or rpllearn.  Rendering is deterministic (same net, same text)
and floats are written with `repr`, which round-trips every float64 exactly; the generated
``predict`` therefore gives bit-for-bit the results of `TrainedNet.predict`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.learn import TrainedNet

__all__ = ["render_routine_module"]

_WIDTH = 100
_INDENT = "    "

# Must be the same numpy expressions as rpllearn.learn.apply_activation, so that the
# routine reproduces TrainedNet.predict exactly.
_ACTIVATION_BODY = {
    "logistic": "    # Equal to 1 / (1 + exp(-z)) but never overflows.\n"
    "    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * z)), dtype=np.float64)\n",
    "tanh": "    return np.asarray(np.tanh(z), dtype=np.float64)\n",
    "relu": "    return np.asarray(np.maximum(z, 0.0), dtype=np.float64)\n",
}


def _float(v: Any) -> str:
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f"cannot export a net with a non-finite parameter ({f})")
    return repr(f)


def _str_literal(s: str) -> str:
    """A Python literal for ``s``, double-quoted where `repr` allows (as ruff format would)."""
    r = repr(s)
    if r.startswith("'") and '"' not in s:
        # repr chose single quotes, so s has no quote characters at all: swap the delimiters.
        return '"' + r[1:-1] + '"'
    return r


def _pack(items: Sequence[str], indent: str) -> list[str]:
    """Lay out ``items`` as a parenthesised tuple literal starting after ``indent``."""
    one_line = "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"
    if len(indent) + len(one_line) + 1 <= _WIDTH:  # +1 for a following comma
        return [one_line]
    inner = indent + _INDENT
    lines = ["("]
    current = ""
    for item in items:
        piece = item + ","
        candidate = f"{current} {piece}" if current else piece
        if current and len(inner) + len(candidate) > _WIDTH:
            lines.append(inner + current)
            current = piece
        else:
            current = candidate
    lines.append(inner + current)
    lines.append(indent + ")")
    # The first line carries no indent of its own: the caller places it.
    return lines


def _vector_literal(v: NDArray[np.float64], indent: str) -> list[str]:
    return _pack([_float(x) for x in v], indent)


def _matrix_literal(m: NDArray[np.float64], indent: str) -> list[str]:
    inner = indent + _INDENT
    lines = ["("]
    for row in m:
        row_lines = _vector_literal(row, inner)
        lines.append(inner + row_lines[0] + ("," if len(row_lines) == 1 else ""))
        lines.extend(row_lines[1:-1])
        if len(row_lines) > 1:
            lines.append(row_lines[-1] + ",")
    lines.append(indent + ")")
    return lines


def _array_constant(name: str, literal: list[str]) -> str:
    out = [f"{name}: NDArray[np.float64] = np.array("]
    out.append(_INDENT + literal[0])
    out.extend(literal[1:])
    out[-1] += ","
    out.append(_INDENT + "dtype=np.float64,")
    out.append(")")
    return "\n".join(out) + "\n"


def _names_constant(name: str, names: Sequence[str]) -> str:
    if not names:
        return f"{name}: tuple[str, ...] = ()\n"
    lines = [f"{name}: tuple[str, ...] = ("]
    lines.extend(f"{_INDENT}{_str_literal(n)}," for n in names)
    lines.append(")")
    return "\n".join(lines) + "\n"


def _check_names(kind: str, names: Sequence[str], expected: int) -> tuple[str, ...]:
    if isinstance(names, str):
        raise ValueError(f"{kind} must be a sequence of names, not a single string")
    result = tuple(names)
    if not all(isinstance(n, str) and n for n in result):
        raise ValueError(f"{kind} must be non-empty strings, got {result!r}")
    if len(result) != expected:
        raise ValueError(f"the net has {expected} {kind}, but {len(result)} names were given")
    if len(set(result)) != len(result):
        raise ValueError(f"{kind} names are not unique: {result!r}")
    return result


def _header_lines(header: str) -> list[str]:
    lines = [line.rstrip() for line in header.strip("\n").splitlines()]
    for line in lines:
        if not line.startswith("#"):
            raise ValueError(f"every header line must be a '#' comment, got {line!r}")
    # A caller's header may name long paths and a digest; keep the module lint-clean.
    return [line if len(line) <= _WIDTH else line + "  # noqa: E501" for line in lines]


def render_routine_module(
    net: TrainedNet,
    *,
    routine_name: str,
    input_names: Sequence[str],
    output_names: Sequence[str],
    header: str,
) -> str:
    """Return the source of a standalone module computing ``net`` as a routine.

    The module imports only numpy and exports ``ROUTINE`` (the name given), ``INPUTS`` and
    ``OUTPUTS`` (name tuples in the given order), ``predict(inputs)`` mapping (n, k) -> (n, m)
    and ``predict_one(*values)``.  ``header`` (one or more ``#`` comment lines) is placed
    first, unchanged except that trailing whitespace is dropped and lines longer than 100
    characters get ``# noqa: E501``.  The text passes ``mypy --strict`` and ruff, and the same
    net gives byte-identical text.  Raises `ValueError` for names that do not fit the net, a
    header that is not a comment, or non-finite parameters.
    """
    if not isinstance(routine_name, str) or not routine_name:
        raise ValueError("routine_name must be a non-empty string")
    inputs = _check_names("inputs", input_names, net.n_inputs)
    outputs = _check_names("outputs", output_names, net.n_outputs)
    if net.activation not in _ACTIVATION_BODY:
        raise ValueError(f"cannot export activation {net.activation!r}")
    n_layers = len(net.weights)

    parts: list[str] = []
    head = _header_lines(header)
    if head:
        parts.append("\n".join(head) + "\n")
    parts.append(
        f'"""Learned routine: a {n_layers}-layer perceptron exported by rpllearn.\n'
        "\n"
        "Hidden layers use the activation in ``ACTIVATION``; the output layer is linear.\n"
        "Inputs are z-normalised before the first layer and outputs de-normalised after the\n"
        "last, so ``predict`` works in the units of ``INPUTS`` and ``OUTPUTS``.\n"
        '"""\n'
        "\n"
        "from __future__ import annotations\n"
        "\n"
        "import numpy as np\n"
        "from numpy.typing import NDArray\n"
        "\n"
        '__all__ = ["ACTIVATION", "INPUTS", "OUTPUTS", "ROUTINE", "predict", "predict_one"]\n'
        "\n"
        f"ROUTINE: str = {_str_literal(routine_name)}\n"
        f"ACTIVATION: str = {_str_literal(net.activation)}\n"
    )
    parts.append(_names_constant("INPUTS", inputs))
    parts.append(_names_constant("OUTPUTS", outputs))
    parts.append("\n# Normalisation: x_n = (x - _X_MEAN) / _X_STD; y = y_n * _Y_STD + _Y_MEAN.\n")
    for attr in ("x_mean", "x_std", "y_mean", "y_std"):
        arr = getattr(net, attr)
        parts.append(_array_constant(f"_{attr.upper()}", _vector_literal(arr, _INDENT)))
    for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        kind = "output" if i == n_layers - 1 else "hidden"
        parts.append(f"\n# Layer {i} ({kind}): weights (out={w.shape[0]}, in={w.shape[1]}).\n")
        parts.append(_array_constant(f"_W{i}", _matrix_literal(w, _INDENT)))
        parts.append(_array_constant(f"_B{i}", _vector_literal(b, _INDENT)))

    parts.append(
        "\n\n"
        "def _activation(z: NDArray[np.float64]) -> NDArray[np.float64]:\n"
        + _ACTIVATION_BODY[net.activation]
    )
    forward = ["    h = (x - _X_MEAN) / _X_STD  # (n, k)"]
    for i in range(n_layers):
        if i < n_layers - 1:
            forward.append(f"    h = _activation(h @ _W{i}.T + _B{i})")
        else:
            forward.append(f"    h = h @ _W{i}.T + _B{i}  # (n, m)")
    parts.append(
        "\n\n"
        "def predict(inputs: NDArray[np.float64]) -> NDArray[np.float64]:\n"
        '    """Map inputs of shape (n, len(INPUTS)) to outputs of shape (n, len(OUTPUTS))."""\n'
        "    x = np.asarray(inputs, dtype=np.float64)\n"
        "    if x.ndim != 2 or x.shape[1] != len(INPUTS):\n"
        '        raise ValueError(f"expected inputs of shape (n, {len(INPUTS)}), got {x.shape}")\n'
        + "\n".join(forward)
        + "\n"
        "    return np.asarray(h * _Y_STD + _Y_MEAN, dtype=np.float64)\n"
        "\n\n"
        "def predict_one(*values: float) -> tuple[float, ...]:\n"
        '    """Map one input vector (in ``INPUTS`` order) to one output vector."""\n'
        "    if len(values) != len(INPUTS):\n"
        '        raise ValueError(f"expected {len(INPUTS)} values, got {len(values)}")\n'
        "    row = predict(np.array([values], dtype=np.float64))[0]\n"
        "    return tuple(float(v) for v in row)\n"
    )
    return "".join(parts)
