# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""Generated plan package of spec project `spin_skill`.

Modules: `state` (vectors and units), `features`, `distributions`, `tasks`, `log`, and
one module per experience class (`experience_spin_experience`).
"""

from __future__ import annotations

__all__ = ["EXPERIENCE_CLASSES", "PROJECT", "RPLLEARN_VERSION", "SPEC_SHA256"]

PROJECT = "spin_skill"
SPEC_SHA256 = "e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16"
RPLLEARN_VERSION = "0.1.0"
EXPERIENCE_CLASSES: tuple[str, ...] = ("spin_experience",)
