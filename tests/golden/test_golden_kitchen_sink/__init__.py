# generated (sha256:149d3d018d050edc9579b1166bb9333b828b5978321a734f1188d99734b8398e). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""Generated plan package of spec project `kitchen_sink`.

Modules: `state` (vectors and units), `features`, `distributions`, `tasks`, `log`, and
one module per experience class (`experience_sink_experience`).
"""

from __future__ import annotations

__all__ = ["EXPERIENCE_CLASSES", "PROJECT", "RPLLEARN_VERSION", "SPEC_SHA256"]

PROJECT = "kitchen_sink"
SPEC_SHA256 = "149d3d018d050edc9579b1166bb9333b828b5978321a734f1188d99734b8398e"
RPLLEARN_VERSION = "0.1.0"
EXPERIENCE_CLASSES: tuple[str, ...] = ("sink_experience",)
