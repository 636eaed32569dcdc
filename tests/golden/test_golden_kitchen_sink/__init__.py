# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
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
SPEC_SHA256 = "c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3"
RPLLEARN_VERSION = "0.1.0"
EXPERIENCE_CLASSES: tuple[str, ...] = ("sink_experience",)
