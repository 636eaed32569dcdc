"""`--help`: every option and argument described, every default shown, help texts shown as
written, usage lines that name the arguments, closed sets as choices, `--debug` anywhere."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import typer.main
from typer.testing import CliRunner

from rpllearn.cli import app

REPO = Path(__file__).resolve().parents[1]
AGILO = REPO / "specs" / "agilo"
WIDE = {"COLUMNS": "300"}  # no wrapping inside the help boxes


def _commands() -> Iterator[tuple[list[str], Any]]:
    """Every command, with the words that name it (`["experiences", "list"]`)."""
    root = typer.main.get_command(app)

    def walk(words: list[str], cmd: Any) -> Iterator[tuple[list[str], Any]]:
        subs = getattr(cmd, "commands", None)
        if subs is None:
            yield words, cmd
            return
        for name, sub in subs.items():
            yield from walk([*words, name], sub)

    yield from walk([], root)


COMMANDS = {" ".join(words): cmd for words, cmd in _commands()}


def _params(cmd: Any) -> list[Any]:
    return [p for p in cmd.params if not p.hidden and p.name != "help"]


def _help(*words: str) -> str:
    result = CliRunner().invoke(app, [*words, "--help"], env=WIDE)
    assert result.exit_code == 0, result.output
    return result.output


def _flat(text: str) -> str:
    """Help output without box borders and with single spaces, so a wrapped text reads whole."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def _written(help_text: str) -> str:
    """A help string as the user should read it: markup escapes removed."""
    return " ".join(help_text.replace("\\[", "[").split())


def test_the_commands_are_all_found() -> None:
    for name in ("collect", "learn", "evaluate", "run", "compile", "schema", "fit-robot"):
        assert name in COMMANDS
    assert "experiences list" in COMMANDS


@pytest.mark.parametrize("name", ["collect", "learn", "evaluate", "run", "compile", "schema"])
def test_every_option_and_argument_has_a_description(name: str) -> None:
    undescribed = [p.name for p in _params(COMMANDS[name]) if not (p.help or "").strip()]
    assert undescribed == [], f"{name}: {undescribed} have no help"


@pytest.mark.parametrize("name", [*COMMANDS, ""])
def test_help_texts_are_shown_as_written(name: str) -> None:
    """Rich markup would eat `[default: ...]` and `rpllearn[ray]`: every help text is
    shown whole."""
    words = name.split()
    shown = _flat(_help(*words))
    cmd = COMMANDS[name] if name else typer.main.get_command(app)
    for p in _params(cmd):
        if p.help:
            assert _written(p.help) in shown, (name, p.name)


def test_the_defaults_that_depend_on_the_project_are_shown() -> None:
    shown = _flat(_help("collect"))
    assert "pip install 'rpllearn[ray]'" in shown
    assert "[default: start a local cluster]" in shown
    assert "[default: the class's distribution]" in shown
    assert "[default: local]" in shown and "[default: 16384]" in shown
    assert "[default: build/<project>]" in _flat(_help("compile"))
    assert "[default: runs/<project>/models]" in _flat(_help("learn"))
    evaluate = _flat(_help("evaluate"))
    assert "[default: <problems>-seed<k>-tasks<n> in runs/<project>/evaluations/<task>]" in evaluate
    assert "[default: as each evaluation declares]" in evaluate
    assert "[default: runs/<project>]" in _flat(_help("run"))


@pytest.mark.parametrize("name", ["collect", "learn", "evaluate", "run", "compile", "schema"])
def test_every_option_shows_its_default(name: str) -> None:
    """An option that is not required shows its default: the value, or what happens without
    it (`[default: as each evaluation declares]`); an on/off flag is off unless given."""
    missing = []
    for p in _params(COMMANDS[name]):
        if p.param_type_name != "option" or p.required:
            continue
        described = "[default: " in _written(p.help or "")
        shown = p.default is not None and p.show_default is not False
        plain_flag = getattr(p, "is_flag", False) and not p.secondary_opts and not p.default
        if not (described or shown or plain_flag):
            missing.append(p.name)
    assert missing == [], f"{name}: {missing} show no default"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_usage_names_the_arguments_in_capitals(name: str) -> None:
    usage = next(line for line in _help(*name.split()).splitlines() if "Usage:" in line)
    words = usage.split(f"rpllearn {name}", 1)[1].split()
    assert words and words[0] == "[OPTIONS]", usage
    assert all(w == w.upper() and "{" not in w for w in words), usage
    if "paths" in [p.name for p in COMMANDS[name].params]:
        assert words[1] == "SPECS...", usage


def test_closed_sets_are_choices() -> None:
    runner = CliRunner()
    bad = runner.invoke(app, ["collect", str(AGILO), "-e", "x", "--executor", "slurm"], env=WIDE)
    assert bad.exit_code == 2
    assert "'slurm' is not one of 'local', 'ray'" in bad.output
    assert "Value error" not in bad.output  # the validator's wording is not the user's
    assert "<local|ray>" in _help("collect")
    assert "<issued|in-force>" in _help("fit-robot")
    wrong = runner.invoke(
        app, ["fit-robot", str(AGILO), "--log", "x.jsonl", "--commands", "later"], env=WIDE
    )
    assert wrong.exit_code == 2 and "in-force" in wrong.output


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize(
    "args",
    [
        ["--debug", "learn", "{agilo}", "-p", "variant_2", "--db", "missing.duckdb"],
        ["learn", "{agilo}", "-p", "variant_2", "--db", "missing.duckdb", "--debug"],
        ["learn", "--debug", "{agilo}", "-p", "variant_2", "--db", "missing.duckdb"],
        ["experiences", "list", "{agilo}", "--db", "missing.duckdb", "--debug"],
    ],
    ids=["before the command", "at the end", "after the command", "after a sub-command"],
)
def test_debug_is_accepted_anywhere(args: list[str], work: Path) -> None:
    argv = [str(AGILO) if a == "{agilo}" else a for a in args]
    result = CliRunner().invoke(app, argv, env=WIDE)
    assert result.exit_code == 2, result.output
    assert "Traceback" in result.output, result.output
    quiet = CliRunner().invoke(app, [a for a in argv if a != "--debug"], env=WIDE)
    assert quiet.exit_code == 2
    assert "Traceback" not in quiet.output


def test_root_help_says_where_debug_goes() -> None:
    assert "accepted anywhere" in _flat(_help())


@pytest.mark.parametrize("words", [[], ["experiences"], *(w.split() for w in COMMANDS)])
def test_a_flag_is_shown_without_a_value_type(words: list[str]) -> None:
    text = _help(*words)
    assert "--help" in text
    assert "<bool>" not in text  # a flag takes no value: `--yes`, not `--yes <bool>`


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_commands_description_is_wrapped_to_the_terminal_not_to_its_source(name: str) -> None:
    # The docstring's paragraphs are reflowed: on an 80-column terminal no line of the
    # description ends a dozen columns early in mid-sentence, as the source's own line
    # breaks (at about 90 columns) made it do.
    result = CliRunner().invoke(app, [*name.split(), "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0, result.output
    text = result.output.split("╭", 1)[0]
    lines = [line.rstrip() for line in text.splitlines()[3:]]  # after the usage line
    for line, after in zip(lines, [*lines[1:], ""], strict=True):
        if line and after:  # not a paragraph's last line
            assert len(line) >= 60, (name, line, after)
