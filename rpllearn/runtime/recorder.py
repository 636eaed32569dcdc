"""The record of a shard's collection: recorded cycles and finished episodes.

The monitor records the percept and control signal vectors of every recording lane each
cycle and reports every finished attempt; the recorder lays both out column-wise as an
`EpisodeBatch`, in declared units.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.ir import ProjectIR
from rpllearn.db.batch import STATUS_ABORTED, STATUS_FAILED, STATUS_SUCCEEDED, EpisodeBatch

__all__ = ["STATUS_ABORTED", "STATUS_FAILED", "STATUS_SUCCEEDED", "Recorder"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class Recorder:
    """Accumulates recorded cycles and finished episodes, then lays them out column-wise.

    Recording appends one block per column and cycle, keyed by the lane's attempt id and
    the cycle's step within the attempt; a finished episode names its attempt. Rows stay
    in recording order (the store orders nothing: every read orders explicitly); rows of
    restarted attempts are dropped at the end.
    """

    def __init__(
        self, ir: ProjectIR, experience_class: str, params: list[str], raw_cols: list[str]
    ) -> None:
        self.ir = ir
        self.experience_class = experience_class
        self.params = params
        self.raw_cols = raw_cols
        self.rec_ids: list[NDArray[np.int64]] = []
        self.rec_step: list[NDArray[np.int64]] = []
        self.rec_t: list[FloatArray] = []
        self.rec_cols: list[list[FloatArray]] = [[] for _ in raw_cols]
        self.ep: dict[str, list[Any]] = {
            k: [] for k in ("attempt_id", "param", "attempts", "informative", "duration")
        }
        self.ep_status: list[tuple[str, str | None, int]] = []
        self.ep_params: dict[str, list[FloatArray]] = {n: [] for n in params}
        self.count = 0
        self.robot_steps = 0

    def record(
        self,
        attempt_ids: NDArray[np.int64],
        steps: NDArray[np.int64],
        elapsed: FloatArray,
        values: list[FloatArray],
    ) -> None:
        """One cycle of the recording lanes: fresh arrays (fancy-indexed), kept as given."""
        self.rec_ids.append(attempt_ids)
        self.rec_step.append(steps)
        self.rec_t.append(elapsed)
        for parts, v in zip(self.rec_cols, values, strict=True):
            parts.append(v)

    def add(
        self,
        attempt_ids: NDArray[np.int64],
        param_index: NDArray[np.int64],
        params: dict[str, FloatArray],
        status: str,
        failure: str | None,
        attempts: NDArray[np.int64],
        informative: BoolArray,
        duration: FloatArray,
    ) -> None:
        """Finished attempts: their parameterizations (SI) and how they ended."""
        n = len(attempt_ids)
        self.ep["attempt_id"].append(attempt_ids)
        self.ep["param"].append(param_index)
        self.ep["attempts"].append(attempts)
        self.ep["informative"].append(
            np.asarray(informative, np.bool_) & (status == STATUS_SUCCEEDED)
        )
        self.ep["duration"].append(duration)
        self.ep_status.append((status, failure, n))
        for k, v in params.items():
            self.ep_params[k].append(v)
        self.count += n

    def batch(self) -> EpisodeBatch:
        """The batch, in declared units."""
        cls = self.ir.experience_class(self.experience_class)
        dist_params = {
            p.name: p for d in self.ir.distributions if d.of == cls.parameters for p in d.parameters
        }
        factors = {v.name: v.si_factor for v in self.ir.variables}

        def cat(parts: list[Any], dtype: Any) -> NDArray[Any]:
            return np.concatenate(parts).astype(dtype, copy=False) if parts else np.empty(0, dtype)

        attempt = cat(self.ep["attempt_id"], np.int64)
        param = cat(self.ep["param"], np.int64)
        order = np.argsort(param, kind="stable")  # episodes in the distribution's order
        attempt = attempt[order]
        status = [st for st, _, n in self.ep_status for _ in range(n)]
        failure = [f for _, f, n in self.ep_status for _ in range(n)]
        ids = cat(self.rec_ids, np.int64)
        # Episode row of every recorded cycle (-1 for cycles of restarted attempts).
        lookup = np.full(max(int(ids.max(initial=-1)), int(attempt.max(initial=-1))) + 1, -1)
        lookup[attempt] = np.arange(len(attempt))
        episode = lookup[ids] if len(ids) else np.empty(0, np.int64)
        kept = episode >= 0
        everything = bool(kept.all())

        def column(parts: list[Any], dtype: Any) -> NDArray[Any]:
            whole = cat(parts, dtype)
            return whole if everything else whole[kept]

        if not everything:
            episode = episode[kept]
        si = {
            c: column(parts, np.float64)
            for c, parts in zip(self.raw_cols, self.rec_cols, strict=True)
        }
        episodes: dict[str, Any] = {
            "param_index": param[order],
            **{
                f"param_{n}": cat(self.ep_params[n], np.float64)[order] / dist_params[n].si_factor
                for n in self.params
            },
            "status": [status[i] for i in order],
            "failure": [failure[i] for i in order],
            "attempts": cat(self.ep["attempts"], np.int32)[order],
            "informative": cat(self.ep["informative"], np.bool_)[order],
            "n_steps": np.bincount(episode, minlength=len(attempt)).astype(np.int32),
            "duration": cat(self.ep["duration"], np.float64)[order],
        }
        raw: dict[str, Any] = {
            "episode": episode,
            "step": column(self.rec_step, np.int32),
            "t": column(self.rec_t, np.float64),
            **{c: v if factors[c] == 1.0 else v / factors[c] for c, v in si.items()},
        }
        return EpisodeBatch(self.experience_class, episodes, raw, {}, self.robot_steps)
