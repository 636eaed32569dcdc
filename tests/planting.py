"""Planting bytecode where CPython looks for a module's, as the import-verification tests do."""

from __future__ import annotations

import importlib.machinery
import importlib.util
import marshal
from pathlib import Path


def plant_pyc(source: Path, planted: str) -> Path:
    """Bytecode of `planted` where CPython looks for `source`'s, with a header that matches
    `source` (its mtime and size), so an import of `source` would run `planted` instead."""
    st = source.stat()
    pyc = Path(importlib.util.cache_from_source(str(source)))
    pyc.parent.mkdir(exist_ok=True)
    header = (
        importlib.util.MAGIC_NUMBER
        + (0).to_bytes(4, "little")  # timestamp-based
        + (int(st.st_mtime) & 0xFFFFFFFF).to_bytes(4, "little")
        + (st.st_size & 0xFFFFFFFF).to_bytes(4, "little")
    )
    pyc.write_bytes(header + marshal.dumps(compile(planted, str(source), "exec")))
    # The plant is real: CPython's own source loader takes the planted code.
    code = importlib.machinery.SourceFileLoader("probe", str(source)).get_code("probe")
    assert code is not None and "PLANTED" in code.co_names
    return pyc
