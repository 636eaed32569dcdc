"""Whether collecting a distribution fits this machine's memory, estimated from the specs.

Collecting a distribution stores every recorded step of every parameterization, so a
distribution whose episodes cannot fit in memory is refused when the specs are checked
(E059), not after hours of simulation. The estimate is parameterizations x recorded steps
(the time-out of the experience class over the control cycle, else the most an episode
records) x bytes a step (its raw row and its abstract rows), for the experience class of
the distribution's parameters that records the least.
"""

from __future__ import annotations

import os

from rpllearn.defaults import MAX_EPISODE_STEPS
from rpllearn.errors import ExprError
from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext
from rpllearn.spec.expr import Binary, BoolOp, Compare, Expr, Name, Num, parse_expr
from rpllearn.spec.project import Checked, PathT, parse_quantity
from rpllearn.spec.units import dimension_name, parse_unit, si_factor

__all__ = ["check_collection_memory", "physical_memory"]

_ROW_BYTES = 8 + 4 + 8  # a raw step row's episode id, step and time
_DEFAULT_CONTROL_CYCLE = 0.1  # s, as `Robot.control_cycle`


def physical_memory() -> int | None:
    """This machine's physical memory in bytes, if the system tells."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def check_collection_memory(
    ctx: CheckContext, doc: Checked[m.Distribution], size: int, path: PathT
) -> None:
    """Refuse a distribution of `size` parameterizations whose collection cannot fit in
    the memory of this machine (`ctx.memory`), with the estimate and why."""
    sv = ctx.p.one(m.StateVariables)
    classes = ctx.classes_of(doc.model.of)
    if ctx.memory is None or sv is None or not classes:
        return
    raw = _ROW_BYTES + 8 * (len(sv.model.percept_vector) + len(sv.model.control_vector))
    cycle = _control_cycle(ctx)
    best: tuple[int, int, int, str, str] | None = None
    for cls in classes:
        steps, why = _recorded_steps(cls.model, cycle)
        per_step = raw + sum(
            _ROW_BYTES - 8 + 8 * (len(ab.inputs) + len(ab.outputs) + len(ab.keep))
            for ab in cls.model.abstractions
        )
        need = size * steps * per_step
        if best is None or need < best[0]:
            best = (need, steps, per_step, cls.name, why)
    assert best is not None
    need, steps, per_step, cls_name, why = best
    if need > ctx.memory:
        ctx.err(
            doc,
            "E059",
            f"collecting '{doc.name}' with experience class '{cls_name}' would record up "
            f"to {size} parameterizations x {steps} steps ({why}) x {per_step} bytes a "
            f"step: about {_format_bytes(need)}, more than this machine's memory; use "
            "fewer parameterizations or a shorter time-out",
            path,
            key=True,
        )


def _control_cycle(ctx: CheckContext) -> float:
    """The robot's control cycle in seconds (the default if it is not a time)."""
    robot = ctx.p.one(m.Robot)
    if robot is None:
        return _DEFAULT_CONTROL_CYCLE
    try:
        q = parse_quantity(robot.model.control_cycle)
    except ExprError:
        return _DEFAULT_CONTROL_CYCLE
    if dimension_name(q.unit) != "time" or not q.si > 0:
        return _DEFAULT_CONTROL_CYCLE
    return q.si


def _recorded_steps(cls: m.ExperienceClass, cycle: float) -> tuple[int, str]:
    """The most steps an episode of the class records, and why."""
    limits = []
    for fail in cls.detect.failures:
        try:
            limit = _time_limit(parse_expr(fail.when))
        except ExprError:
            continue  # reported by the experience class's checks
        if limit is not None:
            limits.append((limit, fail.when))
    if limits:
        limit, when = min(limits)
        steps = min(MAX_EPISODE_STEPS, int(limit / cycle + 1e-9) + 1)
        return steps, f"its time-out '{when}' at a {cycle:g} s control cycle"
    return (
        MAX_EPISODE_STEPS,
        f"it has no time-out such as 't - t_start > 10 s': at most {MAX_EPISODE_STEPS} an episode",
    )


def _time_limit(expr: Expr) -> float | None:
    """The seconds after which `t - t_start > limit` (or `>=`, or `limit < t - t_start`)
    holds, in a condition or any branch of an `or`; None if it is not of that form."""
    if isinstance(expr, BoolOp) and expr.op == "or":
        found = [x for x in map(_time_limit, expr.values) if x is not None]
        return min(found) if found else None
    if not isinstance(expr, Compare) or len(expr.ops) != 1:
        return None
    (op,), (left, right) = expr.ops, expr.operands
    if op in ("<", "<="):
        left, right = right, left
    elif op not in (">", ">="):
        return None
    elapsed = (
        isinstance(left, Binary)
        and left.op == "-"
        and isinstance(left.left, Name)
        and left.left.id == "t"
        and isinstance(left.right, Name)
        and left.right.id == "t_start"
    )
    if not elapsed or not isinstance(right, Num) or right.unit is None:
        return None
    try:
        unit = parse_unit(right.unit)
    except ExprError:
        return None
    if dimension_name(unit) != "time":
        return None
    return max(0.0, right.value * si_factor(unit))


def _format_bytes(n: int) -> str:
    """A size in bytes as people read it: 189.9 GB."""
    value = float(n)
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB"):
        if value < 1000 or unit == "PB":
            return f"{value:.0f} {unit}" if unit == "bytes" else f"{value:.1f} {unit}"
        value /= 1000
    raise AssertionError("unreachable")  # pragma: no cover
