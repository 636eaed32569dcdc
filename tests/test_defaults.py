"""Choices given by name outside the command line: an unknown name lists the choices."""

from __future__ import annotations

import pytest

from rpllearn.db.layout import wanted_layout
from rpllearn.defaults import Executor, ExportFormat, StorageLayout, choose
from rpllearn.errors import StorageError


def test_choose_returns_the_member_of_a_name_or_a_member() -> None:
    assert choose(Executor, "ray", "executor") is Executor.ray
    assert choose(ExportFormat, ExportFormat.paper, "export format") is ExportFormat.paper


@pytest.mark.parametrize(
    ("choices", "what", "listed"),
    [
        (Executor, "executor", "local or ray"),
        (ExportFormat, "export format", "parquet, jsonl or paper"),
        (StorageLayout, "layout", "single or parquet"),
    ],
)
def test_an_unknown_name_is_refused_with_the_choices(
    choices: type[Executor] | type[ExportFormat] | type[StorageLayout], what: str, listed: str
) -> None:
    with pytest.raises(StorageError) as err:
        choose(choices, "dask", what)
    assert str(err.value) == f"unknown {what} 'dask' ({listed})"


def test_the_layout_of_a_name_goes_through_the_same_refusal() -> None:
    with pytest.raises(StorageError, match=r"unknown layout 'flat' \(single or parquet\)"):
        wanted_layout("flat", None)
