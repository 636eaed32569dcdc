"""`differing_documents`: what counts when two projects' documents and logs are compared."""

from __future__ import annotations

import json

from rpllearn.spec.check.digest import SpecDigests, differing_documents, stored_digests


def _digests(
    documents: dict[str, dict[str, str]], logs: dict[str, str] | None = None
) -> SpecDigests:
    files = {name: f"file-{name}-{sorted(docs.items())}" for name, docs in documents.items()}
    return SpecDigests({**files, **(logs or {})}, documents)


BASE = {
    "a.yaml": {"FeatureLanguage 'f'": "1", "ControlTask 't'": "2"},
    "b.yaml": {"LearningProblem 'p'": "3", "LearningProblem 'p' #2": "4"},
}


def _every(kind: str, name: str) -> bool:
    return True


def test_the_same_documents_do_not_differ_even_in_other_files() -> None:
    moved = {"c.yaml": {**BASE["a.yaml"], **BASE["b.yaml"]}}
    assert differing_documents(_digests(BASE), _digests(moved), _every) == []


def test_changed_added_and_removed_documents_are_named_in_the_new_order() -> None:
    new = {
        "a.yaml": {"FeatureLanguage 'f'": "9", "Distribution 'd'": "5"},
        "b.yaml": BASE["b.yaml"],
    }
    assert differing_documents(_digests(BASE), _digests(new), _every) == [
        "FeatureLanguage 'f' changed",
        "Distribution 'd' added",
        "ControlTask 't' removed",
    ]


def test_only_the_documents_that_count_are_compared_by_kind_and_name() -> None:
    new = {
        "a.yaml": {"FeatureLanguage 'f'": "1", "ControlTask 't'": "7"},
        "b.yaml": {"LearningProblem 'p'": "8", "LearningProblem 'p' #2": "9"},
    }
    seen: list[tuple[str, str]] = []

    def counts(kind: str, name: str) -> bool:
        seen.append((kind, name))
        return kind == "LearningProblem"

    assert differing_documents(_digests(BASE), _digests(new), counts) == [
        "LearningProblem 'p' changed",
        "LearningProblem 'p' #2 changed",
    ]
    assert set(seen) == {("ControlTask", "t"), ("LearningProblem", "p")}  # '#2' is 'p' too


def test_a_changed_log_counts_and_an_unchanged_one_does_not() -> None:
    old = _digests(BASE, {"logs/run.jsonl": "x"})
    assert differing_documents(old, _digests(BASE, {"logs/run.jsonl": "x"}), _every) == []
    assert differing_documents(old, _digests(BASE, {"logs/run.jsonl": "y"}), _every) == [
        "log logs/run.jsonl changed"
    ]
    assert differing_documents(old, _digests(BASE), _every) == ["log logs/run.jsonl changed"]


def test_stored_digests_read_back_what_is_stored_and_nothing_else() -> None:
    d = _digests(BASE)
    assert stored_digests(json.dumps(d.to_json())) == SpecDigests(d.files, d.documents)
    assert stored_digests(None) is None
    assert stored_digests("{not json") is None
    assert stored_digests('{"files": []}') is None
