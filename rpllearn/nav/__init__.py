"""The control task ``navigate_with_orientation``: Bezier curves, approach routines, runs.

:mod:`~rpllearn.nav.bezier` lays the heuristic Bezier curve and picks intermediate targets,
:mod:`~rpllearn.nav.pursuit` is the programmed pure-pursuit routine for
``navigate_without_orientation``, :mod:`~rpllearn.nav.drive` runs the closed loop over many
lanes of the simulator, :mod:`~rpllearn.nav.stats` summarizes accuracy and speed (paper
fig. 8) and :mod:`~rpllearn.nav.plots` draws figures 6 to 8 (matplotlib is imported only
when a plot is made).
"""

from __future__ import annotations

from rpllearn.nav.bezier import (
    BezierNavigator,
    BezierPath,
    bezier_paths,
    point,
    sample,
    tangent,
)
from rpllearn.nav.drive import (
    Approach,
    Conditions,
    NavResult,
    NavTasks,
    goal_conditions,
    random_tasks,
    run_navigation,
)
from rpllearn.nav.plots import plot_accuracy_time, plot_distribution, plot_trajectories
from rpllearn.nav.pursuit import pure_pursuit, pure_pursuit_approach
from rpllearn.nav.stats import summarize, time_deviation, wilson_interval

__all__ = [
    "Approach",
    "BezierNavigator",
    "BezierPath",
    "Conditions",
    "NavResult",
    "NavTasks",
    "bezier_paths",
    "goal_conditions",
    "plot_accuracy_time",
    "plot_distribution",
    "plot_trajectories",
    "point",
    "pure_pursuit",
    "pure_pursuit_approach",
    "random_tasks",
    "run_navigation",
    "sample",
    "summarize",
    "tangent",
    "time_deviation",
    "wilson_interval",
]
