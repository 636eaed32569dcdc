"""The problem generator: parameterizations of an experience class, split into shards.

A shard is the unit of work and of storage: it is simulated with its own random stream
(spawned from the run seed and the shard's index) and stored in one transaction. So a
resumed collection, or one spread over Ray workers, gives the same episodes as one
uninterrupted local run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.pipeline import Compiled
from rpllearn.errors import SimError

__all__ = ["Shard", "parameterizations", "shards"]


@dataclass(frozen=True)
class Shard:
    """A contiguous block of parameterization indices and its random seed material."""

    index: int
    start: int
    stop: int
    seed: int

    @property
    def size(self) -> int:
        return self.stop - self.start

    @property
    def range(self) -> tuple[int, int]:
        """``(start, stop)``: the shard's parameterizations are ``start`` to ``stop - 1``."""
        return self.start, self.stop

    def rng(self) -> np.random.Generator:
        """This shard's generator: the run seed's stream spawned by the shard index."""
        return np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(self.seed, spawn_key=(self.index,)))
        )


def parameterizations(
    compiled: Compiled,
    experience_class: str,
    distribution: str,
    start: int = 0,
    stop: int | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Parameterizations `start` to `stop - 1` (default: all) of a distribution of the
    class's parameters (SI arrays); only those are computed, so a shard's cost in memory
    and time is its own size, not the distribution's."""
    cls = compiled.ir.experience_class(experience_class)
    dist = compiled.ir.distribution(distribution)
    if dist.of != cls.parameters:
        raise SimError(
            f"distribution '{distribution}' is of '{dist.of}', but experience class "
            f"'{experience_class}' is parameterized by '{cls.parameters}'"
        )
    stop = dist.size if stop is None else stop
    if not 0 <= start <= stop <= dist.size:
        raise SimError(
            f"parameterizations {start} to {stop} are not within the {dist.size} of "
            f"'{distribution}'"
        )
    return compiled.distributions().DISTRIBUTIONS[distribution](start, stop)


def shards(size: int, shard_size: int, seed: int) -> list[Shard]:
    """Split `size` parameterizations into shards of `shard_size` (the last may be smaller)."""
    if shard_size < 1:
        raise SimError(f"shard size must be at least 1, got {shard_size}")
    return [
        Shard(i, start, min(start + shard_size, size), seed)
        for i, start in enumerate(range(0, size, shard_size))
    ]
