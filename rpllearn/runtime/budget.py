"""Whether a collection's shard fits this machine's memory, before anything is simulated.

A collection holds one shard at a time in memory (its recorded steps while they are
simulated, abstracted and stored, and the next shard's while the first is written), so
what must fit is a shard, not the distribution: the distribution's size only bounds the
shard (`bench/bench_memory.py` measured the peak of a collection's first shards at
274-276 MiB for 1e4 to 1e6 parameterizations). The estimate is the shard's
parameterizations x the most steps an episode records (the experience class's time-out
over the control cycle, at most the collector's bound on an episode) x the bytes a
recorded step takes in memory, :data:`MEMORY_FACTOR` times its stored row width. It is
an upper bound: most episodes end before their time-out.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from rpllearn.compiler.ir import ExperienceClassIR, ProjectIR
from rpllearn.spec.expr import Binary, BoolOp, Compare, Expr, Name, Num
from rpllearn.spec.units import dimension_name, parse_unit, si_factor

__all__ = [
    "MEMORY_FACTOR",
    "ShardBudget",
    "physical_memory",
    "shard_budget",
    "shard_memory_error",
    "time_limit",
]

#: Bytes a recorded step takes in memory while its shard is collected, per byte of its
#: stored row: the recorder's columns, the batch's arrays, the Arrow tables being written
#: and the next shard's steps. Measured by `bench/bench_memory.py`: (236 - 99) MiB over
#: 0.40e6 recorded robot-steps of 76 stored bytes (the Parquet layout: 244 MiB), 4.7;
#: rounded up.
MEMORY_FACTOR = 5.0
_KEY_BYTES = 8 + 4  # a stored row's episode id and step
_TIME_BYTES = 8  # a raw row's time


def physical_memory() -> int | None:
    """This machine's physical memory in bytes, if the system tells."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return pages * size if pages > 0 and size > 0 else None


@dataclass(frozen=True)
class ShardBudget:
    """What a shard of a collection records at most, and why."""

    parameterizations: int
    steps: int  # the most an episode records
    why: str  # where `steps` comes from
    step_bytes: int  # stored bytes of a recorded step (its raw row)

    @property
    def in_memory(self) -> int:
        """The shard's estimated peak in memory, in bytes."""
        return int(self.parameterizations * self.steps * self.step_bytes * MEMORY_FACTOR)

    def largest_shard(self, memory: int) -> int:
        """The most parameterizations a shard of `memory` bytes holds (at least 1)."""
        return max(1, int(memory / (self.steps * self.step_bytes * MEMORY_FACTOR)))


def shard_budget(
    ir: ProjectIR, experience_class: str, parameterizations: int, max_episode_steps: int
) -> ShardBudget:
    """The upper bound of what a shard of `parameterizations` of the class records."""
    cls = ir.experience_class(experience_class)
    steps, why = _recorded_steps(cls, ir.robot.control_cycle, max_episode_steps)
    # A recorded step is its raw row: the abstract experiences are views, never held.
    raw = _KEY_BYTES + _TIME_BYTES + 8 * len(ir.raw_columns)
    return ShardBudget(parameterizations, steps, why, raw)


def shard_memory_error(
    ir: ProjectIR,
    experience_class: str,
    distribution: str,
    shard_size: int,
    max_episode_steps: int,
    memory: int | None,
) -> str | None:
    """Why a shard of the collection cannot fit in `memory` bytes (with the estimate and
    the shard size that fits), or None if it fits or the memory is unknown."""
    if memory is None:
        return None
    size = ir.distribution(distribution).size
    budget = shard_budget(ir, experience_class, min(size, shard_size), max_episode_steps)
    if budget.in_memory <= memory:
        return None
    need, have = _format_pair(budget.in_memory, memory)
    return (
        f"a shard of {budget.parameterizations} parameterizations of '{distribution}' may "
        f"record up to {budget.steps} steps an episode ({budget.why}) x {budget.step_bytes} "
        f"bytes a step x {MEMORY_FACTOR:g} in memory while it is collected: about {need}, "
        f"more than this machine's {have}. Collect with --shard-size "
        f"{budget.largest_shard(memory)} or fewer, or give experience class "
        f"'{experience_class}' a shorter time-out"
    )


def _recorded_steps(cls: ExperienceClassIR, cycle: float, max_steps: int) -> tuple[int, str]:
    """The most steps an episode of the class records, and why."""
    limits = [
        (limit, f.when.source)
        for f in cls.detect.failures
        if f.when.tree is not None and (limit := time_limit(f.when.tree)) is not None
    ]
    bound = f"the collector's bound of {max_steps} steps an episode"
    if not limits:
        return max_steps, f"{bound}: it has no time-out such as 't - t_start > 10 s'"
    limit, when = min(limits)
    steps = int(limit / cycle + 1e-9) + 1
    if steps > max_steps:
        return max_steps, f"{bound}, shorter than its time-out '{when}'"
    return steps, f"its time-out '{when}' at a {cycle:g} s control cycle"


def time_limit(expr: Expr) -> float | None:
    """The seconds after which `t - t_start > limit` (or `>=`, or `limit < t - t_start`)
    holds, in a condition or any branch of an `or`; None if it is not of that form."""
    if isinstance(expr, BoolOp) and expr.op == "or":
        found = [x for x in map(time_limit, expr.values) if x is not None]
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
    unit = parse_unit(right.unit)
    if dimension_name(unit) != "time":
        return None
    return max(0.0, right.value * si_factor(unit))


def _format_bytes(n: int, decimals: int = 1) -> str:
    """A size in bytes as people read it: 189.9 GB."""
    value = float(n)
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if value < 1000 or unit == "TB":
            return f"{value:.0f} {unit}" if unit == "bytes" else f"{value:.{decimals}f} {unit}"
        value /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def _format_pair(need: int, have: int) -> tuple[str, str]:
    """Two sizes, with as many decimals as it takes to tell the larger from the smaller."""
    for decimals in (1, 2, 3):
        pair = _format_bytes(need, decimals), _format_bytes(have, decimals)
        if pair[0] != pair[1]:
            return pair
    return f"{need} bytes", f"{have} bytes"
