"""What stored experiences and learned models follow from, among a project's documents.

A run of an experience class over a distribution follows from the class, the distribution
and the parameters it is of, and from the state variables, the robot and its world: what
its raw steps follow from. Not from its feature language, nor from the class's
abstractions: the abstract experiences are computed from the raw steps when they are read,
by the specs that read them. So the class counts by its run part (the document without
its abstractions, feature language, default distribution, learning tasks and description;
see `rpllearn.spec.check.digest.RUN_PART_LEFT_OUT`; compare with `differing_documents(...,
by="run")`). Neither a run nor a model follows from a document's free-text descriptions
(`by="meaning"`). A model of a learning
problem follows from those of the problem's experiences, from the class's feature language
(its inputs are features) and from the problem and its learning element. Other documents
(other classes, distributions and languages, control tasks, other learning problems and
elements) may change without changing them. A kind this module does not name counts, to
be safe.
"""

from __future__ import annotations

from collections.abc import Callable

from rpllearn.compiler.ir import ProjectIR

__all__ = ["Counts", "collected_from", "learned_from"]

#: Whether a document (its kind and name) counts: ``counts(kind, name)``.
Counts = Callable[[str, str], bool]

_NEVER = frozenset({"ControlTask", "LearningElement", "LearningProblem"})


def collected_from(ir: ProjectIR, experience_class: str, distribution: str) -> Counts:
    """The documents the experiences of `experience_class` over `distribution` follow from
    (a passive run's distribution, ``-``, names none)."""
    cls = ir.experience_class(experience_class)
    of = {d.of for d in ir.distributions if d.name == distribution}
    named: dict[str, set[str]] = {
        "ExperienceClass": {cls.name},
        "FeatureLanguage": set(),  # the raw steps read no feature
        "Distribution": {distribution},
        "DistributionParameters": of,
    }

    def counts(kind: str, name: str) -> bool:
        if kind in named:
            return name in named[kind]
        return kind not in _NEVER

    return counts


def learned_from(ir: ProjectIR, problem: str) -> Counts:
    """The documents a model of learning problem `problem` follows from: what its
    experiences follow from, the features they are abstracted by, the problem and its
    learning element."""
    lp = ir.problem(problem)
    collected = collected_from(ir, lp.experience_class, lp.distribution)
    own = {
        "LearningProblem": lp.name,
        "LearningElement": lp.learning_element,
        "FeatureLanguage": ir.experience_class(lp.experience_class).language,
    }

    def counts(kind: str, name: str) -> bool:
        return name == own[kind] if kind in own else collected(kind, name)

    return counts
