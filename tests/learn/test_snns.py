"""The SNNS network definition file of a learned net (`system: SNNS`), written and read back.

A written file read back must compute the net's forward pass exactly (after the normaliser
of its side file), hold the counts its header states, keep SNNS's column layout, and the
reader must also take a network file SNNS itself wrote.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from rpllearn.cli import app
from rpllearn.compiler.pipeline import ensure_compiled
from rpllearn.errors import StorageError, TrainError
from rpllearn.learn import TrainedNet
from rpllearn.learn.artifact import load_artifact
from rpllearn.learn.problem import learn_problem
from rpllearn.learn.snns import NetNames, net_text, parse_net, read_net, read_norm, write_snns
from rpllearn.learn.train import TrainConfig, train
from rpllearn.progress import RunDisplay
from rpllearn.runtime.executor import collect

SPIN = Path(__file__).resolve().parents[2] / "tests" / "data" / "spin_skill"

# An SNNS 4.2 file as SNNS wrote it: ycollet/SNNS, contrib/enzo/benchmarks/xor/xor.net
# (the XOR benchmark of the ENZO extension, all weights zero).
XOR_NET = """\
SNNS network definition file V1.4-3D
generated at Thu Feb 10 10:55:26 1994

network name : xor_sc
source files :
no. of units : 8
no. of connections : 17
no. of unit types : 0
no. of site types : 0


learning function : Rprop
update function   : ENZO_prop


unit default section :

act      | bias     | st | subnet | layer | act func     | out func
---------|----------|----|--------|-------|--------------|-------------
 0.00000 |  0.00000 | h  |      0 |     1 | Act_Logistic | Out_Identity \n\
---------|----------|----|--------|-------|--------------|-------------


unit definition section :

no. | typeName | unitName | act      | bias     | st | position | act func | out func | sites
----|----------|----------|----------|----------|----|----------|----------|----------|-------
  1 |          |          |  0.00000 |  0.00000 | i  | 2,2,17    |||
  2 |          |          |  0.00000 |  0.00000 | i  | 3,2,17    |||
  3 |          |          |  0.00000 |  0.00000 | h  | 2,5,17    |||
  4 |          |          |  0.00000 |  0.00000 | h  | 3,5,17    |||
  5 |          |          |  0.00000 |  0.00000 | h  | 4,5,17    |||
  6 |          |          |  0.00000 |  0.00000 | h  | 5,5,17    |||
  7 |          |          |  0.00000 |  0.00000 | h  | 6,5,17    |||
  8 |          |          |  0.00000 |  0.00000 | o  | 2,8,17    |||
----|----------|----------|----------|----------|----|----------|----------|----------|-------


connection definition section :

target | site | source:weight
-------|------|------------------------------------------------------------------------------------------------------------
     3 |      | 2: 0.00000, 1: 0.00000
     4 |      | 2: 0.00000, 1: 0.00000
     5 |      | 2: 0.00000, 1: 0.00000
     6 |      | 2: 0.00000, 1: 0.00000
     7 |      | 2: 0.00000, 1: 0.00000
     8 |      | 7: 0.00000, 6: 0.00000, 5: 0.00000, 4: 0.00000, 3: 0.00000, 2: 0.00000, 1: 0.00000
-------|------|------------------------------------------------------------------------------------------------------------
"""


def _net(activation: str, hidden: tuple[int, ...], seed: int = 0) -> TrainedNet:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(60, 3)) * [1.0, 20.0, 0.1] + [0.0, 5.0, -1.0]
    y = np.stack([np.sin(x[:, 0]) + x[:, 2], 0.01 * x[:, 1] * x[:, 0]], axis=1)
    config = TrainConfig(hidden_units=hidden, cycles=15, activation=activation, seed=seed)  # type: ignore[arg-type]
    return train(x, y, config)


def _torch_predict(net: TrainedNet, x: np.ndarray) -> np.ndarray:
    act = {"logistic": torch.sigmoid, "tanh": torch.tanh}[net.activation]
    h = torch.from_numpy((x - net.x_mean) / net.x_std)
    for i, (w, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        h = torch.nn.functional.linear(h, torch.tensor(w), torch.tensor(b))
        if i < len(net.weights) - 1:
            h = act(h)
    return h.numpy() * net.y_std + net.y_mean


@pytest.mark.parametrize(("activation", "hidden"), [("logistic", (5,)), ("tanh", (4, 3))])
def test_a_written_file_reads_back_to_the_same_forward_pass(
    tmp_path: Path, activation: str, hidden: tuple[int, ...]
) -> None:
    net = _net(activation, hidden)
    net_path, norm_path = write_snns(
        net, tmp_path, NetNames("variant_2", ["d", "phi", "dtheta"], ["v", "w"])
    )
    assert (net_path.name, norm_path.name) == ("variant_2.net", "variant_2.norm.json")
    snns = read_net(net_path)
    norm = read_norm(norm_path)
    x = np.random.default_rng(7).normal(size=(200, 3)) * [2.0, 30.0, 0.5]
    got = snns.forward((x - norm["input_mean"]) / norm["input_scale"])
    got = got * norm["output_scale"] + norm["output_mean"]
    np.testing.assert_allclose(got, net.predict(x), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got, _torch_predict(net, x), rtol=0, atol=1e-12)


def test_the_header_counts_the_units_and_connections() -> None:
    net = _net("tanh", (4, 3))
    snns = parse_net(net_text(net, NetNames("m", ["a", "b", "c"], ["p", "q"])))
    assert snns.header["no. of units"] == str(3 + 4 + 3 + 2) == str(len(snns.units))
    assert snns.header["no. of connections"] == str(3 * 4 + 4 * 3 + 3 * 2)
    assert snns.n_connections == 30
    assert snns.version == "V1.4-3D"
    assert snns.header["learning function"] == "Rprop"
    assert snns.header["update function"] == "Topological_Order"
    assert [u.st for u in snns.units] == ["i"] * 3 + ["h"] * 7 + ["o"] * 2
    assert [u.name for u in snns.units][:3] == ["a", "b", "c"]
    assert {u.act_func for u in snns.units if u.st == "h"} == {"Act_TanH"}
    assert {u.act_func for u in snns.units if u.st == "o"} == {"Act_IdentityPlusBias"}


def test_the_layout_is_snns_s() -> None:
    """The lines SNNS's reader matches literally: titles, table heads and dashed rules."""
    text = net_text(
        _net("logistic", (5,)), NetNames("variant_1", ["d", "phi", "dtheta"], ["v", "w"])
    )
    lines = text.splitlines()
    assert lines[:3] == ["SNNS network definition file V1.4-3D", "generated at rpllearn", ""]
    assert "network name : variant_1" in lines
    for title in ("unit default section :", "unit definition section :"):
        assert title in lines
    assert "connection definition section :" in lines
    i = lines.index("unit default section :")
    assert lines[i + 2] == "act      | bias     | st | subnet | layer | act func     | out func"
    assert lines[i + 3] == "---------|----------|----|--------|-------|--------------|-------------"
    assert (
        lines[i + 4] == " 0.00000 |  0.00000 | h  |      0 |     1 | Act_Logistic | Out_Identity "
    )
    i = lines.index("unit definition section :")
    assert lines[i + 2].split("|")[0] == "no. "
    assert [c.strip() for c in lines[i + 2].split("|")] == [
        "no.", "typeName", "unitName", "act", "bias", "st", "position", "act func", "out func",
        "sites",
    ]  # fmt: skip
    assert lines[i + 3].count("|") == 9
    assert lines[i + 7].endswith("|||")  # a hidden unit with the default functions
    i = lines.index("connection definition section :")
    assert lines[i + 2] == "target | site | source:weight"
    assert lines[i + 3].startswith("-------|------|---")
    assert lines[i + 4].startswith("     4 |      |  1:")  # numbers as wide as the largest
    assert text == net_text(
        _net("logistic", (5,)), NetNames("variant_1", ["d", "phi", "dtheta"], ["v", "w"])
    )


def test_the_reader_takes_a_file_snns_wrote() -> None:
    snns = parse_net(XOR_NET)
    assert snns.name == "xor_sc"
    assert len(snns.units) == 8 and snns.n_connections == 17
    assert [u.st for u in snns.units] == ["i", "i", "h", "h", "h", "h", "h", "o"]
    assert snns.units[2].position == (2, 5, 17)
    assert {u.act_func for u in snns.units} == {"Act_Logistic"}  # the default section's
    assert snns.links[8][0] == (7, 0.0) and len(snns.links[8]) == 7
    # zero weights and biases: every hidden unit is logistic(0) = 0.5, so is the output
    np.testing.assert_array_equal(snns.forward(np.array([[0.0, 1.0], [1.0, 1.0]])), [[0.5], [0.5]])


def test_a_header_that_does_not_count_the_sections_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.net"
    bad.write_text(XOR_NET.replace("no. of connections : 17", "no. of connections : 16"))
    with pytest.raises(StorageError, match=r"no\. of connections 16, the sections hold 17"):
        read_net(bad)


def test_what_snns_lacks_is_a_train_error() -> None:
    net = _net("logistic", (2,))
    relu = TrainedNet(net.weights, net.biases, "relu", net.x_mean, net.x_std, net.y_mean, net.y_std)
    with pytest.raises(TrainError, match="system SNNS has no activation 'relu'"):
        net_text(relu, NetNames("m", ["a", "b", "c"], ["p", "q"]))
    with pytest.raises(TrainError, match="system SNNS has no learning function 'adam'"):
        net_text(net, NetNames("m", ["a", "b", "c"], ["p", "q"]), learning_function="adam")
    with pytest.raises(TrainError, match="cannot be a name"):
        net_text(net, NetNames("m", ["a", "b c", "c"], ["p", "q"]))


def test_learn_with_system_snns_writes_the_net_and_says_so(work: Path) -> None:
    specs = work / "spin"
    shutil.copytree(SPIN, specs)
    spin = specs / "spin.yaml"
    text = spin.read_text(encoding="utf-8")
    assert "name: spin_net\nsystem: torch\n" in text
    spin.write_text(
        text.replace("name: spin_net\nsystem: torch\n", "name: spin_net\nsystem: SNNS\n")
    )
    db = work / "spin.duckdb"
    collect(ensure_compiled([specs]), db, "spin_experience", "spins")
    result = CliRunner().invoke(
        app, ["learn", str(specs), "--problem", "spin_problem", "--db", str(db), "--models", "m"]
    )
    assert result.exit_code == 0, result.output
    line = result.output.strip().splitlines()[-1]
    assert line.startswith("learned spin_problem: ")
    assert "(system SNNS); SNNS network file m/spin_problem.net, its input/output " in line
    assert line.endswith("normalisation in m/spin_problem.norm.json")
    net, metadata = load_artifact(Path("m/spin_problem.npz"))
    assert metadata["system"] == "SNNS"
    snns = read_net(Path("m/spin_problem.net"))
    norm = read_norm(Path("m/spin_problem.norm.json"))
    assert json.loads(Path("m/spin_problem.norm.json").read_text())["inputs"] == metadata["inputs"]
    x = np.random.default_rng(1).normal(size=(50, net.n_inputs))
    got = snns.forward((x - norm["input_mean"]) / norm["input_scale"])
    got = got * norm["output_scale"] + norm["output_mean"]
    np.testing.assert_allclose(got, net.predict(x), rtol=0, atol=1e-12)
    # `rpllearn run` says the same of the model it learns
    shown: list[str] = []
    routine = learn_problem(ensure_compiled([specs]), db, "spin_problem", Path("m2"))
    RunDisplay(db, shown.append).learned(routine)
    assert shown[0].endswith(
        "(system SNNS); SNNS network file m2/spin_problem.net, its input/output "
        "normalisation in m2/spin_problem.norm.json"
    )
