"""What the compiler reads of the control-task checks' helpers, under its former name.

The checks of control tasks are :mod:`rpllearn.spec.check.task` and
:mod:`rpllearn.spec.check.evaluation`; the helpers they share with the compiler (a state
variable's simulated quantity, a `Robot`'s quantities in SI) live in
:mod:`rpllearn.spec.project`, which new code imports them from.
"""

from __future__ import annotations

from rpllearn.spec.project import BALL_FIELDS, ROBOT_FIELDS, robot_si, variable_role

__all__ = ["BALL_FIELDS", "ROBOT_FIELDS", "robot_si", "variable_role"]
