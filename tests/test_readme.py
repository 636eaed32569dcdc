"""Every command block of the README runs as written, in README order.

The rule, applied to README.md:

- A fenced block is a *command block* when its info string is ``sh``, ``bash`` or
  ``shell``, or when it has none and every non-blank line of it starts with ``rpllearn ``,
  ``python `` or ``python3 ``. Every other block (``text`` output, ``python`` or ``yaml``
  examples, the layout listing) is not a command block.
- A command block is *skipped* when the last non-blank line before its fence is
  ``<!-- not run by tests/test_readme.py: REASON -->``: the set-up commands (they create
  the virtual environment this test runs in; ``.ci/run`` runs the test command) and the
  experiments that take minutes. A command block that creates a virtual environment or
  runs ``pip install`` must be skipped so, or this test fails.
- The other command blocks run one after the other, in README order, each line one bash
  command (a line ending in a backslash continues on the next), in one temporary directory
  holding a copy of the repository's ``specs/``, with this interpreter's ``bin/`` first on
  ``PATH`` (``rpllearn`` and ``python`` are the ones under test). Every command must exit 0.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
SKIP = re.compile(r"^<!-- not run by tests/test_readme\.py: (?P<reason>\S.*?) -->$")
SHELL_TAGS = frozenset({"sh", "bash", "shell"})
COMMAND_PREFIXES = ("rpllearn ", "python ", "python3 ")
SETUP = re.compile(r"(-m venv|\bpip install\b)")
TIMEOUT_S = 600  # one command; the whole block takes well under a minute on 2 cores


@dataclass(frozen=True)
class Block:
    """One fenced block: where it starts (1-based line), its info string, its lines, and
    the reason it is skipped (None: it runs)."""

    line: int
    tag: str
    lines: tuple[str, ...]
    skip: str | None

    @property
    def is_commands(self) -> bool:
        """Whether the rule above makes it a command block."""
        if self.tag in SHELL_TAGS:
            return True
        body = [ln for ln in self.lines if ln.strip()]
        return not self.tag and bool(body) and all(ln.startswith(COMMAND_PREFIXES) for ln in body)

    def commands(self) -> list[str]:
        """Its commands, continuation lines joined; blank and comment lines dropped."""
        out: list[str] = []
        pending = ""
        for raw in self.lines:
            if raw.rstrip().endswith("\\"):
                pending += raw.rstrip()[:-1] + " "
                continue
            command = (pending + raw).strip()
            pending = ""
            if command and not command.startswith("#"):
                out.append(command)
        return out


def blocks(text: str) -> list[Block]:
    """The fenced blocks of a Markdown text, with the skip marker that precedes each."""
    found: list[Block] = []
    lines = text.splitlines()
    i = 0
    previous = ""  # the last non-blank line outside a block
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            tag = line[3:].strip()
            start = i + 1
            end = start
            while end < len(lines) and not lines[end].startswith("```"):
                end += 1
            marker = SKIP.match(previous.strip())
            found.append(
                Block(start, tag, tuple(lines[start:end]), marker["reason"] if marker else None)
            )
            previous = ""
            i = end + 1
            continue
        if line.strip():
            previous = line
        i += 1
    return found


def command_blocks() -> list[Block]:
    """The README's command blocks, in order."""
    return [b for b in blocks(README.read_text(encoding="utf-8")) if b.is_commands]


def test_the_rule_finds_the_blocks() -> None:
    """The rule sees the README as intended: the commands run, the set-up and the long
    experiments are skipped with a reason, nothing else is taken for commands."""
    sample = "\n".join(
        [
            "<!-- not run by tests/test_readme.py: sets up -->",
            "",
            "```",
            "python3 -m venv .venv && pip install -e .",
            "```",
            "```sh",
            "rpllearn validate specs/agilo \\",
            "    --format github   # annotations",
            "# a comment",
            "rpllearn schema",
            "```",
            "```",
            "rpllearn/catalog.py  what rpllearn ships",
            "```",
            "```text",
            "rpllearn validate specs/agilo",
            "```",
        ]
    )
    found = blocks(sample)
    assert [b.skip for b in found] == ["sets up", None, None, None]
    assert [b.is_commands for b in found] == [True, True, False, False]
    assert found[1].commands() == [
        "rpllearn validate specs/agilo      --format github   # annotations",
        "rpllearn schema",
    ]
    readme = command_blocks()
    assert [b for b in readme if b.skip is None], "the README has no command block to run"
    for block in readme:
        if any(SETUP.search(c) for c in block.commands()):
            assert block.skip, f"README.md:{block.line}: a set-up block needs the skip marker"


@pytest.mark.slow
def test_readme_commands_run_as_written(tmp_path: Path) -> None:
    """Run every command block that is not skipped, in order, in a fresh directory."""
    shutil.copytree(ROOT / "specs", tmp_path / "specs")
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.pop("PYTHONPATH", None)
    ran = 0
    printed: dict[str, str] = {}
    for block in command_blocks():
        if block.skip is not None:
            continue
        for command in block.commands():
            done = subprocess.run(
                ["bash", "-c", command],
                cwd=tmp_path,
                env=env,
                stdin=subprocess.DEVNULL,
                capture_output=True,
                text=True,
                timeout=TIMEOUT_S,
                check=False,
            )
            assert done.returncode == 0, (
                f"README.md:{block.line}: `{command}` exited {done.returncode}\n"
                f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}"
            )
            printed[" ".join(command.split("#")[0].split())] = done.stdout
            ran += 1
    assert ran > 0
    # The table of the paper's experiment stands in the README as `run` prints it.
    table = _result_table(README.read_text(encoding="utf-8"))
    assert len(table) == 6, table  # header, rule and the four routines
    run = printed["rpllearn run specs/agilo"]
    for row in table:
        assert row in run.splitlines(), (row, run)


def _result_table(text: str) -> list[str]:
    """The README's table of `rpllearn run specs/agilo`: its first table of routines."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| routine | success"))
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    return lines[start:end]
