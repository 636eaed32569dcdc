"""The `rpllearn` command line: thin commands over the library.

Heavy dependencies (torch, duckdb, ray, matplotlib) are imported inside the commands that
need them, so `rpllearn --help` and `rpllearn validate` start fast.
"""

from __future__ import annotations

import inspect
import sys

import typer
from typer.core import TyperCommand

from rpllearn.cli import collect, experiences, fit, learn_eval, spec_commands
from rpllearn.cli.common import ExitCode, _Command, app

__all__ = ["COMMAND_MODULES", "ExitCode", "app", "main"]

#: The modules of the commands: importing one registers its commands on `app`.
COMMAND_MODULES = (spec_commands, collect, experiences, learn_eval, fit)


def _reflowed(text: str) -> str:
    """A docstring's paragraphs each as one line, for the help renderer to wrap to the
    terminal (it keeps a docstring's line breaks, which break lines mid-sentence on a
    terminal narrower than the source); lines that start a list item stay on their own."""
    paragraphs = []
    for para in text.split("\n\n"):
        lines = [line.strip() for line in para.strip().splitlines()]
        out: list[str] = []
        for line in lines:
            if out and not line.startswith(("- ", "* ")):
                out[-1] = f"{out[-1]} {line}"
            else:
                out.append(line)
        paragraphs.append("\n".join(out))
    return "\n\n".join(paragraphs)


def _use_command_class(group: typer.Typer) -> None:
    for info in group.registered_commands:
        if info.cls in (None, TyperCommand):
            info.cls = _Command
        text = info.help if info.help is not None else inspect.getdoc(info.callback)
        if text:
            info.help = _reflowed(text)
    for sub in group.registered_groups:
        if sub.typer_instance is not None:
            _use_command_class(sub.typer_instance)


_use_command_class(app)


def main() -> None:
    """Console entry point."""
    try:
        app()
    except SystemExit as exc:
        sys.exit(exc.code)
