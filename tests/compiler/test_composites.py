"""Composite state variables (`StateVariables.composites`) in the IR and the generated package.

Each composite is a read-only `State` property stacking its parts on the last axis, and the
`COMPOSITES` table names its parts; both are checked against hand-stacked arrays.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
import pytest

from rpllearn.compiler.ir import CompositeIR
from rpllearn.compiler.pipeline import Compiled


def _state(state: ModuleType, n: int, seed: int) -> object:
    rng = np.random.default_rng(seed)
    return state.state_from_mapping({v: rng.normal(size=n) for v in state.VARIABLES})


def test_the_ir_carries_the_composites_in_spec_order(packages: dict[str, Compiled]) -> None:
    assert packages["agilo"].ir.composites == (
        CompositeIR("pos", "position(robot)", ("x", "y")),
        CompositeIR("pose", "pose(robot)", ("x", "y", "theta")),
    )
    assert packages["kitchen_sink"].ir.composites[1] == CompositeIR("x_pair", None, ("x", "ball_x"))
    assert packages["spin_skill"].ir.composites == ()


@pytest.mark.parametrize("project", ["agilo", "kitchen_sink"])
def test_each_composite_stacks_its_parts(
    project: str, agilo: dict[str, ModuleType], sink: dict[str, ModuleType]
) -> None:
    state = (agilo if project == "agilo" else sink)["state"]
    s = _state(state, 5, seed=3)
    assert state.COMPOSITES
    assert "COMPOSITES" in state.__all__
    for name, parts in state.COMPOSITES.items():
        value = getattr(s, name)
        assert value.dtype == np.float64
        assert value.shape == (5, len(parts))
        expected = np.stack([getattr(s, p) for p in parts], axis=-1)
        np.testing.assert_array_equal(value, expected)


def test_agilo_pose_is_si_and_read_only(agilo: dict[str, ModuleType]) -> None:
    state = agilo["state"]
    assert state.COMPOSITES == {"pos": ("x", "y"), "pose": ("x", "y", "theta")}
    s = state.state_from_mapping(
        {
            v: state.to_si(v, np.array([1.0, 2.0]) * (90.0 if v == "theta" else 1.0))
            for v in state.VARIABLES
        }
    )
    np.testing.assert_allclose(s.pose, [[1.0, 1.0, np.pi / 2], [2.0, 2.0, np.pi]], rtol=1e-15)
    np.testing.assert_array_equal(s.pos, s.pose[:, :2])
    # A property without a setter on a frozen dataclass: assignment fails either way.
    with pytest.raises((AttributeError, TypeError)):
        s.pose = s.pose
    assert "pose(robot)" in (type(s).pose.__doc__ or "")
    assert "(x, y, theta)" in (type(s).pose.__doc__ or "")


def test_a_project_without_composites_has_an_empty_table(spin: dict[str, ModuleType]) -> None:
    assert spin["state"].COMPOSITES == {}
