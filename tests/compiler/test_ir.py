"""The resolved IR of the spec projects."""

from __future__ import annotations

from rpllearn.compiler.pipeline import Compiled


def test_project_ir_knows_every_name_read_as_initial(packages: dict[str, Compiled]) -> None:
    # Abstraction gathers the episode-start values of exactly these names.
    assert packages["agilo"].ir.initial_names == {"x", "y", "theta"}
    assert packages["spin_skill"].ir.initial_names == {"heading", "px", "py"}
    assert packages["kitchen_sink"].ir.initial_names == {"x", "y", "yaw", "t"}
