"""Turn a `TrainedNet` into the source of a standalone, numpy-only Python routine module.

This is rpllearn's snns2c: the learned weights become literal constants of a module whose
``predict`` is the net's forward pass (including input/output normalisation), so a learned
routine runs without torch or rpllearn.  The module is rendered from the template
`rpllearn/learn/templates/routine.py.j2` and laid out by `ruff format`, as the generated
plan package is (see `rpllearn.compiler.codegen`).  Rendering is deterministic (same net,
same text) and floats are written with `repr`, which round-trips every float64 exactly; the
generated ``predict`` therefore gives bit-for-bit the results of `TrainedNet.predict`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.codegen import format_python, template_environment
from rpllearn.learn import ACTIVATIONS, TrainedNet

__all__ = ["Reflection", "render_routine_module"]

_WIDTH = 100  # the longest header line left as given


@dataclass(frozen=True)
class Reflection:
    """The reflection of an abstraction, which a learned routine applies around its net.

    Where the reflection holds, the inputs at `negate_inputs` are negated before the net and
    the outputs at `negate_outputs` after it. `condition` is its source (None: the
    abstraction has no reflection); `numpy` the condition over the inputs, or None where it
    reads more than the inputs (the caller then passes the mask); `reads` the inputs it
    reads as (name, column, SI factor).
    """

    negate_inputs: tuple[int, ...] = ()
    negate_outputs: tuple[int, ...] = ()
    condition: str | None = None
    numpy: str | None = None
    reads: tuple[tuple[str, int, float], ...] = ()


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


def _header_lines(header: str) -> str:
    lines = [line.rstrip() for line in header.strip("\n").splitlines()]
    for line in lines:
        if not line.startswith("#"):
            raise ValueError(f"every header line must be a '#' comment, got {line!r}")
    # A caller's header line too long to wrap (a long path) would fail the line-length check;
    # rpllearn's own headers (`python_header`) never are.
    return "\n".join(line if len(line) <= _WIDTH else line + "  # noqa: E501" for line in lines)


def _floats(values: NDArray[np.float64]) -> list[float]:
    """The values of a parameter array as Python floats; a net with a non-finite parameter
    has no routine."""
    out = [float(v) for v in np.asarray(values, dtype=np.float64).ravel()]
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"cannot export a net with a non-finite parameter ({values!r})")
    return out


def _layers(net: TrainedNet) -> list[dict[str, object]]:
    """Each layer's weight rows and biases, as the template writes them."""
    return [
        {"weights": [_floats(row) for row in w], "biases": _floats(b)}
        for w, b in zip(net.weights, net.biases, strict=True)
    ]


def render_routine_module(
    net: TrainedNet,
    *,
    routine_name: str,
    input_names: Sequence[str],
    output_names: Sequence[str],
    header: str,
    reflection: Reflection | None = None,
) -> str:
    """Return the source of a standalone module computing ``net`` as a routine.

    The module imports only numpy and exports ``ROUTINE`` (the name given), ``INPUTS`` and
    ``OUTPUTS`` (name tuples in the given order), ``predict(inputs)`` mapping (n, k) -> (n, m)
    and ``predict_one(*values)``; with a `reflection`, also ``command(inputs, mask=None)``
    (the net with the reflection around it), ``reflect_mask`` and ``NEGATE_INPUTS`` /
    ``NEGATE_OUTPUTS``.  ``header`` (one or more ``#`` comment lines) is placed first,
    unchanged except that trailing whitespace is dropped and lines longer than 100
    characters get ``# noqa: E501``.  The text passes ``mypy --strict``, ruff and
    ``ruff format --check``, and the same net gives byte-identical text.  Raises
    `ValueError` for names that do not fit the net, a header that is not a comment, or
    non-finite parameters.
    """
    if not isinstance(routine_name, str) or not routine_name:
        raise ValueError("routine_name must be a non-empty string")
    if net.activation not in ACTIVATIONS:
        raise ValueError(f"cannot export activation {net.activation!r}")
    normalisation = [
        (f"_{attr.upper()}", _floats(getattr(net, attr)))
        for attr in ("x_mean", "x_std", "y_mean", "y_std")
    ]
    text = (
        template_environment("rpllearn.learn")
        .get_template("routine.py.j2")
        .render(
            header=_header_lines(header),
            routine_name=routine_name,
            activation=net.activation,
            inputs=_check_names("inputs", input_names, net.n_inputs),
            outputs=_check_names("outputs", output_names, net.n_outputs),
            normalisation=normalisation,
            layers=_layers(net),
            reflection=reflection,
        )
    )
    return format_python({"routine.py": text})["routine.py"]
