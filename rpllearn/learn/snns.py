"""A trained net as an SNNS network definition file (`.net`, "V1.4-3D"), and a reader of it.

A learning element with ``system: SNNS`` is written in the text format SNNS and JavaNNS load
(the layout of SNNS's ``kr_io.c``: the header lines, then the ``unit default section``, the
``unit definition section`` with one row per unit and the ``connection definition
section`` with ``target | site | source:weight, ...``).  The units are numbered layer by
layer: the input units (``i``, ``Act_Identity``), the hidden units (``h``, the element's
activation: ``Act_Logistic`` or ``Act_TanH``, the file's default) and the output units
(``o``, ``Act_IdentityPlusBias``: our output layer is linear with a bias, which SNNS's
``Act_Identity`` ignores).  Every output function is ``Out_Identity``.

SNNS has no input or output normalisation, so the net in the file takes normalised inputs
``(x - input_mean) / input_scale`` and gives normalised outputs, de-normalised with
``y * output_scale + output_mean``; those four vectors go to a side file
``<problem>.norm.json``.  Weights and biases are written with every digit of their float64
value (``%f`` in SNNS's reader takes them; SNNS itself keeps single precision), so the file
read back by :func:`read_net` computes exactly the net's forward pass.  The file is the same
for the same net: its ``generated at`` line names rpllearn, not a time.

numpy only, like the rest of what follows training.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from rpllearn.errors import StorageError, TrainError
from rpllearn.fileio import write_atomic
from rpllearn.learn import TrainedNet
from rpllearn.spec.models.learning import SNNS_ACT_FUNCS, SNNS_LEARNING_FUNCTIONS

__all__ = [
    "NETFILE_VERSION",
    "NetNames",
    "SnnsNet",
    "SnnsUnit",
    "net_text",
    "parse_net",
    "read_net",
    "read_norm",
    "snns_learning_function",
    "write_snns",
]

NETFILE_VERSION: Final = "V1.4-3D"
_TITLE: Final = "SNNS network definition file"
_UPDATE: Final = "Topological_Order"
_INPUT_ACT, _OUTPUT_ACT, _OUT_FUNC = "Act_Identity", "Act_IdentityPlusBias", "Out_Identity"
_BEST_LINE_LEN: Final = 132  # SNNS wraps a connection row after as many links as fit
Arr = NDArray[np.float64]


def _logistic(z: Arr) -> Arr:
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * z)), dtype=np.float64)


# net input and bias -> activation, for the activation functions the reader evaluates
_ACT: Final[Mapping[str, Callable[[Arr, float], Arr]]] = {
    "Act_Identity": lambda s, b: s,
    "Act_IdentityPlusBias": lambda s, b: s + b,
    "Act_Logistic": lambda s, b: _logistic(s + b),
    "Act_TanH": lambda s, b: np.tanh(s + b),
}


@dataclass(frozen=True)
class SnnsUnit:
    """A row of the unit definition section (its functions with the defaults filled in)."""

    no: int
    name: str
    act: float
    bias: float
    st: str  # i, h or o
    position: tuple[int, int, int]
    act_func: str
    out_func: str


@dataclass(frozen=True)
class SnnsNet:
    """An SNNS network file as read: its header, units and links (target -> sources)."""

    name: str
    version: str
    header: Mapping[str, str]
    units: tuple[SnnsUnit, ...]
    links: Mapping[int, tuple[tuple[int, float], ...]]  # target -> ((source, weight), ...)

    @property
    def n_connections(self) -> int:
        return sum(len(v) for v in self.links.values())

    def forward(self, x: Arr) -> Arr:
        """The output units' activations for input-unit activations `x` (n, inputs), the
        units updated in their order (``Topological_Order``), every output function the
        identity."""
        xs = np.asarray(x, dtype=np.float64)
        inputs = [u for u in self.units if u.st == "i"]
        if xs.ndim != 2 or xs.shape[1] != len(inputs):
            raise ValueError(f"expected inputs of shape (n, {len(inputs)}), got {xs.shape}")
        out: dict[int, Arr] = {u.no: xs[:, j] for j, u in enumerate(inputs)}
        for u in self.units:
            if u.st == "i":
                continue
            if u.act_func not in _ACT or u.out_func != _OUT_FUNC:
                raise ValueError(f"unit {u.no}: cannot evaluate {u.act_func}/{u.out_func}")
            total = np.zeros(xs.shape[0])
            for source, weight in self.links.get(u.no, ()):
                total = total + weight * out[source]
            out[u.no] = _ACT[u.act_func](total, u.bias)
        outputs = [out[u.no] for u in self.units if u.st == "o"]
        return np.stack(outputs, axis=-1) if outputs else np.zeros((xs.shape[0], 0))


def snns_learning_function(function: str) -> str:
    """SNNS's name of a learning function; `TrainError` for one SNNS does not have."""
    name = SNNS_LEARNING_FUNCTIONS.get(function)  # type: ignore[call-overload]
    if name is None:
        raise TrainError(
            f"system SNNS has no learning function '{function}' "
            f"(one of: {', '.join(SNNS_LEARNING_FUNCTIONS)})"
        )
    return str(name)


def _hidden_act(activation: str) -> str:
    name = SNNS_ACT_FUNCS.get(activation)  # type: ignore[call-overload]
    if name is None:
        raise TrainError(
            f"system SNNS has no activation '{activation}' (one of: {', '.join(SNNS_ACT_FUNCS)})"
        )
    return str(name)


def _num(value: float) -> str:
    """Every digit of a float64 (the shortest text that reads back to the same value)."""
    return repr(float(value))


def _rule(widths: Sequence[int], last: int) -> str:
    """A section's dashed line: SNNS's reader counts its `|`."""
    return "".join("-" * w + "|" for w in widths) + "-" * last + "\n"


@dataclass(frozen=True)
class _Row:
    no: int
    name: str
    bias: float
    st: str
    position: tuple[int, int, int]
    act_func: str  # "" for the default


def _rows(net: TrainedNet, names: tuple[Sequence[str], Sequence[str]]) -> list[_Row]:
    """Every unit, layer by layer; hidden units have the default activation function."""
    sizes = [net.n_inputs, *(w.shape[0] for w in net.weights)]
    rows: list[_Row] = []
    for layer, size in enumerate(sizes):
        last = layer == len(sizes) - 1
        for j in range(size):
            if layer == 0:
                name, st, act, bias = names[0][j], "i", _INPUT_ACT, 0.0
            else:
                bias = float(net.biases[layer - 1][j])
                if last:
                    name, st, act = names[1][j], "o", _OUTPUT_ACT
                else:
                    name, st, act = f"h{layer}_{j + 1}", "h", ""
            rows.append(_Row(len(rows) + 1, name, bias, st, (2 + j, 2 + 3 * layer, 0), act))
    return rows


def _unit_section(rows: list[_Row]) -> str:
    no_w = max(len(str(len(rows))), 3)
    name_w = max(max(len(r.name) for r in rows), 8)
    bias_w = max(max(len(_num(r.bias)) for r in rows), 8)
    pos_len = max(len(str(c)) for r in rows for c in r.position)
    pos_w = max(pos_len * 3 + 2, 8)
    act_w = max(max((len(r.act_func) for r in rows), default=0), 8)
    head = (
        f"{'no.':>{no_w}} | {'typeName':<8} | {'unitName':<{name_w}} | {'act':<8} | "
        f"{'bias':<{bias_w}} | st | {'position':<{pos_w}} | {'act func':<{act_w}} | "
        "out func | sites\n"
    )
    rule = _rule([no_w + 1, 10, name_w + 2, 10, bias_w + 2, 4, pos_w + 2, act_w + 2, 10], 7)
    lines = [head, rule]
    for r in rows:
        x, y, z = r.position
        pos = f"{x:>{pos_len}},{y:>{pos_len}},{z:>{pos_len}}".ljust(pos_w)
        start = (
            f"{r.no:>{no_w}} | {'':<8} | {r.name:<{name_w}} | {0.0:8.5f} | "
            f"{_num(r.bias):>{bias_w}} | {r.st}  | {pos} |"
        )
        # SNNS writes a unit's functions only where they differ from the defaults.
        lines.append(
            start + ("||\n" if not r.act_func else f" {r.act_func:<{act_w}} | {'':<8} | \n")
        )
    lines.append(rule)
    return "".join(lines)


def _connection_section(net: TrainedNet, n_units: int) -> str:
    no_w = len(str(n_units))
    per_line = (_BEST_LINE_LEN - 15) // (no_w + 11)
    rule = _rule([7, 6], (no_w + 11) * per_line)
    lines = ["target | site | source:weight\n", rule]
    first_source = 1
    first_target = net.n_inputs + 1
    for w in net.weights:
        n_out, n_in = w.shape
        for i in range(n_out):
            links = [f" {first_source + k:>{no_w}}:{_num(w[i, k])}" for k in range(n_in)]
            chunks = [",".join(links[a : a + per_line]) for a in range(0, n_in, per_line)]
            lines.append(f"{first_target + i:>6} | {' ':<4} |" + ",\n               ".join(chunks))
            lines.append("\n")
        first_source += n_in
        first_target += n_out
    lines.append(rule)
    return "".join(lines)


@dataclass(frozen=True)
class NetNames:
    """The names an SNNS network file gives: the network's, and its input and output
    units' (one for each of the net's inputs and outputs)."""

    name: str
    inputs: Sequence[str]
    outputs: Sequence[str]


def net_text(
    net: TrainedNet, names: NetNames, *, learning_function: str = "rprop", by: str = "rpllearn"
) -> str:
    """The SNNS network definition file of `net` (normalised inputs and outputs);
    ``by`` is what the file says it was generated by."""
    name, input_names, output_names = names.name, names.inputs, names.outputs
    if len(input_names) != net.n_inputs or len(output_names) != net.n_outputs:
        raise TrainError(
            f"{len(input_names)} input and {len(output_names)} output names for a net of "
            f"{net.n_inputs} inputs and {net.n_outputs} outputs"
        )
    for unit_name in (name, *input_names, *output_names):
        if not unit_name or any(c.isspace() or c in ",|" for c in unit_name):
            raise TrainError(f"'{unit_name}' cannot be a name in an SNNS network file")
    default_act = _hidden_act(net.activation)
    rows = _rows(net, (input_names, output_names))
    n_links = sum(int(w.size) for w in net.weights)
    header = (
        f"{_TITLE} {NETFILE_VERSION}\ngenerated at {by}\n\n"
        f"network name : {name}\nsource files :\nno. of units : {len(rows)}\n"
        f"no. of connections : {n_links}\nno. of unit types : 0\nno. of site types : 0\n"
        f"\n\nlearning function : {snns_learning_function(learning_function)}\n"
        f"update function   : {_UPDATE}\n"
    )
    act_w = max(len(default_act), 8)
    default = (
        "\n\nunit default section :\n\n"
        f"act      | bias     | st | subnet | layer | {'act func':<{act_w}} | out func\n"
        + _rule([9, 10, 4, 8, 7, act_w + 2], len(_OUT_FUNC) + 1)
        + f"{0.0:8.5f} | {0.0:8.5f} | h  | {0:>6} | {1:>5} | {default_act:<{act_w}} | "
        f"{_OUT_FUNC} \n" + _rule([9, 10, 4, 8, 7, act_w + 2], len(_OUT_FUNC) + 1)
    )
    units = "\n\nunit definition section :\n\n" + _unit_section(rows)
    links = "\n\nconnection definition section :\n\n" + _connection_section(net, len(rows))
    return header + default + units + links


def write_snns(
    net: TrainedNet,
    out_dir: Path,
    names: NetNames,
    *,
    learning_function: str = "rprop",
    by: str = "rpllearn",
) -> tuple[Path, Path]:
    """Write ``<name>.net`` (:func:`net_text`) and its normaliser ``<name>.norm.json`` to
    `out_dir`."""
    text = net_text(net, names, learning_function=learning_function, by=by)
    name, input_names, output_names = names.name, names.inputs, names.outputs
    norm = {
        "net": f"{name}.net",
        "inputs": list(input_names),
        "outputs": list(output_names),
        "input_mean": [float(v) for v in net.x_mean],
        "input_scale": [float(v) for v in net.x_std],
        "output_mean": [float(v) for v in net.y_mean],
        "output_scale": [float(v) for v in net.y_std],
        "use": "net inputs are (x - input_mean) / input_scale; outputs are "
        "y * output_scale + output_mean",
    }
    net_path, norm_path = out_dir / f"{name}.net", out_dir / f"{name}.norm.json"
    try:
        write_atomic(net_path, text.encode("ascii"))
        write_atomic(norm_path, (json.dumps(norm, indent=2, allow_nan=False) + "\n").encode())
    except OSError as exc:
        raise TrainError(f"cannot write the SNNS network file {net_path}: {exc}") from exc
    return net_path, norm_path


# --- reading -----------------------------------------------------------------------------


def _sections(lines: list[str]) -> tuple[list[str], dict[str, list[str]]]:
    """The header lines, and each section's table rows (between its two dashed lines)."""
    header: list[str] = []
    sections: dict[str, list[str]] = {}
    current: str | None = None
    rules = 0
    for line in lines:
        stripped = line.strip()
        if current is None or rules >= 2:
            if stripped.endswith(" :") and stripped.endswith("section :"):
                current, rules = stripped[:-2].strip(), 0
                sections[current] = []
            elif current is None and stripped:
                header.append(stripped)
            continue
        if stripped.startswith("-") and set(stripped) <= {"-", "|"}:
            rules += 1
        elif rules == 1 and stripped:
            sections[current].append(line.rstrip("\n"))
    return header, sections


def _fields(row: str, n: int, what: str) -> list[str]:
    parts = [p.strip() for p in row.split("|")]
    if len(parts) < n:
        raise ValueError(f"{what} row has {len(parts)} columns, expected {n}: {row!r}")
    return parts


def _units(rows: list[str], defaults: tuple[float, float, str, str, str]) -> list[SnnsUnit]:
    units: list[SnnsUnit] = []
    for row in rows:
        f = _fields(row, 9, "unit definition")
        no = int(f[0])
        if no != len(units) + 1:
            raise ValueError(f"unit {no} where unit {len(units) + 1} was expected")
        if f[1]:
            raise ValueError(f"unit {no} has a unit type ({f[1]}); types are not read")
        x, y, *z = (int(c) for c in f[6].split(","))
        units.append(
            SnnsUnit(
                no=no,
                name=f[2],
                act=float(f[3]) if f[3] else defaults[0],
                bias=float(f[4]) if f[4] else defaults[1],
                st=f[5] or defaults[2],
                position=(x, y, z[0] if z else 0),
                act_func=f[7] or defaults[3],
                out_func=f[8] or defaults[4],
            )
        )
    return units


def _links(rows: list[str]) -> dict[int, tuple[tuple[int, float], ...]]:
    links: dict[int, list[tuple[int, float]]] = {}
    target: int | None = None
    for row in rows:
        if "|" in row:
            f = _fields(row, 3, "connection definition")
            if f[1]:
                raise ValueError(f"unit {f[0]} has links to site {f[1]}; sites are not read")
            target, rest = int(f[0]), f[2]
            links.setdefault(target, [])
        elif target is None:
            raise ValueError(f"links before the first target unit: {row!r}")
        else:
            rest = row
        for item in (s.strip() for s in rest.split(",")):
            if item:
                source, _, weight = item.partition(":")
                links[target].append((int(source), float(weight)))
    return {t: tuple(v) for t, v in links.items()}


def parse_net(text: str) -> SnnsNet:
    """An SNNS network definition file's units and links (`ValueError` if malformed).

    Reads the sections a feed-forward net needs (header, unit defaults, units,
    connections); subnet, layer and 3D translation sections are skipped, and units with
    types or sites are refused."""
    header_lines, sections = _sections(text.splitlines())
    if not header_lines or not header_lines[0].startswith(_TITLE):
        raise ValueError(f"not an SNNS network file (no '{_TITLE}' line)")
    version = header_lines[0][len(_TITLE) :].strip()
    header = {}
    for line in header_lines[1:]:
        key, sep, value = line.partition(":")
        if sep:
            header[" ".join(key.split())] = value.strip()
    unknown = set(sections) - {
        "unit default section",
        "unit definition section",
        "connection definition section",
        "subnet definition section",
        "layer definition section",
        "3D translation section",
    }
    if unknown:
        raise ValueError(f"sections this reader does not read: {', '.join(sorted(unknown))}")
    defaults: tuple[float, float, str, str, str] = (0.0, 0.0, "h", "Act_Logistic", _OUT_FUNC)
    if sections.get("unit default section"):
        d = _fields(sections["unit default section"][0], 7, "unit default")
        defaults = (float(d[0]), float(d[1]), d[2], d[5], d[6])
    units = _units(sections.get("unit definition section", []), defaults)
    links = _links(sections.get("connection definition section", []))
    net = SnnsNet(header.get("network name", ""), version, header, tuple(units), links)
    for key, actual in (("no. of units", len(units)), ("no. of connections", net.n_connections)):
        if key in header and int(header[key]) != actual:
            raise ValueError(f"the header says {key} {header[key]}, the sections hold {actual}")
    return net


def read_net(path: Path) -> SnnsNet:
    """Read an SNNS network definition file; `StorageError` naming it if it is malformed."""
    try:
        return parse_net(Path(path).read_text(encoding="ascii"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise StorageError(f"{path}: not a readable SNNS network file: {exc}") from exc


def read_norm(path: Path) -> dict[str, Arr]:
    """The normaliser side file: input_mean, input_scale, output_mean, output_scale."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        keys = ("input_mean", "input_scale", "output_mean", "output_scale")
        return {k: np.asarray(data[k], dtype=np.float64) for k in keys}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StorageError(f"{path}: not a readable normaliser file: {exc}") from exc
