"""Routines of control tasks: the programmed ones rpllearn ships, and how a task's routines
become runnable variants.

:mod:`~rpllearn.control.base` is the interface (a routine over many lanes, state by role);
:mod:`~rpllearn.control.routines` holds pure pursuit, the turn on the spot, expression
routines, sequences and the adapter around learned routines, and registers the programmed
ones by name (:data:`~rpllearn.control.routines.PROGRAMMED`, one per entry of
:data:`rpllearn.catalog.PROGRAMMED_ROUTINES`); :mod:`~rpllearn.control.bezier` is the
paper's Bezier navigation; :mod:`~rpllearn.control.variants` expands a task's routines into
the variants an evaluation compares.
"""

from __future__ import annotations

from rpllearn.control.base import Commands, Roles, Routine
from rpllearn.control.routines import PROGRAMMED
from rpllearn.control.variants import Variant, variants

__all__ = ["PROGRAMMED", "Commands", "Roles", "Routine", "Variant", "variants"]
