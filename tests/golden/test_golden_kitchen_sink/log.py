# generated (sha256:c599ccfb96325e6ce50f8d1fe429e99fd540ff7f85da90c7473637ff4d4877c3). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/compiler/data/kitchen_sink/rest.yaml,
# tests/compiler/data/kitchen_sink/state.yaml.
"""Raw experience logs of this project, in the paper's format and as JSON Lines.

Paper format, values in declared units::

    (start-raw-exp :EXP-CLASS sink_experience :EXP-ID 5)
    (Percept :T 0.1 :X 0.0 :Y 0.0 :YAW 0.0 :V 0.0 :W 0.0 :BALL-X 0.0)
    (Command :CV 0.0 :CW 0.0)
    (end-raw-exp :SUCCEEDED)

Lines outside start/end markers are a passive stream (a RawExperience with no class).
The reading and writing is `rpllearn.logio`'s; this module holds the keys.
"""

from __future__ import annotations

from rpllearn import logio
from rpllearn.logio import LogFormatError, RawExperience, RawStep

__all__ = [
    "COMMAND_KEYS",
    "KEYS",
    "PERCEPT_KEYS",
    "LogFormatError",
    "RawExperience",
    "RawStep",
    "parse_jsonl",
    "parse_paper",
    "write_jsonl",
    "write_paper",
]

# (variable, key in the paper's format)
PERCEPT_KEYS: tuple[tuple[str, str], ...] = (
    ("x", "X"),
    ("y", "Y"),
    ("yaw", "YAW"),
    ("v", "V"),
    ("w", "W"),
    ("ball_x", "BALL-X"),
)
COMMAND_KEYS: tuple[tuple[str, str], ...] = (
    ("cv", "CV"),
    ("cw", "CW"),
)
KEYS = logio.LogKeys(PERCEPT_KEYS, COMMAND_KEYS)


def write_paper(exp: RawExperience) -> str:
    """One raw experience in the paper's log format."""
    return logio.write_paper(exp, KEYS)


def parse_paper(text: str) -> list[RawExperience]:
    """Parse the paper's format; steps outside start/end markers: a passive stream."""
    return logio.parse_paper(text, KEYS)


def write_jsonl(exp: RawExperience) -> str:
    """One raw experience as JSON Lines: a start record, one per step, an end record."""
    return logio.write_jsonl(exp, KEYS)


def parse_jsonl(text: str) -> list[RawExperience]:
    """Parse JSON Lines; steps outside start/end records are a passive stream."""
    return logio.parse_jsonl(text, KEYS)
