"""The command line tells the truth about itself: every option of every command's --help is in
docs/cli.md's section of that command and on the command's line of the README's list."""

from __future__ import annotations

import argparse
import contextlib
import io
import re
from pathlib import Path

import pytest

from dexter_drake.app.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def options() -> dict[str, list[str]]:
    """Each command's options (their long form), from the parser --help is printed from."""
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {name: [max(a.option_strings, key=len) for a in parser._actions
                   if a.option_strings and not isinstance(a, argparse._HelpAction)]
            for name, parser in sub.choices.items()}


def cli_section(command: str) -> str:
    text = (ROOT / "docs" / "cli.md").read_text()
    match = re.search(rf"^## dexter-drake {command}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert match, f"docs/cli.md has no section '## dexter-drake {command}'"
    return match.group(1)


def readme_line(command: str) -> str:
    text = (ROOT / "README.md").read_text()
    found = re.findall(rf"^dexter-drake {command}\b.*(?:\n +\S.*)*", text, re.M)  # with its continuations
    assert found, f"the README's command list has no line for {command}"
    return found[0]


def test_every_command_is_documented():
    assert sorted(options()) == sorted(COMMANDS)


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_option_is_in_docs_cli_md_and_the_readme(command):
    section, line = cli_section(command), readme_line(command)
    missing_docs = [o for o in options()[command] if not re.search(rf"`{o}\b", section)]
    missing_readme = [o for o in options()[command] if not re.search(rf"{o}\b", line)]
    assert not missing_docs, f"docs/cli.md's {command} section lacks {missing_docs}"
    assert not missing_readme, f"the README's {command} line lacks {missing_readme}"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_names_each_option(command):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main([command, "--help"]) == 0
    assert all(o in out.getvalue() for o in options()[command])
