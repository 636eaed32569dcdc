"""What a run and a model follow from, in the AGILO project and the spin project."""

from __future__ import annotations

import pytest

from rpllearn.compiler.depends import collected_from, learned_from
from rpllearn.compiler.ir import ProjectIR
from rpllearn.compiler.pipeline import Compiled


@pytest.fixture(scope="module")
def spin(packages: dict[str, Compiled]) -> ProjectIR:
    return packages["spin_skill"].ir


def test_a_run_follows_from_its_class_distribution_and_the_world_not_its_features(
    spin: ProjectIR,
) -> None:
    counts = collected_from(spin, "spin_experience", "spins")
    for kind, name in [
        ("ExperienceClass", "spin_experience"),
        ("Distribution", "spins"),
        ("DistributionParameters", "spin_parameters"),
        ("StateVariables", "turtle_state"),
        ("Robot", "small_diff_drive"),
        ("World", "lab_floor"),
        ("SomeFutureKind", "x"),  # a kind it does not know counts
    ]:
        assert counts(kind, name), (kind, name)
    for kind, name in [
        ("ExperienceClass", "other_experience"),
        ("FeatureLanguage", "spin_features"),  # abstracted when read, by the specs reading
        ("FeatureLanguage", "other_features"),
        ("Distribution", "paired_spins"),
        ("DistributionParameters", "other_parameters"),
        ("ControlTask", "face_heading"),
        ("LearningElement", "spin_net"),
        ("LearningProblem", "spin_problem"),
    ]:
        assert not counts(kind, name), (kind, name)


def test_a_passive_run_follows_from_no_distribution(spin: ProjectIR) -> None:
    counts = collected_from(spin, "spin_experience", "-")
    assert not counts("Distribution", "spins")
    assert not counts("DistributionParameters", "spin_parameters")
    assert counts("ExperienceClass", "spin_experience")


def test_a_model_follows_from_its_problem_element_and_experiences(spin: ProjectIR) -> None:
    counts = learned_from(spin, "spin_problem")
    assert counts("LearningProblem", "spin_problem") and counts("LearningElement", "spin_net")
    assert counts("FeatureLanguage", "spin_features") and counts("Distribution", "spins")
    assert not counts("FeatureLanguage", "other_features")
    assert not counts("LearningProblem", "another_problem")
    assert not counts("LearningElement", "another_net")
    assert not counts("ControlTask", "face_heading")
    assert not counts("Distribution", "paired_spins")


def test_agilo_variants_follow_from_their_own_problems_only(
    packages: dict[str, Compiled],
) -> None:
    ir = packages["agilo"].ir
    v1, v2 = learned_from(ir, "variant_1"), learned_from(ir, "variant_2")
    assert v1("LearningProblem", "variant_1") and not v1("LearningProblem", "variant_2")
    assert v2("LearningProblem", "variant_2") and not v2("LearningProblem", "variant_1")
