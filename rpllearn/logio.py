"""Raw experience logs, in the paper's format and as JSON Lines: reading and writing.

The paper's format is a stream of s-expressions, values in declared units::

    (start-raw-exp :EXP-CLASS nav-experience :EXP-ID 5)
    (Percept :T 1 :X -4.3 :Y -2.4 ...)
    (Command :TRANSLATION 0.75 :ROTATION 17.0)
    ...
    (Percept :T 8 :X -3.83 :Y -2.48 ...)
    (end-raw-exp :SUCCEEDED)

Any layout reads: several forms on a line, one form over several lines, `;` comments to the
end of a line. Every Percept is followed by its Command, except the last Percept of an
experience, right before its `end-raw-exp`, as the paper prints it: that step has no command
(an empty `command`; the cycle ended the experience before a command was given). Form names
and keys read in any case, as a Lisp reader reads them. A start marker may carry the
experience's parameters in their declared units, `:PARAMS (:X-S -5.0 :THETA-END 170.0)`, read
back as lower-case names (`x_s`); in JSON Lines `"params": {"x_s": -5.0}` in the start record.

Forms outside start/end markers are a passive stream (a RawExperience with no class). Which
variables a log holds, and under which keys, is a project's (:class:`LogKeys`); a generated
plan package's `log` module binds them. No dependency beyond :mod:`rpllearn.sexpr` (the
s-expression reader): the spec checker reads logs (distributions from logs) and generated
packages import this module.

Numbers are written rounded to 12 significant digits, in the shortest form that reads back
as that rounding (:func:`log_number`): a time accumulated by repeated addition is written
`0.3`, not `0.30000000000000004`. A value read back from a written log differs from the one
written by at most 5e-12 of its magnitude; an hour of 10 Hz time stamps summed cycle by
cycle still reads as the multiples of the cycle.
"""

from __future__ import annotations

import bisect
import json
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rpllearn.sexpr import (
    NUMBER,
    Form,
    Item,
    SexprError,
    forms,
    plist,
    position,
    show,
)

__all__ = [
    "SIGNIFICANT_DIGITS",
    "LogFormatError",
    "LogKeys",
    "RawExperience",
    "RawStep",
    "lisp_key",
    "log_number",
    "log_numbers",
    "parse_jsonl",
    "parse_log",
    "parse_paper",
    "write_jsonl",
    "write_paper",
]

SIGNIFICANT_DIGITS = 12  # of every number written (see the module docstring)


def lisp_key(name: str) -> str:
    """A variable's key in the paper's format: `c_trans` -> `C-TRANS`."""
    return name.upper().replace("_", "-")


def _param_name(key: str) -> str:
    """A parameter's name from its key in the paper's format: `X-S` -> `x_s`."""
    return key.lower().replace("-", "_")


def log_number(value: float) -> float:
    """The value a written log holds for `value`: rounded to 12 significant digits, which
    drops the round-off of sums (`0.1 + 0.2`) and keeps every digit a sensor gives."""
    return float(f"{float(value):.{SIGNIFICANT_DIGITS}g}")


def log_numbers(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """`log_number` of every value of an array, formatting each distinct value once (a
    grid's parameters repeat a few hundred values over thousands of episodes)."""
    distinct, inverse = np.unique(values, return_inverse=True)
    rounded = np.array([log_number(v) for v in distinct.tolist()], np.float64)
    out: NDArray[np.float64] = rounded[inverse.reshape(values.shape)]
    return out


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
    """A log that does not parse; names the line (and, where it helps, the column)."""

    def __init__(self, line: int, message: str) -> None:
        super().__init__(f"line {line}: {message}")
        self.line = line


@dataclass
class RawStep:
    """One interpretation cycle: time, percept and the command given (declared units).

    An empty `command` is a step whose cycle ended the experience before a command was
    given (the paper's last Percept). `line` is where the step was read (0: not read).
    """

    t: float
    percept: dict[str, float]
    command: dict[str, float]
    line: int = field(default=0, compare=False)


@dataclass
class RawExperience:
    """A raw experience, or (passively recorded) a stream of steps with no markers.

    `params` are the experience's parameters (declared units) its start marker records.
    """

    exp_class: str | None = None
    exp_id: int | None = None
    status: str | None = None
    steps: list[RawStep] = field(default_factory=list)
    params: dict[str, float] = field(default_factory=dict)

    @property
    def marked(self) -> bool:
        """Written between start and end markers (else a passive stream)."""
        return not (self.exp_class is None and self.exp_id is None and self.status is None) or bool(
            self.params
        )


def _commandless(step: RawStep, keys: LogKeys) -> bool:
    return not step.command and bool(keys.command)


def _check_commands(exp: RawExperience, keys: LogKeys) -> None:
    """Only a marked experience's last step may lack its command: elsewhere the log could
    not be read back."""
    for k, step in enumerate(exp.steps):
        if _commandless(step, keys) and (k != len(exp.steps) - 1 or not exp.marked):
            raise ValueError(
                f"step {k} of {len(exp.steps)} (t = {step.t!r}) has no command: only the "
                "last step of an experience between start and end markers may have none"
            )


# --- writing the paper's format ------------------------------------------------------------

_PLAIN_SYMBOL = re.compile(r'[^\s()";:|#\'`,][^\s()";]*')


def _num(value: float) -> str:
    return repr(log_number(value))


def _symbol(text: str) -> str:
    """A name as a bare symbol where it reads back as one, else as a string."""
    if _PLAIN_SYMBOL.fullmatch(text) and not NUMBER.fullmatch(text):
        return text
    return json.dumps(text)


def _plist(values: dict[str, float]) -> str:
    return " ".join(f":{lisp_key(k)} {_num(v)}" for k, v in values.items())


def write_paper(exp: RawExperience, keys: LogKeys) -> str:
    """One raw experience in the paper's log format, one form a line.

    A passive stream (no class, id, status or parameters) is written as bare Percept and
    Command forms. Numbers are rounded as :func:`log_number` does.
    """
    _check_commands(exp, keys)
    lines = []
    if exp.marked:
        marks = "".join(
            [
                f" :EXP-CLASS {_symbol(exp.exp_class)}" if exp.exp_class is not None else "",
                f" :EXP-ID {exp.exp_id}" if exp.exp_id is not None else "",
                f" :PARAMS ({_plist(exp.params)})" if exp.params else "",
            ]
        )
        lines.append(f"(start-raw-exp{marks})")
    for step in exp.steps:
        percept = "".join(f" :{k} {_num(step.percept[n])}" for n, k in keys.percept)
        lines.append(f"(Percept :T {_num(step.t)}{percept})")
        if not _commandless(step, keys):
            command = "".join(f" :{k} {_num(step.command[n])}" for n, k in keys.command)
            lines.append(f"(Command{command})")
    if exp.marked:
        lines.append(f"(end-raw-exp{f' :{exp.status.upper()}' if exp.status else ''})")
    return "\n".join(lines) + "\n"


# --- reading the paper's format: s-expressions ---------------------------------------------

_INTEGER = re.compile(r"[+-]?[0-9]+")
_FORMS = ("start-raw-exp", "end-raw-exp", "percept", "command")


class _Locator:
    """Line and column (from 1) of a position in a text."""

    def __init__(self, text: str) -> None:
        self._newlines = [m.start() for m in re.finditer("\n", text)]

    def line(self, pos: int) -> int:
        return bisect.bisect_left(self._newlines, pos) + 1  # 1 + the newlines before `pos`

    def error(self, err: SexprError) -> LogFormatError:
        line = self.line(err.pos)
        column = err.pos - (self._newlines[line - 2] + 1 if line > 1 else 0) + 1
        where = f" (column {column})" if err.column else ""
        return LogFormatError(line, f"{err.message}{where}")


def _number(key: str, value: Item) -> float:
    if not isinstance(value, tuple) or value[0] != "number":
        raise SexprError(position(value), f":{key} is not a number: {show(value)}")
    return float(value[1])


def _floats(
    form: Form, keys: tuple[tuple[str, str], ...], extra: tuple[str, ...] = ()
) -> tuple[dict[str, float], dict[str, float]]:
    """A Percept's or a Command's values by variable, and the `extra` keys' values."""
    pairs = plist(form.items[1:])
    if len(pairs) != len(keys) + len(extra):
        known = {key for _, key in keys}
        for name, (pos, _) in pairs.items():
            if name not in known and name not in extra:
                raise SexprError(pos, f"unknown key :{name}")
    out: dict[str, float] = {}
    for name, key in keys:
        if key not in pairs:
            raise SexprError(form.start, f"missing :{key}", column=False)
        out[name] = _number(key, pairs[key][1])
    return out, {k: _number(k, pairs[k][1]) for k in extra if k in pairs}


def _start(form: Form) -> RawExperience:
    """A start marker: class, id and parameters, each optional."""
    pairs = plist(form.items[1:])
    for name, (pos, _) in pairs.items():
        if name not in ("EXP-CLASS", "EXP-ID", "PARAMS"):
            raise SexprError(pos, f"unknown key :{name}")
    exp = RawExperience()
    if "EXP-CLASS" in pairs:
        value = pairs["EXP-CLASS"][1]
        if not isinstance(value, tuple):
            raise SexprError(position(value), ":EXP-CLASS is not a name")
        exp.exp_class = value[1]
    if "EXP-ID" in pairs:
        value = pairs["EXP-ID"][1]
        if not isinstance(value, tuple) or not _INTEGER.fullmatch(value[1]):
            raise SexprError(position(value), f":EXP-ID is not an integer: {show(value)}")
        exp.exp_id = int(value[1])
    if "PARAMS" in pairs:
        value = pairs["PARAMS"][1]
        if not isinstance(value, Form):
            raise SexprError(position(value), ":PARAMS is not a list (:NAME value ...)")
        exp.params = {_param_name(k): _number(k, v) for k, (_, v) in plist(value.items).items()}
    return exp


def _status(form: Form, text: str) -> str | None:
    rest = form.items[1:]
    if not rest:
        return None
    first = rest[0]
    if len(rest) > 1 or not isinstance(first, tuple) or first[0] != "key":
        source = " ".join(text[form.start : form.end].split())
        raise SexprError(
            form.start, f"expected '(end-raw-exp :STATUS)', got {source!r}", column=False
        )
    return first[1].lower()


def _head(form: Form) -> str:
    head = form.items[0] if form.items else None
    if not isinstance(head, tuple) or head[0] != "symbol":
        shown = show(head) if head is not None else "nothing"
        raise SexprError(form.start, f"a log form starts with its name, got {shown}")
    if head[1].lower() not in _FORMS:
        raise SexprError(form.start, f"unknown form '{head[1]}'", column=False)
    return head[1].lower()


class _PaperReader:
    """The experiences of a stream of forms: markers, Percepts and their Commands."""

    def __init__(self, text: str, keys: LogKeys) -> None:
        self.text = text
        self.keys = keys
        self.where = _Locator(text)
        self.out: list[RawExperience] = []
        self.current: RawExperience | None = None
        self.explicit = False  # `current` was opened by a start-raw-exp marker
        self.pending: RawStep | None = None  # a Percept waiting for its Command
        self.pending_pos = 0

    def no_pending(self) -> None:
        if self.pending is not None:
            raise SexprError(
                self.pending_pos,
                "a Percept without its Command (only the last Percept of an experience, "
                "right before its end-raw-exp, may have none)",
                column=False,
            )

    def form(self, form: Form) -> None:
        head = _head(form)
        if head == "percept":
            self.percept(form)
        elif head == "command":
            if self.pending is None or self.current is None:
                raise SexprError(form.start, "Command without a Percept before it", column=False)
            self.pending.command = _floats(form, self.keys.command)[0]
            self.current.steps.append(self.pending)
            self.pending = None
        elif head == "start-raw-exp":
            self.no_pending()
            if self.explicit:
                raise SexprError(
                    form.start,
                    "start-raw-exp inside an experience that has not ended",
                    column=False,
                )
            self.current, self.explicit = _start(form), True
            self.out.append(self.current)
        else:
            if not self.explicit or self.current is None:
                raise SexprError(form.start, "end-raw-exp without start-raw-exp", column=False)
            if self.pending is not None:  # the experience's last Percept: no command
                self.current.steps.append(self.pending)
                self.pending = None
            self.current.status = _status(form, self.text)
            self.current, self.explicit = None, False

    def percept(self, form: Form) -> None:
        self.no_pending()
        percept, extra = _floats(form, self.keys.percept, extra=("T",))
        if "T" not in extra:
            raise SexprError(form.start, "missing :T", column=False)
        if self.current is None:
            self.current = RawExperience()
            self.out.append(self.current)
        self.pending = RawStep(extra["T"], percept, {}, self.where.line(form.start))
        self.pending_pos = form.start


def parse_paper(text: str, keys: LogKeys) -> list[RawExperience]:
    """Parse the paper's format; steps outside start/end markers form a passive stream.

    An error names the line (and the column where it helps) of what does not parse.
    """
    reader = _PaperReader(text, keys)
    try:
        for form in forms(text):
            reader.form(form)
        reader.no_pending()
    except SexprError as err:
        raise reader.where.error(err) from None
    return reader.out


# --- JSON Lines --------------------------------------------------------------------------


def write_jsonl(exp: RawExperience, keys: LogKeys) -> str:
    """One raw experience as JSON Lines: a start record, one per step, an end record.

    A passive stream (no class, id, status or parameters) is written as step records only;
    a step without a command has no command keys. Numbers are rounded as :func:`log_number`.
    """
    _check_commands(exp, keys)
    lines = []
    if exp.marked:
        start: dict[str, object] = {
            "record": "start",
            "exp_class": exp.exp_class,
            "exp_id": exp.exp_id,
        }
        if exp.params:
            start["params"] = {k: log_number(v) for k, v in exp.params.items()}
        lines.append(json.dumps(start))
    for step in exp.steps:
        rec: dict[str, object] = {"record": "step", "t": log_number(step.t)}
        rec.update({n: log_number(step.percept[n]) for n, _ in keys.percept})
        if not _commandless(step, keys):
            rec.update({n: log_number(step.command[n]) for n, _ in keys.command})
        lines.append(json.dumps(rec))
    if exp.marked:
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


def _jsonl_start(rec: dict[str, object], line: int) -> RawExperience:
    exp_id = rec.get("exp_id")
    exp_class = rec.get("exp_class")
    if exp_id is not None and (not isinstance(exp_id, int) or isinstance(exp_id, bool)):
        raise LogFormatError(line, "'exp_id' must be an integer")
    if exp_class is not None and not isinstance(exp_class, str):
        raise LogFormatError(line, "'exp_class' must be a string")
    params = rec.get("params", {})
    if not isinstance(params, dict):
        raise LogFormatError(line, "'params' must be an object of numbers by name")
    return RawExperience(
        exp_class, exp_id, params={str(k): _value(params, k, line) for k in params}
    )


def _jsonl_step(rec: dict[str, object], line: int, keys: LogKeys, step_keys: set[str]) -> RawStep:
    unknown = sorted(set(rec) - step_keys)
    if unknown:
        raise LogFormatError(line, f"unknown key '{unknown[0]}'")
    commandless = not any(n in rec for n, _ in keys.command)
    return RawStep(
        _value(rec, "t", line),
        {n: _value(rec, n, line) for n, _ in keys.percept},
        {} if commandless else {n: _value(rec, n, line) for n, _ in keys.command},
        line,
    )


def _no_commandless_last(current: RawExperience | None, keys: LogKeys) -> None:
    """A step without command keys must be its experience's last, before the end record."""
    last = current.steps[-1] if current is not None and current.steps else None
    if last is not None and _commandless(last, keys):
        names = ", ".join(f"'{n}'" for n, _ in keys.command)
        raise LogFormatError(
            last.line,
            f"a step without its command ({names}): only an experience's last step, right "
            "before its end record, may have none",
        )


def parse_jsonl(text: str, keys: LogKeys) -> list[RawExperience]:
    """Parse JSON Lines; step records outside start/end records form a passive stream."""
    out: list[RawExperience] = []
    current: RawExperience | None = None
    explicit = False  # `current` was opened by a start record
    step_keys = {"record", "t"} | {n for n, _ in keys.percept} | {n for n, _ in keys.command}
    for i, rec in _records(text):
        kind = rec.get("record", "step")
        if kind != "end":
            _no_commandless_last(current, keys)
        if kind == "start":
            if explicit:
                raise LogFormatError(i, "start record inside an experience that has not ended")
            current, explicit = _jsonl_start(rec, i), True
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
            if current is None:
                current = RawExperience()
                out.append(current)
            current.steps.append(_jsonl_step(rec, i, keys, step_keys))
        else:
            raise LogFormatError(i, f"unknown record {kind!r}")
    _no_commandless_last(current, keys)
    return out


def parse_log(text: str, keys: LogKeys, *, paper: bool) -> list[RawExperience]:
    """Parse a log in the paper's format (`paper`) or as JSON Lines."""
    return parse_paper(text, keys) if paper else parse_jsonl(text, keys)
