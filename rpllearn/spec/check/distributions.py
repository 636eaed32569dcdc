"""Checks of `DistributionParameters` and `Distribution` documents.

A parameter set declares each parameter constant or ranged, in a unit; a distribution gives
every ranged parameter of its set values inside the range (systematic, random with a seed,
or a list), groups parameters that vary jointly, and stays within the bounds of work: at
most :data:`MAX_VALUES` values a parameter and :data:`MAX_PARAMETERIZATIONS`
parameterizations. (Whether a collection's shard fits the memory of the machine that
collects it is checked when it is collected: `rpllearn.runtime.budget`.) A distribution
taken from a log is checked by :mod:`.log`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pint

from rpllearn.spec import models as m
from rpllearn.spec.check.log import check_log_distribution
from rpllearn.spec.context import CheckContext, did_you_mean
from rpllearn.spec.project import Checked, PathT

__all__ = [
    "MAX_PARAMETERIZATIONS",
    "MAX_SEED",
    "MAX_VALUES",
    "check_distribution",
    "check_parameters",
]

#: Above this many values a distribution is a typo (a step far too small), not a plan.
MAX_VALUES = 10_000_000
#: Parameterizations of one distribution (its cross product, joint groups zipped).
MAX_PARAMETERIZATIONS = 10_000_000
#: The largest seed: seeds are stored as BIGINT.
MAX_SEED = 2**63 - 1


def check_parameters(ctx: CheckContext, doc: Checked[m.DistributionParameters]) -> None:
    """Each parameter's unit and range; the set's units go to `ctx`."""
    units: dict[str, pint.Unit] = {}
    for name, spec in doc.model.parameters.items():
        path: PathT = ("parameters", name)
        what = ctx.taken(name)
        if what is not None:
            ctx.err(doc, "E020", f"parameter '{name}' shadows {what}", path, key=True)
        unit = ctx.unit(doc, spec.unit, (*path, "unit"))
        if unit is not None:
            units[name] = unit
        if spec.range is not None and not all(math.isfinite(v) for v in spec.range):
            ctx.err(doc, "E056", f"range {list(spec.range)} must be finite", (*path, "range"))
        elif spec.range is not None and not spec.range[0] < spec.range[1]:
            ctx.err(
                doc,
                "E056",
                f"range {list(spec.range)} is empty or inverted: write [low, high]",
                (*path, "range"),
            )
    ctx.parameters[doc.name] = units


def check_distribution(ctx: CheckContext, doc: Checked[m.Distribution]) -> None:
    """The values of a distribution (or its log) and their count."""
    params_doc = ctx.ref(doc, ("of",), doc.model.of, m.DistributionParameters)
    if params_doc is None:
        return
    params = params_doc.model.parameters
    before = len(ctx.diags)
    if doc.model.from_log is not None:
        check_log_distribution(ctx, doc, params)
        return
    counts = _value_counts(ctx, doc, params)
    for name, spec in params.items():
        if spec.range is not None and name not in doc.model.values:
            ctx.err(
                doc,
                "E054",
                f"parameter '{name}' has a range in '{doc.model.of}' but no values here",
                ("values",),
                key=True,
            )
    _joint_groups(ctx, doc, counts)
    if len(ctx.diags) == before and counts:
        _check_size(ctx, doc, counts)


def _value_counts(
    ctx: CheckContext, doc: Checked[m.Distribution], params: Mapping[str, m.ParameterSpec]
) -> dict[str, int]:
    """Check the values of each varied parameter; how many each has (for those checked)."""
    counts: dict[str, int] = {}
    for name, values in doc.model.values.items():
        path: PathT = ("values", name)
        spec = params.get(name)
        if spec is None:
            hint = did_you_mean(name, params)
            msg = f"'{doc.model.of}' has no parameter '{name}'{hint}"
            ctx.err(doc, "E021", msg, path, key=True)
            continue
        if spec.range is not None and not (
            all(math.isfinite(v) for v in spec.range) and spec.range[0] < spec.range[1]
        ):
            continue  # the parameter's range is reported as E056
        if spec.range is None:
            ctx.err(
                doc,
                "E053",
                f"'{name}' is constant in '{doc.model.of}' and cannot be varied",
                path,
                key=True,
            )
            continue
        lo, hi = spec.range
        counts[name] = _ValueRange(ctx, doc, name, lo, hi, spec.unit).count(path, values)
    return counts


def _joint_groups(
    ctx: CheckContext, doc: Checked[m.Distribution], counts: Mapping[str, int]
) -> None:
    """Joint groups: at least two parameters each, with values, in one group, as many each."""
    grouped: set[str] = set()
    for g, group in enumerate(doc.model.joint):
        path: PathT = ("joint", g)
        if len(group) < 2:
            ctx.err(doc, "E055", "a joint group needs at least two parameters", path)
            continue
        sizes = set()
        for j, name in enumerate(group):
            if name not in doc.model.values:
                ctx.err(doc, "E055", f"'{name}' in a joint group has no values", (*path, j))
            elif name in grouped:
                ctx.err(doc, "E055", f"'{name}' is in two joint groups", (*path, j))
            else:
                grouped.add(name)
                if name in counts:
                    sizes.add(counts[name])
        if len(sizes) > 1:
            detail = ", ".join(f"{n}: {counts[n]}" for n in group if n in counts)
            ctx.err(
                doc,
                "E055",
                f"joint parameters vary together and need as many values each ({detail})",
                path,
            )


def _check_size(ctx: CheckContext, doc: Checked[m.Distribution], counts: Mapping[str, int]) -> None:
    """The cross product of the distribution's values (joint groups zipped) is bounded."""
    if set(doc.model.values) - set(counts):
        return  # a parameter whose range is in error (E056) has no count
    factors: list[tuple[str, int]] = []
    grouped: set[str] = set()
    for group in doc.model.joint:
        factors.append((f"[{', '.join(group)}]", counts[group[0]]))
        grouped.update(group)
    factors.extend((name, n) for name, n in counts.items() if name not in grouped)
    size = math.prod(n for _, n in factors)
    if size > MAX_PARAMETERIZATIONS:
        detail = " x ".join(f"{name} {n}" for name, n in factors)
        ctx.err(
            doc,
            "E058",
            f"{size} parameterizations ({detail}) are more than the limit of "
            f"{MAX_PARAMETERIZATIONS} for one distribution; use coarser steps, fewer "
            "values, or vary parameters jointly",
            ("values",),
            key=True,
        )


@dataclass(frozen=True)
class _ValueRange:
    """The values of one parameter checked against its range [lo, hi] (declared unit)."""

    ctx: CheckContext
    doc: Checked[Any]
    name: str
    lo: float
    hi: float
    unit: str

    def count(self, path: PathT, values: m.ValueSpec) -> int:
        """Check the values; how many there are (0 after an error that leaves none)."""
        if values.systematic is not None:
            return self._systematic(path, values.systematic)
        if values.random is not None:
            return self._random(path, values.random)
        assert values.list is not None
        for j, v in enumerate(values.list):
            if not self._inside(v):
                self._outside(v, (*path, "list", j))
        return len(values.list)

    def _inside(self, v: float) -> bool:
        tol = 1e-9 * max(1.0, abs(self.lo), abs(self.hi))
        return self.lo - tol <= v <= self.hi + tol

    def _outside(self, v: float, path: PathT) -> None:
        self.ctx.err(
            self.doc,
            "E050",
            f"{v} {self.unit} is outside the range [{self.lo}, {self.hi}] of '{self.name}'",
            path,
        )

    def _subrange(self, r: tuple[float, float] | None, path: PathT) -> tuple[float, float]:
        """The range the values are taken from: the parameter's unless narrowed in it."""
        if r is None:
            return self.lo, self.hi
        if r[0] > r[1]:
            self.ctx.err(self.doc, "E056", f"range {list(r)} is inverted: write [low, high]", path)
        for v in r:
            if not self._inside(v):
                self._outside(v, path)
        return r

    def _systematic(self, path: PathT, sys_: m.Systematic) -> int:
        """A grid: a positive step that gives at most MAX_VALUES values."""
        r = self._subrange(sys_.range, (*path, "systematic", "range"))
        spath: PathT = (*path, "systematic", "step")
        if not sys_.step > 0:
            self.ctx.err(
                self.doc, "E051", f"step {sys_.step} of '{self.name}' must be positive", spath
            )
            return 0
        steps = (r[1] - r[0]) / sys_.step
        if not math.isfinite(steps) or steps >= MAX_VALUES:
            msg = f"step {sys_.step} of '{self.name}' gives more than {MAX_VALUES} values"
            self.ctx.err(self.doc, "E051", msg, spath)
            return 0
        return max(0, int(steps + 1e-9) + 1)

    def _random(self, path: PathT, rnd: m.RandomValues) -> int:
        """Random values: 0 < n <= MAX_VALUES, and a seed that a BIGINT holds."""
        ctx, doc, name = self.ctx, self.doc, self.name
        self._subrange(rnd.range, (*path, "random", "range"))
        if rnd.n <= 0:
            ctx.err(doc, "E052", f"random values of '{name}' need n > 0", (*path, "random", "n"))
        elif rnd.n > MAX_VALUES:
            ctx.err(
                doc,
                "E057",
                f"{rnd.n} random values of '{name}' are more than the limit of {MAX_VALUES}",
                (*path, "random", "n"),
            )
            return 0
        if rnd.seed is not None and not 0 <= rnd.seed <= MAX_SEED:
            ctx.err(
                doc,
                "E052",
                f"the seed of the random values of '{name}' must be between 0 and "
                f"{MAX_SEED} (2**63 - 1), not {rnd.seed}",
                (*path, "random", "seed"),
            )
        if rnd.seed is None:
            ctx.err(
                doc,
                "E052",
                f"random values of '{name}' need a seed to be reproducible",
                (*path, "random"),
                key=True,
            )
        return max(rnd.n, 0)
