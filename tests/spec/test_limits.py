"""Trust in the front end: a spec hash that is the project's alone, and bounded work.

The hash of a project depends on its files' contents and their paths relative to the
project root only; `validate` bounds what a valid-looking spec may ask for (values,
parameterizations, documents) and reads only regular
files, at most the size limit of them.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rpllearn.errors import SpecError
from rpllearn.runtime.collect import CollectOptions
from rpllearn.spec import loader
from rpllearn.spec.check import MAX_EPISODE_STEPS, load_project
from rpllearn.spec.loader import MAX_DOCUMENTS, MAX_FILE_BYTES, load_files
from tests.specs import edit

REPO = Path(__file__).resolve().parents[2]
AGILO = REPO / "specs" / "agilo"
KICK = REPO / "tests" / "data" / "kick_skill"  # a distribution taken from a log


def _errors(paths: list[Path]) -> list[str]:
    with pytest.raises(SpecError) as err:
        load_project(paths)
    return [d.render_short() for d in err.value.diagnostics]


# --- the spec hash ----------------------------------------------------------------------


@pytest.mark.parametrize("source", [AGILO, KICK], ids=["agilo", "kick_skill"])
def test_the_hash_does_not_depend_on_the_working_directory(tmp_path: Path, source: Path) -> None:
    first = tmp_path / "one" / "project"
    second = tmp_path / "two" / "deeper" / "big"
    shutil.copytree(source, first)
    shutil.copytree(source, second)
    (tmp_path / "two" / "deeper" / "work").mkdir()
    hashes = {}
    with contextlib.chdir(tmp_path / "one"):
        hashes["relative"] = load_project([Path("project")]).sha256
    with contextlib.chdir(tmp_path / "two" / "deeper" / "work"):
        hashes["../big"] = load_project([Path("../big")]).sha256
        files = sorted(Path("../big").glob("*.yaml"))
        hashes["files"] = load_project(files).sha256
    with contextlib.chdir(tmp_path):
        hashes["absolute"] = load_project([second]).sha256
    with contextlib.chdir(REPO):
        hashes["repo"] = load_project([source]).sha256
    assert len(set(hashes.values())) == 1, hashes


def test_a_changed_byte_or_name_changes_the_hash(tmp_path: Path) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    before = load_project([spec]).sha256
    edit(spec / "distributions.yaml", "step: 4.0", "step: 5.0")
    changed = load_project([spec]).sha256
    assert changed != before
    edit(spec / "distributions.yaml", "step: 5.0", "step: 4.0")
    assert load_project([spec]).sha256 == before
    (spec / "robot.yaml").rename(spec / "robot_2.yaml")  # the same bytes under another name
    assert load_project([spec]).sha256 != before


def test_the_log_of_a_distribution_is_hashed_relative_to_the_root(tmp_path: Path) -> None:
    spec = tmp_path / "kick"
    shutil.copytree(KICK, spec)
    before = load_project([spec]).sha256
    log = next((spec / "logs").glob("*.jsonl"))
    log.write_bytes(log.read_bytes().replace(b'"kick": 0.45', b'"kick": 0.5', 1))
    assert load_project([spec]).sha256 != before


# --- limits of distributions ------------------------------------------------------------


def test_the_episode_bound_is_the_collectors() -> None:
    assert CollectOptions().max_episode_steps == MAX_EPISODE_STEPS


def _dense_agilo(tmp_path: Path, rotation_step: str, translation_step: str) -> Path:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    dist = spec / "distributions.yaml"
    edit(
        dist,
        "rotation: {systematic: {range: [20.0, 180.0], step: 4.0}}\n  translation: "
        "{systematic: {range: [0.2, 1.2], step: 0.05}}",
        f"rotation: {{systematic: {{range: [20.0, 180.0], step: {rotation_step}}}}}\n"
        f"  translation: {{systematic: {{range: [0.2, 1.2], step: {translation_step}}}}}",
    )
    return spec


@pytest.mark.slow
def test_a_large_distribution_validates_whatever_the_machine(tmp_path: Path) -> None:
    # 4001 x 2001 parameterizations, under the limit: whether a collection's shard fits a
    # machine's memory is the collecting machine's question (rpllearn.runtime.budget), so
    # the same specs validate alike on every machine.
    load_project([_dense_agilo(tmp_path, "0.04", "0.0005")])


def test_too_many_parameterizations_are_refused(tmp_path: Path) -> None:
    spec = _dense_agilo(tmp_path, "0.01", "0.0001")
    (msg,) = _errors([spec])
    assert "error[E058]: 160026001 parameterizations (rotation 16001 x translation 10001)" in msg


@pytest.mark.parametrize("seed", ["-1", str(2**63)])
def test_a_random_seed_out_of_range_is_an_error(tmp_path: Path, seed: str) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    edit(
        spec / "distributions.yaml",
        "rotation: {systematic: {range: [20.0, 180.0], step: 4.0}}",
        f"rotation: {{random: {{n: 5, seed: {seed}}}}}",
    )
    (msg,) = _errors([spec])
    assert "error[E052]: the seed of the random values of 'rotation' must be between 0 and" in msg


# --- what the loader reads ------------------------------------------------------------


def _validate_in_subprocess(path: Path) -> subprocess.CompletedProcess[str]:
    """`rpllearn validate` in a process of its own, bounded in time and memory: a loader that
    reads a pipe or a device hangs or eats the machine's memory."""

    def limit() -> None:  # pragma: no cover - runs in the child
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    return subprocess.run(
        [sys.executable, "-m", "rpllearn", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit,
        cwd=path.parent,
        check=False,
    )


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes")
def test_a_named_pipe_is_not_read(tmp_path: Path) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    os.mkfifo(spec / "pipe.yaml")
    result = _validate_in_subprocess(spec)
    assert result.returncode == 2, result.stderr
    assert (
        "agilo/pipe.yaml:1:1: error[E001]: cannot read file: it is a named pipe, not a regular "
        "file" in result.stdout
    )
    assert result.stdout.endswith("14 documents, 1 error\n")  # the other files loaded


@pytest.mark.slow
@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_a_link_to_a_device_is_not_read(tmp_path: Path) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    (spec / "zero.yaml").symlink_to("/dev/zero")
    result = _validate_in_subprocess(spec)
    assert result.returncode == 2, result.stderr
    assert "zero.yaml:1:1: error[E001]: cannot read file: it is a device" in result.stdout


def test_size_is_counted_in_bytes_read_not_by_stat(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# padding\n" * (MAX_FILE_BYTES // 5))  # twice the limit
    real_fstat, real_read = os.fstat, os.read
    asked: list[int] = []

    def fstat(fd: int) -> os.stat_result:  # a file that says it is empty, as in /proc
        st = list(real_fstat(fd))
        st[6] = 0  # st_size
        return os.stat_result(st)

    def read(fd: int, n: int) -> bytes:
        asked.append(n)
        return real_read(fd, min(n, 4096))

    monkeypatch.setattr(loader.os, "fstat", fstat)
    monkeypatch.setattr(loader.os, "read", read)
    contents: dict[Path, bytes] = {}
    docs, diags = load_files([big], contents)
    assert docs == [] and contents == {}
    (diag,) = diags
    assert diag.code == "E001"
    assert diag.message == f"file holds more than the limit of {MAX_FILE_BYTES} bytes"
    assert sum(min(n, 4096) for n in asked) == MAX_FILE_BYTES + 1


def test_a_non_utf8_directory_name_is_an_error(tmp_path: Path) -> None:
    bad = Path(os.fsdecode(bytes(tmp_path) + b"/specs\xff"))
    try:
        shutil.copytree(AGILO, bad)
    except (OSError, UnicodeError):
        pytest.skip("the file system refuses non-UTF-8 names")
    (msg,) = _errors([bad])
    assert "specs\ufffd:1:1: error[E001]: the path is not valid UTF-8; rename it" in msg
    msg.encode("utf-8")  # printable
    inside = tmp_path / "good"
    shutil.copytree(AGILO, inside)
    shutil.copy(AGILO / "robot.yaml", Path(os.fsdecode(bytes(inside) + b"/r\xfe.yaml")))
    (msg,) = _errors([inside])
    assert "r\ufffd.yaml:1:1: error[E001]: the file's path is not valid UTF-8" in msg


# --- the number of documents ----------------------------------------------------------


def test_documents_are_capped_with_a_located_error(tmp_path: Path) -> None:
    # 43k tiny documents in 1 MiB took 19 s: the checks resolve names over all documents
    many = tmp_path / "many.yaml"
    many.write_text("".join(f"---\nkind: X\nname: d{i}\n" for i in range(42_000)))
    assert many.stat().st_size <= MAX_FILE_BYTES
    docs, diags = load_files([many])
    assert docs == []  # the file is refused; past the cap it is not even parsed
    (diag,) = diags
    assert (diag.code, diag.pos and (diag.pos.line, diag.pos.col)) == ("E001", (3001, 1))
    assert diag.message.startswith(
        f"too many documents: a spec project may hold at most {MAX_DOCUMENTS}"
    )
    assert diag.source_line == "---" and diag.length == 3


def test_the_cap_counts_the_documents_of_every_file(tmp_path: Path) -> None:
    half = "".join(f"---\nkind: X\nname: d{i}\n" for i in range(MAX_DOCUMENTS // 2 + 1))
    (tmp_path / "a.yaml").write_text(half)
    (tmp_path / "b.yaml").write_text(half)
    docs, diags = load_files([tmp_path / "a.yaml", tmp_path / "b.yaml"])
    assert len(docs) == MAX_DOCUMENTS // 2 + 1
    (diag,) = diags
    assert diag.code == "E001" and diag.pos is not None
    assert (Path(diag.pos.file).name, diag.pos.line) == ("b.yaml", 3 * (MAX_DOCUMENTS // 2 - 1) + 1)
    msg = _errors([tmp_path])
    assert sum("too many documents" in m for m in msg) == 1


@pytest.mark.slow
def test_a_project_at_the_cap_validates(tmp_path: Path) -> None:
    spec = tmp_path / "agilo"
    shutil.copytree(AGILO, spec)
    n = MAX_DOCUMENTS - sum(
        p.read_text().count("\nkind:") + p.read_text().startswith("kind:")
        for p in spec.glob("*.yaml")
    )
    extra = "".join(
        f"---\nkind: LearningElement\nname: extra_{i}\ninputs: 2\noutputs: 2\n" for i in range(n)
    )
    (spec / "zz_extra.yaml").write_text(extra.removeprefix("---\n"))
    assert load_project([spec]).n_documents == MAX_DOCUMENTS
