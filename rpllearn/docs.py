"""Reference pages generated from the code's own tables, so that they cannot go stale.

`rpllearn docs` writes `docs/reference.md` (every document kind and its keys, with their
types, units and descriptions, from the models of :mod:`rpllearn.spec.models`),
`docs/expressions.md` (the expression language's function table, from
:data:`rpllearn.spec.expr.FUNCTIONS`), `docs/diagnostics.md` (every diagnostic code with a
failing example and its fix, from :mod:`rpllearn.explain`) and `docs/simulator.md` (what the
simulator simulates, the robot limits and the programmed routines, from
:mod:`rpllearn.catalog`); `rpllearn docs --check` fails when the committed pages differ.
"""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, StrictBool, StrictFloat, StrictInt
from pydantic.fields import FieldInfo

from rpllearn import catalog
from rpllearn.explain import CORPUS, EXPLANATIONS, GENERATED_EXAMPLES
from rpllearn.fileio import write_atomic
from rpllearn.spec import models as m
from rpllearn.spec.expr import FUNCTIONS
from rpllearn.spec.units import dimension_name, parse_unit

__all__ = ["pages", "write_docs"]

#: The spec language's string forms, by the alias the models declare them with.
_FORMS: dict[int, str] = {
    id(m.Ident): "name",
    id(m.Expr): "expression",
    id(m.Unit): "unit",
    id(m.QuantityText): "quantity",
    id(StrictInt): "integer",
    id(StrictFloat): "number",
    id(StrictBool): "boolean",
}
#: The dimension of a quantity without a default (those with one show its dimension).
_DIMENSIONS: dict[tuple[type[BaseModel], str], str] = {
    (m.Evaluation, "time_limit"): "time",
}


def _type(hint: Any, seen: list[type[BaseModel]]) -> str:
    """A field's type in the spec's words; nested models are appended to `seen`."""
    if id(hint) in _FORMS:
        return _FORMS[id(hint)]
    origin = get_origin(hint)
    args = get_args(hint)
    if origin is typing.Annotated:
        return _type(args[0], seen)
    if origin in (Union, types.UnionType):
        kept = [a for a in args if a is not type(None)]
        return " or ".join(_type(a, seen) for a in kept)
    if origin is Literal:
        return "one of " + ", ".join(f"`{a}`" for a in args)
    if origin is list:
        return f"list of {_type(args[0], seen)}"
    if origin is dict:
        return f"mapping of {_type(args[0], seen)} to {_type(args[1], seen)}"
    if origin is tuple:
        return "[" + ", ".join(_type(a, seen) for a in args) + "]"
    if isinstance(hint, type) and issubclass(hint, BaseModel):
        if hint not in seen:
            seen.append(hint)
        return f"[{hint.__name__}](#{hint.__name__.lower()})"
    if hint is str:
        return "text"
    raise TypeError(f"no spec name for the type {hint!r}")  # a new form: name it above


def _default(info: FieldInfo) -> str:
    extra = info.json_schema_extra
    if info.is_required() or (isinstance(extra, dict) and extra.get("x-required")):
        return "required"
    value = info.get_default()
    if value is None:
        return ""
    if isinstance(value, BaseModel):
        return "(its defaults)"
    if isinstance(value, (list, dict)) and not value:
        return "none"
    if isinstance(value, tuple):
        return "`[" + ", ".join(str(v) for v in value) + "]`"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    return f"`{value}`"


def _dimension(model: type[BaseModel], name: str, info: FieldInfo) -> str:
    """The dimension a quantity field is written in, from its default or the table."""
    if (model, name) in _DIMENSIONS:
        return _DIMENSIONS[(model, name)]
    value = info.get_default()
    first = value[0] if isinstance(value, tuple) and value else value
    if not isinstance(first, str) or " " not in first:
        return ""
    return dimension_name(parse_unit(first.split(" ", 1)[1]))


def _model_section(model: type[BaseModel], seen: list[type[BaseModel]]) -> str:
    hints = typing.get_type_hints(model, include_extras=True)
    rows = ""
    first = [f for f in ("kind", "name") if f in model.model_fields]
    order = first + [f for f in model.model_fields if f not in first]
    for name in order:
        info = model.model_fields[name]
        key = info.alias or name
        kind = _type(hints[name], seen)
        if key == "kind":
            kind = f"`{model.__name__}`"
        desc = " ".join((info.description or "").split())
        rows += (
            f"| `{key}` | {kind} | {_default(info)} | {_dimension(model, name, info)} | {desc} |\n"
        )
    doc = " ".join((model.__doc__ or "").split())
    return (
        f"### {model.__name__}\n\n{doc}\n\n"
        "| key | type | default | dimension | description |\n|---|---|---|---|---|\n"
        f"{rows}\n"
    )


def _reference() -> str:
    seen: list[type[BaseModel]] = []
    kinds = "".join(_model_section(model, seen) for model in m.DOCUMENT_KINDS.values())
    parts = ""
    i = 0
    while i < len(seen):  # sections of nested models may add more nested models
        parts += _model_section(seen[i], seen)
        i += 1
    index = ", ".join(f"[{k}](#{k.lower()})" for k in m.DOCUMENT_KINDS)
    return (
        "# The spec language\n\n"
        "A spec project is a directory of YAML files; each file holds one or more documents\n"
        "(separated by `---`), each a mapping with a `kind` and a `name`. These are the kinds\n"
        f"and their keys: {index}; the parts they are made of follow them.\n\n"
        "The types: a *name* is letters, digits and `_`, starting with a letter; an\n"
        "*expression* is written in the expression language of [expressions.md](expressions.md)\n"
        "and dimension-checked; a *unit* is a pint unit such as `m`, `deg/s` or `m/s**2`; a\n"
        "*quantity* is a number and a unit such as `0.1 s`, in any unit of the dimension given;\n"
        'a *number* is written without quotes (`"3"` is text, and refused); an *integer* is a\n'
        "number without a fraction; a *boolean* is `true` or `false`. A key with no default\n"
        "and not `required` may be left out. What the simulator provides (the `meaning` of a\n"
        "state variable, the programmed routines) is in [simulator.md](simulator.md); what\n"
        "every error code means and how to fix it, in [diagnostics.md](diagnostics.md).\n\n"
        "The *dimension* column gives the dimension of a quantity (any unit of it will do).\n\n"
        "## How the documents work together\n\n"
        "- An experience class's `detect` recognises episodes in the stream of states: one\n"
        "  starts when `start` holds and ends when `end` holds (a success) or a `failures`\n"
        "  condition does. Only *informative* episodes are abstracted and learned from: those\n"
        "  that succeeded and, if `informative` is given, for which it holds at their end.\n"
        "  The cycle where a failure holds is the episode's last recorded step. While an\n"
        "  episode records, `t` is its own clock: 0 at its start (so `t_start` is 0), counting\n"
        "  control cycles as a log writes them (`0.3`, not a sum's `0.30000000000000004`),\n"
        "  so a passive run over an exported log ends every episode where the active run\n"
        "  did; before the start, `t` is the time since the robot was reset (its cycles\n"
        "  counted the same way).\n"
        "- A feature describes a step relative to the start of its episode: `initial(x)` is\n"
        "  the value at the start, `x` the value at the step. When a learned routine runs, it\n"
        "  computes its input features with `initial(x)` the current state and `x` the goal:\n"
        "  every state variable an input feature reads other than through `initial()` must\n"
        "  be bound by a goal parameter of the control task (error E060 otherwise), and a\n"
        "  feature that reads `t` (the time of the step) or `t_start` (that of the start) is\n"
        "  not an input (it may be kept, with `keep`).\n"
        "- A distribution's values of every parameter are crossed, except those in a `joint`\n"
        "  group, which are zipped; each combination is one parameterization, one episode.\n"
        "- A control task's `percepts` and `controls` are its control process: what its\n"
        "  expression routines and `until` conditions read, and what the expression routines\n"
        "  command (by default every observable and every controllable state variable).\n\n"
        f"## Document kinds\n\n{kinds}## Parts of documents\n\n{parts}"
        "This page is generated by `rpllearn docs` from the models in `rpllearn/spec/models/`.\n"
    )


def _diagnostics() -> str:
    out = ""
    for e in EXPLANATIONS.values():
        out += f"## {e.code}: {e.title}\n\n"
        if e.case is None:
            what, errors = GENERATED_EXAMPLES[e.code]
            shown = "\n".join(errors)
            out += f"Example: {what}\n\n```text\n{shown}\n```\n\n"
        else:
            where = f"{CORPUS}/{e.case}/" + (e.file or "")
            out += f"A spec that fails with it (`{where}`):\n\n"
            if e.example:
                out += f"```yaml\n{e.example}```\n\n"
            out += f"```text\n{e.error}\n```\n\n"
        out += f"**Fix.** {e.fix}\n\n"
    return (
        "# Diagnostics\n\n"
        "Every error `rpllearn validate` reports has a code; a code never changes meaning.\n"
        "`rpllearn explain <code>` prints its section of this page. Each example is a spec of\n"
        "the invalid corpus in `tests/data/specs/invalid/`, and the error is what `rpllearn\n"
        "validate` reports for it (tests check both).\n\n"
        f"{out}"
        "This page is generated by `rpllearn docs` from `rpllearn/explain.py`.\n"
    )


def _expressions() -> str:
    rows = "".join(
        f"| `{f.signature}` | {f.doc} | {f.units} | `{f.example}` |\n" for f in FUNCTIONS.values()
    )
    return (
        "# The expression language\n\n"
        "Conditions, features, plan bindings, routine outputs and metrics are expressions:\n"
        "Python syntax on an allow-list (numbers, quantity literals such as `5 s`, `2 deg`,\n"
        "`0.6 m/s` or `3 1/s`, names, `+ - * / **`, comparisons, `and`, `or`, `not`,\n"
        "`a if c else b` and the functions below), dimension-checked with pint when the specs\n"
        "are validated and compiled to numpy; nothing is ever evaluated from text. An angle is\n"
        "compatible with a plain number (the radian is 1), never with a length or a time.\n\n"
        "Names are state variables (the current value), parameters, features, goal parameters\n"
        "and `t`, `t_start`. `initial(x)` is the value at the start of the episode; `final(x)`\n"
        "the value at its end, known only where the episode is over: in features, reflections\n"
        "and an evaluation's metrics (elsewhere it is error E112). `initial(t)` is `t_start`,\n"
        "and `final(t)` the time the episode ended: a feature `final(t) - t` is the time an\n"
        "experience had left at each step.\n\n"
        "| function | meaning | units (arguments; result) | example |\n"
        "|---|---|---|---|\n"
        f"{rows}\n"
        "This page is generated by `rpllearn docs` from the function table of\n"
        "`rpllearn/spec/expr/functions.py`.\n"
    )


def _simulator() -> str:
    quantities = "".join(
        f"| {q.quantity}({q.entity}) | {' or '.join(d or '(none)' for d in q.dims)} | {q.dimension}"
        f"{' (' + q.accel_dimension + ' as an acceleration)' if q.accel_dimension else ''} | "
        f"{'command' if q.command else 'percept'} | {'yes' if q.settable else 'no'} | {q.doc} |\n"
        for q in catalog.QUANTITIES
    )
    limits = "".join(
        f"| `{lim.name}` | {lim.dimension} | {lim.doc} |\n" for lim in catalog.ROBOT_LIMITS
    )
    routines = ""
    for r in catalog.PROGRAMMED_ROUTINES.values():
        goal = ", ".join(r.goal_roles)
        sub = ""
        if r.subtask_goal_roles:
            sets = ", ".join(r.subtask_goal_roles)
            sub = f"; it calls a routine of its `subtask`, setting its goal for {sets}"
        params = "".join(
            f"  - `{p.name}` ({p.dimension}, default {p.default:g} SI): {p.doc}\n"
            for p in r.parameters
        )
        routines += (
            f"- **`{r.name}`**: {r.doc}. Needs a goal for {goal}{sub}"
            f"{'; done by itself' if r.finishes else ''}.\n{params}"
        )
    return (
        "# What the simulator simulates\n\n"
        "A state variable's `meaning` (and `dim`) names one of these quantities; `rpllearn\n"
        "validate` refuses any other. Quantities of the ball need a `ball:` in the `World`\n"
        "document. A command the control signal vector leaves out is 0. Settable quantities\n"
        "may be set at the start of a test task (`evaluation.initial`) and, for the ball, by a\n"
        "collect plan's `go_to`.\n\n"
        "| meaning | dim | dimension | kind | settable | what it is |\n"
        "|---|---|---|---|---|---|\n"
        f"{quantities}\n"
        "The translational and rotational commands are velocity set-points under the robot's\n"
        "acceleration limits, or accelerations (`trans_command: acceleration`, `rot_command:\n"
        "acceleration` in the `Robot` document). The `Robot`'s `actuation_noise` perturbs each\n"
        "wheel's executed speed by a random factor (its relative standard deviation). Under\n"
        "velocity set-points the error does not add up, as every cycle steers back to the\n"
        "set-point; under accelerations every cycle adds to the perturbed velocity, so the\n"
        "velocity drifts (a zero acceleration does not hold a moving robot's speed: steer\n"
        "it back with feedback, or lower the noise).\n\n"
        "## Robot limits\n\n"
        "Names that evaluation expressions (metrics and their lower bounds, test-task draws)\n"
        "may read, from the `Robot` document:\n\n"
        "| name | dimension | from |\n|---|---|---|\n"
        f"{limits}\n"
        "## Programmed routines\n\n"
        "A `ControlTask` routine may be `programmed:` one of these (its `parameters` override\n"
        "the defaults); or written as `outputs:` expressions, a `sequence:` of routines with\n"
        "`until:` conditions, or `learned_from:` learning problems.\n\n"
        f"{routines}\n"
        "This page is generated by `rpllearn docs` from `rpllearn/catalog.py`.\n"
    )


def pages() -> dict[str, str]:
    """File name -> text of every generated page."""
    return {
        "diagnostics.md": _diagnostics(),
        "expressions.md": _expressions(),
        "reference.md": _reference(),
        "simulator.md": _simulator(),
    }


def write_docs(out: Path, *, check: bool = False) -> list[str]:
    """Write the pages into `out` (only report them with `check`); the names that were stale."""
    stale = []
    for name, text in pages().items():
        path = out / name
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            stale.append(name)
            if not check:
                out.mkdir(parents=True, exist_ok=True)
                write_atomic(path, text)
    return stale
