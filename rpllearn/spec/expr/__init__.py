"""The expression language of specs: parse, dimension-check and lower to numpy source.

Conditions and features are short strings such as ``t - t_start > 10 s`` or
``hypot(x - initial(x), y - initial(y))``. The syntax is a small subset of Python expressions
plus *quantity literals* (``5 s``, ``2 deg``, ``0.6 m/s``), parsed with :mod:`ast` against an
allow-list and turned into this package's own frozen dataclasses (:data:`Expr`). Every node keeps
its character offset and length in the original source, so each :class:`ExprError` can be shown
with a caret under the offending token.

Untrusted text is bounded before Python's parser sees it (length, bracket depth, characters),
and the tree is bounded after (node count, depth). Nothing here ever ``eval``\\s or ``exec``\\s:
:func:`emit_numpy` produces source text for the code generator and :func:`evaluate` is a
tree-walking interpreter used to cross-check it.

Dimension checking follows pint, so an angle is compatible with a plain number (the radian is
dimensionless) but never with a length or a time.

The callable functions are listed in :data:`FUNCTIONS`: elementwise math (``abs``, ``sqrt``,
``hypot``, trigonometry, ``min``, ``max``, ``clip``...), angle wrapping (``angle_diff``,
``wrap_angle``), ``initial(name)``, and ``min_travel_time(distance, v0, v_max, a_max)``, the least
time to cover a distance from speed ``v0`` under a top speed and an acceleration limit, without
stopping at the end. It is a lower bound usable in conditions such as
``min_travel_time(hypot(x_goal - x, y_goal - y), v_trans, 0.6 m/s, 0.5 m/s**2) > t_max - t``,
works for any dimension of ``distance`` (metres with m/s and m/s**2, or degrees with deg/s and
deg/s**2 for turning) and gives a time in seconds; see
:func:`rpllearn.planlib.min_travel_time` for the formula.

Error codes: E101 too long, E102 too many nodes or too deeply nested, E103 syntax error,
E104 construct not allowed, E105 unknown function, E106 wrong number of arguments,
E107 unknown name, E108 incompatible units, E109 unknown unit in a quantity literal,
E110 condition used as a quantity or quantity used as a condition, E111 number out of range
or exponent not allowed.

The package's modules, in the order an expression goes through them: :mod:`.limits` (the
bounds on hostile input), :mod:`.scan` (checks on the raw text, quantity literals),
:mod:`.parse` (text to :mod:`.tree`), :mod:`.dimensions` (type and unit checking, with the
unit rules of :mod:`.rules`), :mod:`.walk` (the names an expression reads), :mod:`.emit`
(numpy source) and :mod:`.interpret`; :mod:`.functions` is the function table, computed by
:mod:`.kernels`.
"""

from __future__ import annotations

from rpllearn.spec.expr import tree
from rpllearn.spec.expr.dimensions import check_condition, check_expr, check_quantity
from rpllearn.spec.expr.emit import emit_numpy
from rpllearn.spec.expr.functions import EPISODE_FUNCTIONS, FUNCTIONS, FunctionDef
from rpllearn.spec.expr.interpret import evaluate
from rpllearn.spec.expr.limits import MAX_DEPTH, MAX_EXPONENT, MAX_EXPR_LENGTH, MAX_NODES
from rpllearn.spec.expr.parse import parse_expr
from rpllearn.spec.expr.tree import *  # noqa: F403 - re-exports tree.__all__
from rpllearn.spec.expr.walk import final_names_used, initial_names_used, name_uses, names_used

__all__ = [
    "EPISODE_FUNCTIONS",
    "FUNCTIONS",
    "MAX_DEPTH",
    "MAX_EXPONENT",
    "MAX_EXPR_LENGTH",
    "MAX_NODES",
    "FunctionDef",
    "check_condition",
    "check_expr",
    "check_quantity",
    "emit_numpy",
    "evaluate",
    "final_names_used",
    "initial_names_used",
    "name_uses",
    "names_used",
    "parse_expr",
    *tree.__all__,
]
