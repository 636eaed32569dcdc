"""The unit the episode database stores: a batch of episodes, column-wise.

Active collection (one shard) and passive collection (one log) produce it; the store writes
it. It lives here, below both, so that the database never imports the runtime.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["STATUSES", "STATUS_ABORTED", "STATUS_FAILED", "STATUS_SUCCEEDED", "EpisodeBatch"]

#: How an episode ended: its end condition held, or it was aborted or failed (by a failure
#: condition of its experience class, or by the simulator).
STATUS_SUCCEEDED, STATUS_ABORTED, STATUS_FAILED = "succeeded", "aborted", "failed"
STATUSES = (STATUS_SUCCEEDED, STATUS_ABORTED, STATUS_FAILED)


@dataclass
class EpisodeBatch:
    """Episodes of one shard (or one passive log), column-wise, in declared units.

    `episodes` has one row per raw experience; `raw` one row per recorded cycle with the
    episode's row number in `episode`. `abstract[name]` holds the rows of an abstraction
    once `rpllearn.runtime.abstraction.abstract_episodes` has computed them (for informative
    episodes only); the database does not store them: its views compute the same rows.
    """

    experience_class: str
    episodes: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)
    abstract: dict[str, dict[str, Any]] = field(default_factory=dict)
    robot_steps: int = 0

    @property
    def n_episodes(self) -> int:
        return len(self.episodes.get("param_index", ()))
