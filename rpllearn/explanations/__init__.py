"""The fix of every diagnostic code and the corpus case whose spec fails with it, as
:mod:`rpllearn.explain` prints them and `rpllearn docs` writes them (docs/diagnostics.md).
A test validates every case and checks that its example and error are still what the corpus
and `rpllearn validate` give."""

from __future__ import annotations

from typing import Final

from rpllearn.explanations.base import Explanation
from rpllearn.explanations.expressions import EXPRESSION_EXPLANATIONS
from rpllearn.explanations.specs import SPEC_EXPLANATIONS

__all__ = ["EXPLANATIONS", "Explanation"]

#: Every code of :data:`rpllearn.diagnostics.CODES`, in its order.
EXPLANATIONS: Final[dict[str, Explanation]] = {**SPEC_EXPLANATIONS, **EXPRESSION_EXPLANATIONS}
