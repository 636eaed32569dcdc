"""Abstraction of collected episodes: the rows learning reads, from the rows stored."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rpllearn.compiler.pipeline import Compiled
from rpllearn.db.batch import EpisodeBatch

__all__ = ["abstract_episodes"]


def abstract_episodes(compiled: Compiled, batch: EpisodeBatch) -> None:
    """Compute every abstraction of the batch's informative episodes (in place).

    Rows may come in any order. The abstraction reads the values as stored (in declared
    units), so a stored or exported episode abstracts to exactly the same rows.
    """
    ir = compiled.ir
    exp = compiled.experience(batch.experience_class)
    state_mod = compiled.state()
    informative = batch.episodes["informative"] if batch.n_episodes else np.zeros(0, np.bool_)
    every = bool(informative.all())
    keep = None if every else informative[batch.raw["episode"]]

    def kept(v: NDArray[Any]) -> NDArray[Any]:
        return v if keep is None else v[keep]

    episode = kept(batch.raw["episode"])
    step = kept(batch.raw["step"])
    factors = {v.name: v.si_factor for v in ir.variables}
    values = {
        c: kept(batch.raw[c]) if factors[c] == 1.0 else kept(batch.raw[c]) * factors[c]
        for c in ir.raw_columns
    }
    # Variables outside the vectors are not recorded; they read as NaN in abstractions.
    for v in ir.variables:
        if v.name not in values:
            values[v.name] = np.full(len(episode), np.nan)
    s = state_mod.state_from_mapping(values)
    # The initial state of every row: the values at its episode's step 0. Only variables
    # some expression reads as initial(...) are gathered; the others are never read.
    first = np.flatnonzero(step == 0)
    first_row = np.zeros(max(batch.n_episodes, 1), np.int64)
    first_row[episode[first]] = first
    src = first_row[episode]
    used = ir.initial_names
    s0 = state_mod.state_from_mapping({k: v[src] if k in used else v for k, v in values.items()})
    sf = s
    t = np.asarray(kept(batch.raw["t"]), np.float64)
    tf = t
    if ir.final_names:
        # The final state of every row: the values at its episode's last step.
        last_step = np.full(max(batch.n_episodes, 1), -1, np.int64)
        np.maximum.at(last_step, episode, step)
        is_last = step == last_step[episode]
        last_row = np.zeros(max(batch.n_episodes, 1), np.int64)
        last_row[episode[is_last]] = np.flatnonzero(is_last)
        end = last_row[episode]
        final = {k: v[end] if k in ir.final_names else v for k, v in values.items()}
        sf = state_mod.state_from_mapping(final)
        tf = t[end] if "t" in ir.final_names else t
    zero = np.zeros_like(t)
    # Every abstraction of a class shares its feature language: compute the features once.
    language = ir.experience_class(batch.experience_class).language
    features = compiled.features().LANGUAGES[language](s, s0, t, zero, sf, tf)
    for name, fn in exp.ABSTRACTIONS.items():
        cols = fn(s, s0, t, zero, features, sf, tf)
        batch.abstract[name] = {
            "episode": episode,
            "step": step,
            **{k: np.asarray(v) for k, v in cols.items()},
        }
