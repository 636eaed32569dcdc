"""Raw experience logs, in the paper's format and as JSON Lines: reading and writing.

The paper's format, values in declared units::

    (start-raw-exp :EXP-CLASS nav-experience :EXP-ID 5)
    (Percept :T 1 :X -4.3 :Y -2.4 ...)
    (Command :TRANSLATION 0.75 :ROTATION 17.0)
    (end-raw-exp :SUCCEEDED)

Lines outside start/end markers are a passive stream (a RawExperience with no class). Which
variables a log holds, and under which keys, is a project's (:class:`LogKeys`); a generated
plan package's `log` module binds them. No rpllearn dependency: the spec checker reads logs
(distributions from logs) and generated packages import this module.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

__all__ = [
    "LogFormatError",
    "LogKeys",
    "RawExperience",
    "RawStep",
    "lisp_key",
    "parse_jsonl",
    "parse_log",
    "parse_paper",
    "write_jsonl",
    "write_paper",
]


def lisp_key(name: str) -> str:
    """A variable's key in the paper's format: `c_trans` -> `C-TRANS`."""
    return name.upper().replace("_", "-")


@dataclass(frozen=True)
class LogKeys:
    """The variables of a log's percepts and commands, each with its key in the paper's
    format (in vector order)."""

    percept: tuple[tuple[str, str], ...]
    command: tuple[tuple[str, str], ...]

    @classmethod
    def of(cls, percept: Sequence[str], command: Sequence[str]) -> LogKeys:
        """The keys of a percept and a control signal vector."""
        return cls(
            tuple((n, lisp_key(n)) for n in percept), tuple((n, lisp_key(n)) for n in command)
        )


class LogFormatError(ValueError):
    """A log line that does not parse; names the line."""

    def __init__(self, line: int, message: str) -> None:
        super().__init__(f"line {line}: {message}")
        self.line = line


@dataclass
class RawStep:
    """One interpretation cycle: time, percept and the command in force (declared units)."""

    t: float
    percept: dict[str, float]
    command: dict[str, float]


@dataclass
class RawExperience:
    """A raw experience, or (passively recorded) a stream of steps with no markers."""

    exp_class: str | None = None
    exp_id: int | None = None
    status: str | None = None
    steps: list[RawStep] = field(default_factory=list)


def _num(value: float) -> str:
    return repr(float(value))


def write_paper(exp: RawExperience, keys: LogKeys) -> str:
    """One raw experience in the paper's log format.

    A passive stream (no class, id or status) is written as bare Percept/Command lines.
    """
    passive = exp.exp_class is None and exp.exp_id is None and exp.status is None
    lines = []
    if not passive:
        marks = "".join(
            f" :{key} {value}"
            for key, value in (("EXP-CLASS", exp.exp_class), ("EXP-ID", exp.exp_id))
            if value is not None
        )
        lines.append(f"(start-raw-exp{marks})")
    for step in exp.steps:
        percept = "".join(f" :{k} {_num(step.percept[n])}" for n, k in keys.percept)
        command = "".join(f" :{k} {_num(step.command[n])}" for n, k in keys.command)
        lines.append(f"(Percept :T {_num(step.t)}{percept})")
        lines.append(f"(Command{command})")
    if not passive:
        lines.append(f"(end-raw-exp{f' :{exp.status.upper()}' if exp.status else ''})")
    return "\n".join(lines) + "\n"


_PAIR = re.compile(r":(\S+)\s+([^\s:][^\s]*)")
_FLAG = re.compile(r":(\S+)")


def _pairs(body: str, line: int) -> dict[str, str]:
    """`:KEY value` pairs of a form's body; anything else is an error."""
    pairs: dict[str, str] = {}
    rest = body.strip()
    while rest:
        match = _PAIR.match(rest)
        if match is None:
            raise LogFormatError(line, f"expected ':KEY value', got {rest!r}")
        key, value = match.groups()
        if key in pairs:
            raise LogFormatError(line, f":{key} given twice")
        pairs[key] = value
        rest = rest[match.end() :].lstrip()
    return pairs


def _floats(
    pairs: dict[str, str], keys: tuple[tuple[str, str], ...], line: int, extra: tuple[str, ...] = ()
) -> dict[str, float]:
    known = {key for _, key in keys} | set(extra)
    unknown = sorted(set(pairs) - known)
    if unknown:
        raise LogFormatError(line, f"unknown key :{unknown[0]}")
    out: dict[str, float] = {}
    for name, key in keys:
        if key not in pairs:
            raise LogFormatError(line, f"missing :{key}")
        out[name] = _float(pairs[key], key, line)
    return out


def _float(text: str, key: str, line: int) -> float:
    try:
        return float(text)
    except ValueError:
        raise LogFormatError(line, f":{key} is not a number: {text!r}") from None


def _start(body: str, line: int) -> RawExperience:
    pairs = _pairs(body, line)
    unknown = sorted(set(pairs) - {"EXP-CLASS", "EXP-ID"})
    if unknown:
        raise LogFormatError(line, f"unknown key :{unknown[0]}")
    exp_id = pairs.get("EXP-ID")
    try:
        number = int(exp_id) if exp_id is not None else None
    except ValueError:
        raise LogFormatError(line, f":EXP-ID is not an integer: {exp_id!r}") from None
    return RawExperience(pairs.get("EXP-CLASS"), number)


def _status(body: str, line: int) -> str | None:
    words = body.split()
    if not words:
        return None
    match = _FLAG.fullmatch(words[0])
    if len(words) > 1 or match is None:
        raise LogFormatError(line, f"expected '(end-raw-exp :STATUS)', got {body.strip()!r}")
    return match.group(1).lower()


def parse_paper(text: str, keys: LogKeys) -> list[RawExperience]:
    """Parse the paper's format; steps outside start/end markers form a passive stream."""
    out: list[RawExperience] = []
    current: RawExperience | None = None
    explicit = False  # `current` was opened by a start-raw-exp marker
    pending: RawStep | None = None
    pending_line = 0
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if not (line.startswith("(") and line.endswith(")")) or len(line) < 3:
            raise LogFormatError(i, f"not a log form: {raw!r}")
        head, _, body = line[1:-1].strip().partition(" ")
        if head not in ("start-raw-exp", "end-raw-exp", "Percept", "Command"):
            raise LogFormatError(i, f"unknown form '{head}'")
        if head != "Command" and pending is not None:
            raise LogFormatError(pending_line, "a Percept without its Command")
        if head == "start-raw-exp":
            if explicit:
                raise LogFormatError(i, "start-raw-exp inside an experience that has not ended")
            current = _start(body, i)
            explicit = True
            out.append(current)
        elif head == "end-raw-exp":
            if not explicit or current is None:
                raise LogFormatError(i, "end-raw-exp without start-raw-exp")
            current.status = _status(body, i)
            current, explicit = None, False
        elif head == "Percept":
            pairs = _pairs(body, i)
            if "T" not in pairs:
                raise LogFormatError(i, "missing :T")
            if current is None:
                current = RawExperience()
                out.append(current)
            percept = _floats(pairs, keys.percept, i, extra=("T",))
            pending = RawStep(_float(pairs["T"], "T", i), percept, {})
            pending_line = i
        else:
            if pending is None or current is None:
                raise LogFormatError(i, "Command without a Percept before it")
            pending.command = _floats(_pairs(body, i), keys.command, i)
            current.steps.append(pending)
            pending = None
    if pending is not None:
        raise LogFormatError(pending_line, "a Percept without its Command")
    return out


def write_jsonl(exp: RawExperience, keys: LogKeys) -> str:
    """One raw experience as JSON Lines: a start record, one per step, an end record.

    A passive stream (no class, id or status) is written as step records only.
    """
    passive = exp.exp_class is None and exp.exp_id is None and exp.status is None
    lines = []
    if not passive:
        start = {"record": "start", "exp_class": exp.exp_class, "exp_id": exp.exp_id}
        lines.append(json.dumps(start))
    for step in exp.steps:
        rec: dict[str, object] = {"record": "step", "t": step.t}
        rec.update({n: step.percept[n] for n, _ in keys.percept})
        rec.update({n: step.command[n] for n, _ in keys.command})
        lines.append(json.dumps(rec))
    if not passive:
        lines.append(json.dumps({"record": "end", "status": exp.status}))
    return "\n".join(lines) + "\n"


def _records(text: str) -> Iterator[tuple[int, dict[str, object]]]:
    for i, line in enumerate(text.splitlines(), start=1):
        if line.strip():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as exc:
                raise LogFormatError(i, f"invalid JSON: {exc.msg}") from None
            if not isinstance(rec, dict):
                raise LogFormatError(i, "a record must be a JSON object")
            yield i, rec


def _value(rec: dict[str, object], name: str, line: int) -> float:
    value = rec.get(name)
    if not isinstance(value, int | float) or isinstance(value, bool):
        raise LogFormatError(line, f"'{name}' must be a number")
    return float(value)


def parse_jsonl(text: str, keys: LogKeys) -> list[RawExperience]:
    """Parse JSON Lines; step records outside start/end records form a passive stream."""
    out: list[RawExperience] = []
    current: RawExperience | None = None
    explicit = False  # `current` was opened by a start record
    step_keys = {"record", "t"} | {n for n, _ in keys.percept} | {n for n, _ in keys.command}
    for i, rec in _records(text):
        kind = rec.get("record", "step")
        if kind == "start":
            if explicit:
                raise LogFormatError(i, "start record inside an experience that has not ended")
            exp_id = rec.get("exp_id")
            exp_class = rec.get("exp_class")
            if exp_id is not None and (not isinstance(exp_id, int) or isinstance(exp_id, bool)):
                raise LogFormatError(i, "'exp_id' must be an integer")
            if exp_class is not None and not isinstance(exp_class, str):
                raise LogFormatError(i, "'exp_class' must be a string")
            current = RawExperience(exp_class, exp_id)
            explicit = True
            out.append(current)
        elif kind == "end":
            if not explicit or current is None:
                raise LogFormatError(i, "end record without start record")
            status = rec.get("status")
            if status is not None and not isinstance(status, str):
                raise LogFormatError(i, "'status' must be a string")
            current.status = status
            current, explicit = None, False
        elif kind == "step":
            unknown = sorted(set(rec) - step_keys)
            if unknown:
                raise LogFormatError(i, f"unknown key '{unknown[0]}'")
            if current is None:
                current = RawExperience()
                out.append(current)
            current.steps.append(
                RawStep(
                    _value(rec, "t", i),
                    {n: _value(rec, n, i) for n, _ in keys.percept},
                    {n: _value(rec, n, i) for n, _ in keys.command},
                )
            )
        else:
            raise LogFormatError(i, f"unknown record {kind!r}")
    return out


def parse_log(text: str, keys: LogKeys, *, paper: bool) -> list[RawExperience]:
    """Parse a log in the paper's format (`paper`) or as JSON Lines."""
    return parse_paper(text, keys) if paper else parse_jsonl(text, keys)
