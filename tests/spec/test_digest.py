"""`differing_documents`: what counts when two projects' documents and logs are compared."""

from __future__ import annotations

import json

from rpllearn.spec.check.digest import (
    NOT_COLLECTED_FROM,
    SpecDigests,
    collected_from_changes,
    differing_documents,
    stored_digests,
)


def _digests(
    documents: dict[str, dict[str, str]], logs: dict[str, str] | None = None
) -> SpecDigests:
    files = {name: f"file-{name}-{sorted(docs.items())}" for name, docs in documents.items()}
    return SpecDigests({**files, **(logs or {})}, documents)


BASE = {
    "a.yaml": {"FeatureLanguage 'f'": "1", "ControlTask 't'": "2"},
    "b.yaml": {"LearningProblem 'p'": "3", "LearningProblem 'p' #2": "4"},
}


def _never(kind: str, name: str) -> bool:
    return False


def test_the_same_documents_do_not_differ_even_in_other_files() -> None:
    moved = {"c.yaml": {**BASE["a.yaml"], **BASE["b.yaml"]}}
    assert differing_documents(_digests(BASE), _digests(moved), _never) == []


def test_changed_added_and_removed_documents_are_named_in_the_new_order() -> None:
    new = {
        "a.yaml": {"FeatureLanguage 'f'": "9", "Distribution 'd'": "5"},
        "b.yaml": BASE["b.yaml"],
    }
    assert differing_documents(_digests(BASE), _digests(new), _never) == [
        "FeatureLanguage 'f'",
        "Distribution 'd'",
        "ControlTask 't'",
    ]


def test_ignored_documents_are_left_out_by_kind_and_name() -> None:
    new = {
        "a.yaml": {"FeatureLanguage 'f'": "1", "ControlTask 't'": "7"},
        "b.yaml": {"LearningProblem 'p'": "8", "LearningProblem 'p' #2": "9"},
    }
    seen: list[tuple[str, str]] = []

    def ignore(kind: str, name: str) -> bool:
        seen.append((kind, name))
        return kind == "ControlTask" or name == "p"

    assert differing_documents(_digests(BASE), _digests(new), ignore) == []
    assert ("LearningProblem", "p") in seen and ("ControlTask", "t") in seen
    assert collected_from_changes(_digests(BASE), _digests(new)) == []
    assert {"ControlTask", "LearningElement", "LearningProblem"} == NOT_COLLECTED_FROM


def test_a_changed_log_counts_and_an_unchanged_one_does_not() -> None:
    old = _digests(BASE, {"logs/run.jsonl": "x"})
    assert differing_documents(old, _digests(BASE, {"logs/run.jsonl": "x"}), _never) == []
    assert differing_documents(old, _digests(BASE, {"logs/run.jsonl": "y"}), _never) == [
        "log logs/run.jsonl"
    ]
    assert collected_from_changes(old, _digests(BASE)) == ["log logs/run.jsonl"]


def test_stored_digests_read_back_what_is_stored_and_nothing_else() -> None:
    d = _digests(BASE)
    assert stored_digests(json.dumps(d.to_json())) == SpecDigests(d.files, d.documents)
    assert stored_digests(None) is None
    assert stored_digests("{not json") is None
    assert stored_digests('{"files": []}') is None
