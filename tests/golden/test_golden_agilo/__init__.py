# generated (sha256:1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# specs/agilo/distributions.yaml, specs/agilo/experience.yaml,
# specs/agilo/features.yaml, specs/agilo/learning.yaml, specs/agilo/robot.yaml,
# specs/agilo/state.yaml, specs/agilo/tasks.yaml.
"""Generated plan package of spec project `agilo`.

Modules: `state` (vectors and units), `features`, `distributions`, `tasks`, `log`, and
one module per experience class (`experience_nav_experience`).
"""

from __future__ import annotations

__all__ = ["EXPERIENCE_CLASSES", "PROJECT", "RPLLEARN_VERSION", "SPEC_SHA256"]

PROJECT = "agilo"
SPEC_SHA256 = "1d3494b8f11964d415b4d96237b88399e6567161b7bdcfd72a81c72779024059"
RPLLEARN_VERSION = "0.1.0"
EXPERIENCE_CLASSES: tuple[str, ...] = ("nav_experience",)
