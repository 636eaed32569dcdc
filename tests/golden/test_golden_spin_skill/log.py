# generated (sha256:e27d3006e8ac4537f8c7f25b8edf0118079ce9bb33a31e777de9c0724f4aaf16). Do not edit.
# Plan package by rpllearn 0.1.0 from the specs of that digest:
# tests/data/spin_skill/model.yaml, tests/data/spin_skill/spin.yaml.
"""Raw experience logs of this project, in the paper's format and as JSON Lines.

Paper format, values in declared units::

    (start-raw-exp :EXP-CLASS spin_experience :EXP-ID 5)
    (Percept :T 0.1 :PX 0.0 :PY 0.0 :HEADING 0.0 :SPEED 0.0 :TURN-RATE 0.0)
    (Command :CMD-SPEED 0.0 :CMD-TURN 0.0)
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
    ("px", "PX"),
    ("py", "PY"),
    ("heading", "HEADING"),
    ("speed", "SPEED"),
    ("turn_rate", "TURN-RATE"),
)
COMMAND_KEYS: tuple[tuple[str, str], ...] = (
    ("cmd_speed", "CMD-SPEED"),
    ("cmd_turn", "CMD-TURN"),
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
