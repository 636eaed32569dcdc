"""Figures of an evaluation, in the style of the paper (figs. 6, 7 and 8).

Each figure explains itself: a legend for every kind of mark it draws, axis labels with the
units the spec declares, a title naming the control task and how many test tasks it shows,
and panels of one figure that share their axes, so that routines compare at a glance. Error
bars are 95% intervals that stay inside the range of what they bound: Wilson intervals for
success rates, Student-t intervals clipped at the metric's least value for means.

matplotlib is imported inside each function, with the non-interactive Agg backend, so that
importing :mod:`rpllearn.evaluate` stays cheap and no window is ever opened. Each
``*_figure`` function builds a figure, to inspect or to write with :func:`save_figure`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rpllearn.compiler.ir import ProjectIR, VariableIR
from rpllearn.evaluate.episodes import Episodes
from rpllearn.evaluate.metric_plots import metric_floor, metrics_figure
from rpllearn.evaluate.run import TaskResult
from rpllearn.figure import figure_legend, pyplot, save_figure, share_limits

__all__ = [
    "Goal",
    "Variable",
    "courses_figure",
    "distribution_figure",
    "evaluation_figures",
    "metric_floor",
    "metrics_figure",
    "save_figure",
    "trajectories_figure",
]

_START, _END, _GOAL = "tab:green", "tab:purple", "black"
_BALL, _COURSE, _PATH = "tab:orange", "0.2", "0.45"
_ARROW = r"$\rightarrow$"  # a legend marker for the arrows a quiver draws

#: A goal as a trajectory plot draws it: position and heading (SI), each None if unset.
Goal = tuple[float | None, float | None, float | None]


@dataclass(frozen=True)
class Variable:
    """A traced variable as a figure shows it: traces hold SI values, a figure shows them
    in the unit the spec declares. `wraps` marks an angle wrapped to one turn, whose course
    is broken where it wraps instead of drawn as a jump across the panel; `held` a command,
    which holds over its cycle, drawn as steps."""

    name: str
    unit: str = ""
    si_factor: float = 1.0
    wraps: bool = False
    held: bool = False

    @property
    def label(self) -> str:
        """The axis label: the name with its unit (``1`` for a plain number)."""
        return f"{self.name} [{self.unit or '1'}]"

    def shown(self, si: ArrayLike) -> NDArray[np.float64]:
        """SI values in the declared unit."""
        out: NDArray[np.float64] = np.asarray(si, np.float64) / self.si_factor
        return out


# -- fig. 7: trajectories -------------------------------------------------------------------


@dataclass(frozen=True)
class _Courses:
    """What a trajectory panel draws and how: the variables (SI traces) and the scales."""

    xy: tuple[Variable, Variable]
    heading: Variable | None
    velocity: tuple[Variable, Variable] | None
    ball: tuple[Variable, Variable] | None
    norm: Any  # the colour scale of the rotational velocity, or None
    cmap: Any
    velocity_scale: float
    every: int


def trajectories_figure(
    results: Mapping[str, Episodes],
    *,
    xy: tuple[Variable, Variable],
    heading: Variable | None = None,
    velocity: tuple[Variable, Variable] | None = None,
    goals: Sequence[Goal] = (),
    ball: tuple[Variable, Variable] | None = None,
    title: str = "",
    n_show: int = 6,
    velocity_scale: float = 0.35,
    every: int = 2,
) -> Any:
    """Fig. 7: one panel per routine with the first ``n_show`` tasks' courses, all panels
    on one x/y range.

    ``xy`` are the position variables, ``heading`` the orientation and ``velocity`` the
    (translational, rotational) velocities. A path the routine followed (a Bezier curve)
    is drawn as small triangles; with a heading and velocities, the robot's course as short
    ticks across its heading every ``every`` cycles, as long as the speed times
    ``velocity_scale`` seconds, coloured by the rotational velocity (one scale for all
    panels), over a thin line of the course. ``ball`` adds the ball's course, dashed. Start
    poses are green, end poses purple; ``goals`` (SI, one per task) are black arrows (a
    pose), crosses (a position) or arrows at the start (a heading alone).
    """
    plt = pyplot()
    names = list(results)
    if not names:
        raise ValueError("no results to plot")
    how = _courses(results, xy, heading, velocity, ball, n_show, velocity_scale, every)
    fig, axes = plt.subplots(
        1,
        len(names),
        figsize=(4.6 * len(names) + 1.4, 6.2),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    for ax, name in zip(axes[0], names, strict=True):
        res = results[name]
        _trajectory_panel(ax, name, res, goals, min(n_show, res.n_recorded), how)
    ratio = share_limits(list(axes[0]), equal=xy[0].unit == xy[1].unit)
    # Panels as tall as their equal-aspect ranges, plus room for the titles and the key.
    fig.set_size_inches(4.6 * len(names) + 1.4, 4.2 * min(max(ratio, 0.4), 2.0) + 2.0)
    axes[0][0].set_ylabel(_axis_label(xy[1], ball[1] if ball else None))
    if how.norm is not None and velocity is not None:
        sm = plt.cm.ScalarMappable(norm=how.norm, cmap=how.cmap)
        label = f"rotational velocity {velocity[1].label}"
        fig.colorbar(sm, ax=axes[0].tolist(), label=label, shrink=0.85)
    curves = any(r.curves is not None for r in results.values())
    figure_legend(fig, _trajectory_key(how, curves, goals), ncols=min(4, len(names) + 1))
    if title:
        fig.suptitle(title)
    return fig


def _courses(
    results: Mapping[str, Episodes],
    xy: tuple[Variable, Variable],
    heading: Variable | None,
    velocity: tuple[Variable, Variable] | None,
    ball: tuple[Variable, Variable] | None,
    n_show: int,
    velocity_scale: float,
    every: int,
) -> _Courses:
    """The drawing settings, with one colour scale of the rotational velocity (symmetric
    about 0, in its declared unit) for every panel, so that colours compare."""
    from matplotlib.colors import Normalize

    norm = cmap = None
    if heading is not None and velocity is not None:
        omegas = [
            velocity[1].shown(r.trace[velocity[1].name][:, :n_show]) for r in results.values()
        ]
        finite = [np.abs(o[np.isfinite(o)]) for o in omegas]
        w_max = max((float(f.max()) for f in finite if f.size), default=0.0)
        norm = Normalize(-(w_max or 1.0), w_max or 1.0)
        cmap = pyplot().get_cmap("coolwarm")
    else:
        velocity = None
    return _Courses(xy, heading, velocity, ball, norm, cmap, velocity_scale, every)


def _trajectory_panel(
    ax: Any, name: str, res: Episodes, goals: Sequence[Goal], k: int, how: _Courses
) -> None:
    """One routine's panel: paths, courses, start poses and goals of its first k tasks."""
    from matplotlib.collections import LineCollection

    (xv, yv), starts, ends = how.xy, _poses(res, how, k, False), _poses(res, how, k, True)
    if res.curves is not None:
        pts = res.curves[:k]
        step = max(1, pts.shape[1] // 25)
        px, py = xv.shown(pts[:, ::step, 0]), yv.shown(pts[:, ::step, 1])
        ax.plot(px.ravel(), py.ravel(), "^", ms=3.0, color=_PATH, ls="none")
    x, y = res.trace[xv.name][:, :k], res.trace[yv.name][:, :k]
    if how.norm is not None:
        segs, omega = _velocity_ticks(res, x, y, k, how)
        lines = LineCollection(segs, cmap=how.cmap, norm=how.norm, linewidths=1.2)
        lines.set_array(omega)
        ax.add_collection(lines)
    ax.plot(xv.shown(x), yv.shown(y), lw=0.5, color=_COURSE)
    if how.ball is not None:
        bx, by = (res.trace[v.name][:, :k] for v in how.ball)
        ax.plot(how.ball[0].shown(bx), how.ball[1].shown(by), lw=0.9, ls="--", color=_BALL)
        ax.plot(how.ball[0].shown(bx[0]), how.ball[1].shown(by[0]), "o", ms=4.0, color=_BALL)
    _draw_poses(ax, how, starts, _START, scale=22.0, width=0.005)
    ax.plot(xv.shown(starts[0]), yv.shown(starts[1]), "o", ms=3.5, color=_START, mfc="none")
    _draw_goals(ax, how, goals[:k], starts)
    _draw_poses(ax, how, ends, _END, scale=22.0, width=0.0035)
    ax.plot(xv.shown(ends[0]), yv.shown(ends[1]), "s", ms=3.0, color=_END, mfc="none")
    ok = int(res.succeeded[:k].sum())
    ax.set_title(f"{name}: {ok} of the {k} shown succeeded", fontsize="medium")
    ax.set_xlabel(_axis_label(xv, how.ball[0] if how.ball else None))
    ax.grid(True, lw=0.3)


def _axis_label(robot: Variable, ball: Variable | None) -> str:
    """A position axis's label; with the ball, which shares the robot's frame, both names."""
    if ball is None or ball.unit != robot.unit:
        return robot.label
    return f"{robot.name}, {ball.name} [{robot.unit or '1'}]"


def _poses(res: Episodes, how: _Courses, k: int, end: bool) -> tuple[NDArray[np.float64], ...]:
    """The first k tasks' start (or end) positions and headings, SI; NaN where unknown."""
    state = res.final if end else res.initial

    def value(var: Variable | None) -> NDArray[np.float64]:
        if var is None or var.name not in state:
            return np.full(k, np.nan)
        return np.asarray(state[var.name][:k], np.float64)

    return value(how.xy[0]), value(how.xy[1]), value(how.heading)


def _draw_poses(
    ax: Any, how: _Courses, poses: Sequence[NDArray[np.float64]], color: str, **arrow: float
) -> None:
    """Arrows at the positions along the headings (SI), where both are known."""
    x, y, th = (np.asarray(p, np.float64) for p in poses)
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(th)
    if ok.any():
        xs, ys = how.xy[0].shown(x[ok]), how.xy[1].shown(y[ok])
        ax.quiver(xs, ys, np.cos(th[ok]), np.sin(th[ok]), color=color, **arrow)


def _draw_goals(
    ax: Any, how: _Courses, goals: Sequence[Goal], starts: Sequence[NDArray[np.float64]]
) -> None:
    """Goal poses as arrows, goal positions as crosses; a goal heading without a position
    as an arrow at the task's start, where the robot turns to it."""
    if not goals:
        return
    gx, gy, gth = (
        np.array([math.nan if v is None else v for v in c]) for c in zip(*goals, strict=True)
    )
    at = ~np.isfinite(gx) & ~np.isfinite(gy)
    gx[at], gy[at] = starts[0][: len(goals)][at], starts[1][: len(goals)][at]
    _draw_poses(ax, how, (gx, gy, gth), _GOAL, scale=18.0, width=0.006)
    cross = np.isfinite(gx) & np.isfinite(gy) & ~np.isfinite(gth)
    xs, ys = how.xy[0].shown(gx[cross]), how.xy[1].shown(gy[cross])
    ax.plot(xs, ys, "x", ms=7.0, mew=1.5, color=_GOAL, ls="none")


def _velocity_ticks(
    res: Episodes,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    k: int,
    how: _Courses,
) -> tuple[list[NDArray[np.float64]], NDArray[np.float64]]:
    """Every `every`-th cycle's short line across the heading, as long as the speed times
    `velocity_scale` (computed in SI, shown in the declared units), and the rotational
    velocity (declared unit) that colours it."""
    assert how.heading is not None and how.velocity is not None
    sl = slice(None, None, how.every)
    names = (how.heading.name, how.velocity[0].name, how.velocity[1].name)
    th, v, w = (res.trace[n][sl, :k] for n in names)
    xs, ys = x[sl], y[sl]
    ok = np.isfinite(xs) & np.isfinite(ys) & np.isfinite(th) & np.isfinite(v)
    ok &= np.isfinite(w)
    half = 0.5 * how.velocity_scale * np.abs(v[ok])
    nx, ny = -np.sin(th[ok]), np.cos(th[ok])  # unit normal to the heading
    ends = [(xs[ok] + s * half * nx, ys[ok] + s * half * ny) for s in (-1.0, 1.0)]
    segs = np.stack(
        [np.stack([how.xy[0].shown(ex), how.xy[1].shown(ey)], axis=-1) for ex, ey in ends],
        axis=1,
    )  # (m, 2, 2)
    return list(segs), how.velocity[1].shown(w[ok])


def _trajectory_key(how: _Courses, curves: bool, goals: Sequence[Goal]) -> list[Any]:
    """A legend entry for every kind of mark the panels draw, and only for those."""
    from matplotlib.lines import Line2D

    def mark(label: str, color: str, **style: Any) -> Any:
        drawn: dict[str, Any] = {"ls": "none", **style}
        return Line2D([], [], color=color, label=label, **drawn)

    keys = []
    if curves:
        keys.append(mark("path the routine followed", _PATH, marker="^", ms=4.0))
    if how.norm is not None:
        tick = f"course every {how.every} cycles: a tick across the heading,\n"
        tick += f"speed x {how.velocity_scale:g} s long, coloured by the rotational velocity"
        keys.append(mark(tick, how.cmap(0.9), marker="|", ms=10.0, mew=1.5))
    keys.append(mark("course (position)", _COURSE, ls="-", lw=0.8))
    if how.ball is not None:
        keys.append(mark("ball course", _BALL, ls="--", lw=0.9))
        keys.append(mark("ball start", _BALL, marker="o", ms=4.0))
    if how.heading is not None:
        keys.append(mark("start pose", _START, marker=_ARROW, ms=12.0))
        keys.append(mark("end pose", _END, marker=_ARROW, ms=12.0))
    else:
        keys.append(mark("start position", _START, marker="o", ms=4.0, mfc="none"))
        keys.append(mark("end position", _END, marker="s", ms=4.0, mfc="none"))
    kinds = {(gx is not None or gy is not None, th is not None) for gx, gy, th in goals}
    for kind, label, marker in (
        ((True, True), "goal pose", _ARROW),
        ((True, False), "goal position", "x"),
        ((False, True), "goal heading (drawn at the start)", _ARROW),
    ):
        if kind in kinds:
            keys.append(mark(label, _GOAL, marker=marker, ms=12.0 if marker == _ARROW else 7.0))
    return keys


# -- courses over time ----------------------------------------------------------------------


def courses_figure(
    results: Mapping[str, Episodes],
    *,
    variables: Sequence[Variable],
    goals: Mapping[str, NDArray[np.float64]],
    title: str = "",
    n_show: int = 6,
) -> Any:
    """The courses of the first ``n_show`` tasks over time: one row per variable (in its
    declared unit, one y range per row), one column per routine (one time axis for all); a
    task has the same colour in every panel, and a goal bound to a variable is drawn dashed
    (``goals`` maps variable names to per-task goal values, SI)."""
    plt = pyplot()
    names = list(results)
    if not names or not variables:
        raise ValueError("nothing to plot")
    fig, axes = plt.subplots(
        len(variables),
        len(names),
        figsize=(4.6 * len(names), 2.6 * len(variables) + 0.9),
        squeeze=False,
        layout="constrained",
        sharex=True,
        sharey="row",
    )
    for col, name in enumerate(names):
        res = results[name]
        k = min(n_show, res.n_recorded)
        for row, var in enumerate(variables):
            _course_panel(axes[row][col], res, var, goals.get(var.name), k)
        axes[0][col].set_title(name)
        axes[-1][col].set_xlabel("t [s]")
    for row, var in enumerate(variables):
        axes[row][0].set_ylabel(var.label)
    shown = max(min(n_show, r.n_recorded) for r in results.values())
    with_goal = any(v.name in goals for v in variables)
    figure_legend(fig, _courses_key(shown, with_goal), ncols=8, title="colour: the same test task")
    if title:
        fig.suptitle(title)
    return fig


def _course_panel(
    ax: Any, res: Episodes, var: Variable, goal: NDArray[np.float64] | None, k: int
) -> None:
    """One variable of one routine over time, for each of the first k tasks."""
    colors = pyplot().get_cmap("tab10")
    trace = res.trace[var.name][:, :k]
    t: NDArray[np.float64] = np.arange(trace.shape[0], dtype=np.float64) * res.dt
    style: dict[str, Any] = {"drawstyle": "steps-post"} if var.held else {}
    for lane in range(k):
        tl, yl = _break_wraps(t, trace[:, lane]) if var.wraps else (t, trace[:, lane])
        ax.plot(tl, var.shown(yl), lw=0.9, color=colors(lane % 10), **style)
        # A wrapped angle's course may break at every cycle (a robot turning more than half
        # a turn a cycle): a value between two breaks is no line, so it is marked.
        alone = _isolated(yl)
        if alone.any():
            ax.plot(tl[alone], var.shown(yl[alone]), ls="none", marker=".", ms=3,
                    color=colors(lane % 10))  # fmt: skip
        if goal is not None:
            ax.axhline(float(var.shown(goal[lane])), lw=0.7, ls="--", color=colors(lane % 10))
    ax.grid(True, lw=0.3)


def _break_wraps(
    t: NDArray[np.float64], angle: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A NaN where a wrapped angle (SI) jumps by more than half a turn in one cycle, so that
    the line breaks there rather than crossing the panel."""
    jumps = np.flatnonzero(np.abs(np.diff(angle)) > math.pi) + 1
    return np.insert(t, jumps, np.nan), np.insert(angle, jumps, np.nan)


def _isolated(values: NDArray[np.float64]) -> NDArray[np.bool_]:
    """The finite values whose neighbours (before and after) are not: no line reaches them."""
    finite = np.isfinite(values)
    before = np.concatenate([[False], finite[:-1]])
    after = np.concatenate([finite[1:], [False]])
    out: NDArray[np.bool_] = finite & ~before & ~after
    return out


def _courses_key(k: int, with_goal: bool) -> list[Any]:
    """The tasks' colours, and what the solid and dashed lines are."""
    from matplotlib.lines import Line2D

    colors = pyplot().get_cmap("tab10")
    keys = [Line2D([], [], color=colors(i % 10), lw=2.0, label=f"task {i + 1}") for i in range(k)]
    keys.append(Line2D([], [], color="0.3", lw=0.9, label="course"))
    if with_goal:
        keys.append(Line2D([], [], color="0.3", lw=0.7, ls="--", label="the task's goal"))
    return keys


# -- fig. 6: distributions ------------------------------------------------------------------


def distribution_figure(
    x: ArrayLike,
    y: ArrayLike,
    xlabel: str,
    ylabel: str,
    title: str,
    label: str = "one experience",
) -> Any:
    """Fig. 6: a scatter plot, e.g. of abstract experiences (``d`` against ``phi``), with
    a legend saying what a dot is and how many there are."""
    plt = pyplot()
    xs = np.asarray(x, dtype=np.float64).ravel()
    ys = np.asarray(y, dtype=np.float64).ravel()
    if xs.shape != ys.shape:
        raise ValueError(f"x and y differ in size: {xs.size} != {ys.size}")
    fig, ax = plt.subplots(figsize=(5.5, 4.8), layout="constrained")
    ax.scatter(xs, ys, s=6.0, alpha=0.7, linewidths=0, label=f"{label} (n = {xs.size})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize="small", markerscale=2.0)
    return fig


# -- the figures of an evaluation report ----------------------------------------------------


def evaluation_figures(ir: ProjectIR, result: TaskResult) -> Iterator[tuple[str, Any]]:
    """An evaluation's figures by file stem, each built when the caller asks for it (so
    that it can be written and closed before the next): ``metrics`` always,
    ``trajectories`` where the robot's position is recorded, ``courses`` where goals or
    commands are."""
    task = ir.task(result.task)
    declared = task.evaluation.metrics if task.evaluation is not None else ()
    floors = {
        m.name: metric_floor(m.expr.tree, *([m.on_failure.tree] if m.on_failure else []))
        for m in declared
    }
    yield (
        "metrics",
        metrics_figure(
            {n: s.values for n, s in result.scores.items()},
            result.metrics,
            success={n: (int(ep.succeeded.sum()), ep.n) for n, ep in result.episodes.items()},
            floors=floors,
            title=f"{result.task}: every routine on the same {result.n_tasks} test tasks "
            f"(seed {result.seed})",
        ),
    )
    recorded = {v.name: _variable(v) for v in ir.variables if v.name in set(ir.raw_columns)}
    goals = {g.binds: result.tasks.goal[g.name] for g in task.goal}
    what = f"{result.task}: the first {min(6, result.n_tasks)} of {result.n_tasks} test tasks"
    role = {v.role: recorded[v.name] for v in ir.variables if v.role and v.name in recorded}
    if "x" in role and "y" in role:
        yield "trajectories", _report_trajectories(result, role, goals, f"{what}, from above")
    names = [v.name for v in ir.variables if v.name in goals and v.name in recorded]
    names += [v.name for v in ir.variables if v.controllable and v.name in recorded]
    if names:
        variables = [recorded[n] for n in names]
        yield (
            "courses",
            courses_figure(
                result.episodes, variables=variables, goals=goals, title=f"{what} over time"
            ),
        )


def _variable(v: VariableIR) -> Variable:
    """A state variable as the figures show it: its declared unit, and whether it wraps."""
    wraps = v.quantity in {"orientation", "bearing"}
    return Variable(v.name, v.unit, v.si_factor, wraps=wraps, held=v.controllable)


def _report_trajectories(
    result: TaskResult,
    role: Mapping[str, Variable],
    goals: Mapping[str, NDArray[np.float64]],
    title: str,
) -> Any:
    """Fig. 7 of an evaluation, with the ball's course where it has one, and the goals
    bound to the robot's position (or else the ball's) and heading."""
    ball = (role["ball_x"], role["ball_y"]) if "ball_x" in role and "ball_y" in role else None
    at = (role["x"], role["y"])
    if ball is not None and not {at[0].name, at[1].name} & set(goals):
        at = ball
    theta = role.get("theta")
    gx, gy = goals.get(at[0].name), goals.get(at[1].name)
    gth = goals.get(theta.name) if theta is not None else None

    def nth(values: NDArray[np.float64] | None, i: int) -> float | None:
        return None if values is None else float(values[i])

    listed: list[Goal] = [(nth(gx, i), nth(gy, i), nth(gth, i)) for i in range(result.n_tasks)]
    vel = (role["v"], role["omega"]) if "v" in role and "omega" in role else None
    return trajectories_figure(
        result.episodes,
        xy=(role["x"], role["y"]),
        heading=theta,
        velocity=vel,
        goals=listed if gx is not None or gy is not None or gth is not None else [],
        ball=ball,
        title=title,
    )
