"""Checks of the `Robot` and `World` documents: the simulator's quantities and the field.

Every quantity is of its dimension (:data:`~rpllearn.spec.project.ROBOT_FIELDS`,
:data:`~rpllearn.spec.project.BALL_FIELDS`) and not negative; the control cycle, the wheel
base and the top wheel speed are positive, as are the ball's size and friction; the field's
ranges are not empty.
"""

from __future__ import annotations

from rpllearn.spec import models as m
from rpllearn.spec.context import CheckContext
from rpllearn.spec.project import BALL_FIELDS, ROBOT_FIELDS, Checked, PathT

__all__ = ["check_robot", "check_world"]

_POSITIVE = ("control_cycle", "wheel_base", "max_wheel_speed")


def check_robot(ctx: CheckContext, doc: Checked[m.Robot]) -> None:
    """Each quantity of the robot in its dimension, not negative (some positive)."""
    for fieldname, dim in ROBOT_FIELDS.items():
        q = ctx.quantity(doc, getattr(doc.model, fieldname), (fieldname,), dim)
        if q is not None and q.value < 0:
            ctx.err(doc, "E045", f"{fieldname} must not be negative", (fieldname,))
        elif q is not None and q.value == 0 and fieldname in _POSITIVE:
            ctx.err(doc, "E045", f"{fieldname} must be positive", (fieldname,))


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
