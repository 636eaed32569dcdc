"""Checks of the `Robot` and `World` documents: the simulator's quantities and the field.

Every quantity is of its dimension (:data:`~rpllearn.spec.project.ROBOT_FIELDS`,
:data:`~rpllearn.spec.project.BALL_FIELDS`) and not negative; the control cycle, the wheel
base and the top wheel speed are positive, as are the ball's size and friction; the
command latency is a whole number of control cycles (the simulator delays a command by
whole cycles); the field's ranges are not empty.
"""

from __future__ import annotations

from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext
from rpllearn.spec.project import BALL_FIELDS, ROBOT_FIELDS, Checked, PathT

__all__ = ["check_robot", "check_world"]

_POSITIVE = ("control_cycle", "wheel_base", "max_wheel_speed")


def check_robot(ctx: CheckContext, doc: Checked[m.Robot]) -> None:
    """Each quantity of the robot in its dimension, not negative (some positive); the
    latency a whole number of cycles."""
    si: dict[str, float] = {}
    for fieldname, dim in ROBOT_FIELDS.items():
        q = ctx.quantity(doc, getattr(doc.model, fieldname), (fieldname,), dim)
        if q is not None and q.value < 0:
            ctx.err(doc, "E045", f"{fieldname} must not be negative", (fieldname,))
        elif q is not None and q.value == 0 and fieldname in _POSITIVE:
            ctx.err(doc, "E045", f"{fieldname} must be positive", (fieldname,))
        elif q is not None:
            si[fieldname] = q.si
    cycle, latency = si.get("control_cycle"), si.get("command_latency")
    if cycle is not None and latency is not None:
        cycles = latency / cycle
        if abs(cycles - round(cycles)) > 1e-9 * max(1.0, cycles):
            _latency_error(ctx, doc, cycles, round(cycles))


def _latency_error(ctx: CheckContext, doc: Checked[m.Robot], cycles: float, near: int) -> None:
    r = doc.model
    written = "command_latency" in r.model_fields_set
    what = f"command_latency {r.command_latency}" + ("" if written else " (the default)")
    below, above = (near - 1, near) if near > cycles else (near, near + 1)
    ctx.err(
        doc,
        "E046",
        f"{what} is {cycles:.3g} control cycles of {r.control_cycle}: the simulator delays a "
        f"command by whole cycles; write {below} or {above} cycles"
        f" (e.g. {_cycles(r.control_cycle, max(below, 0))} or "
        f"{_cycles(r.control_cycle, above)})",
        ("command_latency",) if written else (),
    )


def _cycles(cycle: str, k: int) -> str:
    """`k` control cycles in the cycle's own unit: `0.3 s` for 3 of `0.1 s`."""
    number, _, unit = cycle.strip().partition(" ")
    return f"{float(number) * k:.6g} {unit}".strip()


def check_world(ctx: CheckContext, doc: Checked[m.World]) -> None:
    """The field's ranges are lengths, low below high; the ball's quantities fit."""
    for fieldname in ("x_range", "y_range"):
        lo, hi = [
            ctx.quantity(doc, v, (fieldname, j), "length")
            for j, v in enumerate(getattr(doc.model, fieldname))
        ]
        if lo is not None and hi is not None and not lo.si < hi.si:
            ctx.err(doc, "E056", f"{fieldname} is empty or inverted", (fieldname,))
    ball = doc.model.ball
    for fieldname, dim in BALL_FIELDS.items() if ball is not None else ():
        path: PathT = ("ball", fieldname)
        q = ctx.quantity(doc, getattr(ball, fieldname), path, dim)
        if q is not None and not q.value > 0 and fieldname != "perception_noise":
            ctx.err(doc, "E045", f"the ball's {fieldname} must be positive", path)
        elif q is not None and q.value < 0:
            ctx.err(doc, "E045", f"the ball's {fieldname} must not be negative", path)
