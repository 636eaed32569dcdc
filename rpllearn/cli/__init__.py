"""The `rpllearn` command line: thin commands over the library.

Heavy dependencies (torch, duckdb, ray, matplotlib) are imported inside the commands that
need them, so `rpllearn --help` and `rpllearn validate` start fast.
"""

from __future__ import annotations

import sys

import typer
from typer.core import TyperCommand

from rpllearn.cli import collect, experiences, fit, learn_eval, spec_commands
from rpllearn.cli.common import ExitCode, _Command, app

__all__ = ["COMMAND_MODULES", "ExitCode", "app", "main"]

#: The modules of the commands: importing one registers its commands on `app`.
COMMAND_MODULES = (spec_commands, collect, experiences, learn_eval, fit)


def _use_command_class(group: typer.Typer) -> None:
    for info in group.registered_commands:
        if info.cls in (None, TyperCommand):
            info.cls = _Command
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
