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


def test_inspect_lists_every_file_it_wrote(tmp_path, monkeypatch, capsys):
    import dexter_drake.app.commands.inspect as inspect
    import dexter_drake.app.report as report

    def fake_run(pattern, candidates, seed, out, **kwargs):
        for name in ("report.json", "playback.html", "conditioning.png", "left_camera_table.png",
                     "left_camera_acute.png"):
            (out / name).write_text("this run")
        return {}
    monkeypatch.setattr(inspect, "run_inspect", fake_run)
    monkeypatch.setattr(report, "print_summary", lambda data: None)
    out = tmp_path / "out"
    assert main(["inspect", "--out", str(out)]) == 0
    wrote = [line.removeprefix("wrote ") for line in capsys.readouterr().out.splitlines()]
    assert sorted(wrote) == sorted(str(p) for p in out.iterdir())


def test_the_recording_server_is_not_announced():
    import logging

    from dexter_drake.app.playback import start_meshcat

    said = []
    handler = logging.Handler(logging.DEBUG)
    handler.emit = lambda record: said.append(record.getMessage())
    log = logging.getLogger("drake")
    level = log.level
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    try:
        start_meshcat()
    finally:
        log.removeHandler(handler)
        log.setLevel(level)
    assert not [m for m in said if "Meshcat" in m]


UNSUPPORTED = "<safety_controller soft_lower_limit='-1' soft_upper_limit='1' k_position='1' k_velocity='1'/>"


def test_drakes_parse_warnings_are_one_line(tmp_path, capsys):
    """A model whose joints carry tags Drake ignores: the parser's warnings (one per joint) are one
    line on stderr, the run otherwise as without them."""
    links = "".join(f"<link name='l{k}'><inertial><mass value='1'/><inertia ixx='0.01' iyy='0.01' "
                    f"izz='0.01' ixy='0' ixz='0' iyz='0'/></inertial></link>" for k in range(4))
    joints = "".join(f"<joint name='j{k}' type='revolute'><parent link='l{k - 1}'/><child link='l{k}'/>"
                     f"<origin xyz='0 0 0.3'/><axis xyz='0 1 0'/><limit lower='-2' upper='2' effort='1' "
                     f"velocity='1'/>{UNSUPPORTED}</joint>" for k in range(1, 4))
    (tmp_path / "m.urdf").write_text(f"<robot name='r'>{links}{joints}</robot>")
    code = main(["reach", "--model", str(tmp_path / "m.urdf"), "--task", "l3=0.2,0,0.6",
                 "--law", "rom <| pos", "--duration", "0.05"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 0 and len(err) == 1, err
    assert err[0].startswith("[reach] Drake's parser warned 3 times about m.urdf (3 x "), err[0]
    import logging

    from dexter_drake.robots.loading import load_robot

    said = []
    handler = logging.Handler(logging.DEBUG)
    handler.emit = lambda record: said.append(record.getMessage())
    log = logging.getLogger("drake")
    level = log.level
    log.addHandler(handler)
    log.setLevel(logging.WARNING)
    try:
        robot = load_robot(tmp_path / "m.urdf")  # as a library: one logged line too
    finally:
        log.removeHandler(handler)
        log.setLevel(level)
    assert len(robot.parse_warnings) == 3 and len(said) == 1 and said[0].startswith("Drake's parser warned 3")


def test_no_figure_title_holds_this_machines_path():
    from dexter_drake.app.plots import reach_figure

    data = {"t": [0.0, 0.1], "mom": [0.1, 0.2], "c_rom": [-1.0, -0.9], "tolerance_m": 1e-3,
            "tasks": [{"frame": "f", "errors_m": [0.1, 0.01]}], "model": "/home/someone/robots/arm.urdf",
            "law": "rom <| kc <| pos", "converged": False}
    title = reach_figure(data).axes[0].get_title()
    assert title.startswith("arm.urdf: ") and "/home" not in title
