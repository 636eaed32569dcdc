"""Files are written whole or not at all (`rpllearn.fileio.write_atomic`)."""

from __future__ import annotations

from pathlib import Path
from typing import IO

import numpy as np
import pytest

from rpllearn.fileio import write_atomic


def test_text_bytes_and_writers_land_whole(tmp_path: Path) -> None:
    write_atomic(tmp_path / "a.md", "Größe\n")
    assert (tmp_path / "a.md").read_bytes() == "Größe\n".encode()
    write_atomic(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    write_atomic(tmp_path / "c.npz", lambda fh: np.savez(fh, x=np.arange(3)))
    assert np.load(tmp_path / "c.npz")["x"].tolist() == [0, 1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.md", "b.bin", "c.npz"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "report.md"
    target.write_text("old", encoding="utf-8")

    def half_then_fail(fh: IO[bytes]) -> None:
        fh.write(b"half of the new")
        raise RuntimeError("disk gone")

    with pytest.raises(RuntimeError, match="disk gone"):
        write_atomic(target, half_then_fail)
    assert target.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_a_missing_directory_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(OSError):
        write_atomic(tmp_path / "missing" / "x.txt", "x")
    assert not (tmp_path / "missing").exists()


def test_a_new_file_gets_the_umasks_permissions_and_a_replaced_one_keeps_its_own(
    tmp_path: Path,
) -> None:
    import os
    import stat

    umask = os.umask(0o022)
    try:
        write_atomic(tmp_path / "new.npz", b"x")
        assert stat.S_IMODE(os.stat(tmp_path / "new.npz").st_mode) == 0o644
        kept = tmp_path / "kept.md"
        kept.write_text("old", encoding="utf-8")
        os.chmod(kept, 0o640)
        write_atomic(kept, "new")
        assert stat.S_IMODE(os.stat(kept).st_mode) == 0o640
    finally:
        os.umask(umask)
