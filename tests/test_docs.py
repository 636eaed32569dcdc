"""`rpllearn docs`: the reference pages are generated from the code's tables, and CI's
`--check` fails when the committed ones are stale."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from rpllearn import catalog
from rpllearn.cli import app
from rpllearn.spec.expr import FUNCTIONS

REPO = Path(__file__).resolve().parents[1]
PAGES = ("diagnostics.md", "expressions.md", "reference.md", "simulator.md")


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)


def _docs(*args: str) -> Result:
    return CliRunner().invoke(app, ["docs", *args])


def _written(out: Path) -> dict[str, str]:
    result = _docs("--out", str(out))
    assert result.exit_code == 0, result.output
    return {name: (out / name).read_text(encoding="utf-8") for name in PAGES}


def test_committed_pages_are_up_to_date() -> None:
    result = _docs("--check")
    assert result.exit_code == 0, result.output
    assert "stale" not in result.output


def test_writing_produces_both_pages(tmp_path: Path) -> None:
    out = tmp_path / "new" / "docs"  # created on demand
    result = _docs("--out", str(out))
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == sorted(PAGES)
    for name in PAGES:
        assert f"wrote: {out / name}" in result.output
        # the same as the committed page
        assert (out / name).read_bytes() == (REPO / "docs" / name).read_bytes()
    # up to date now: nothing is rewritten, and the check passes
    again = _docs("--out", str(out))
    assert again.exit_code == 0 and again.output == ""
    assert _docs("--out", str(out), "--check").exit_code == 0


def test_every_function_is_documented(tmp_path: Path) -> None:
    text = _written(tmp_path)["expressions.md"]
    for f in FUNCTIONS.values():
        assert f"| `{f.signature}` |" in text, f.name
        assert f.name in f.signature
        assert f.doc in text, f.name


def test_every_quantity_is_documented(tmp_path: Path) -> None:
    text = _written(tmp_path)["simulator.md"]
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    for q in catalog.QUANTITIES:
        dims = " or ".join(d or "(none)" for d in q.dims)
        row = f"| {q.quantity}({q.entity}) | {dims} | {q.dimension}"
        (line,) = [r for r in rows if r.startswith(row)]
        assert f"| {'command' if q.command else 'percept'} |" in line, q.role
        assert f"| {'yes' if q.settable else 'no'} |" in line, q.role
        assert line.endswith(f"| {q.doc} |"), q.role
        if q.accel_dimension:
            assert q.accel_dimension in line, q.role
    for lim in catalog.ROBOT_LIMITS:
        assert f"| `{lim.name}` | {lim.dimension} |" in text
    for routine in catalog.PROGRAMMED_ROUTINES.values():
        assert f"**`{routine.name}`**" in text
        for p in routine.parameters:
            assert f"`{p.name}` ({p.dimension}" in text


def test_every_accepted_dim_is_documented(tmp_path: Path) -> None:
    text = _written(tmp_path)["simulator.md"]
    for q in catalog.QUANTITIES:
        for dim in q.dims:
            if dim is not None:
                assert any(
                    line.startswith(f"| {q.quantity}({q.entity}) |") and dim in line
                    for line in text.splitlines()
                ), f"{q.quantity}({q.entity}) dim {dim}"


@pytest.mark.parametrize("name", PAGES)
def test_a_stale_page_fails_the_check_and_is_named(tmp_path: Path, name: str) -> None:
    _written(tmp_path)
    page = tmp_path / name
    edited = page.read_text(encoding="utf-8").replace("\n", "\nA local edit.\n", 1)
    page.write_text(edited, encoding="utf-8")
    result = _docs("--out", str(tmp_path), "--check")
    assert result.exit_code == 1, result.output
    assert result.output == f"stale: {page}\n"
    assert page.read_text(encoding="utf-8") == edited  # --check writes nothing
    # rewriting repairs it
    assert _docs("--out", str(tmp_path)).output == f"wrote: {page}\n"
    assert _docs("--out", str(tmp_path), "--check").exit_code == 0


def test_a_missing_page_is_stale(tmp_path: Path) -> None:
    _written(tmp_path)
    (tmp_path / "expressions.md").unlink()
    result = _docs("--out", str(tmp_path), "--check")
    assert result.exit_code == 1
    assert result.output == f"stale: {tmp_path / 'expressions.md'}\n"
    assert not (tmp_path / "expressions.md").exists()
