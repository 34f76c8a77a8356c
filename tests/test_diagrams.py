"""diagrams/ holds the current Graphviz diagrams of the paper's laws; export is deterministic."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexter_drake.app.cli import main
from dexter_drake.app.diagrams import law_graphviz, paper_laws

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"


@pytest.mark.parametrize("name", sorted(paper_laws()))
def test_committed_diagram_is_up_to_date(name):
    committed = (DIAGRAMS / f"{name}.dot").read_text()
    assert committed == law_graphviz(paper_laws()[name]), (
        f"diagrams/{name}.dot is stale: run python scripts/generate_diagrams.py")


def test_diagram_command_writes_dot(tmp_path):
    assert main(["diagram", "--law", "rom <| kc <| pos <| obs", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "rom_kc_pos_obs.dot").read_text()
    for system in ("composer[rom &lt;| kc &lt;| pos &lt;| obs]", "law_switch", "station", "obs", "kc"):
        assert system in text
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp files left


def test_diagram_command_rejects_bad_law(tmp_path, capsys):
    assert main(["diagram", "--law", "rom <| ", "--out", str(tmp_path)]) == 2
    assert "missing controller" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


MIMIC_URDF = Path(__file__).parent / "data" / "mimic_gripper.urdf"


def test_diagram_on_any_robot_draws_the_law_as_reach_builds_it(tmp_path, capsys, monkeypatch):
    """--model draws the law on that robot (its primitives, composer and integrator); without
    graphviz's dot on PATH it says that only the .dot was written."""
    monkeypatch.setenv("PATH", str(tmp_path / "no_bin"))
    out = tmp_path / "out"
    assert main(["diagram", "--model", str(MIMIC_URDF), "--law", "rom <| pos[palm]", "--out", str(out),
                 "--name", "gripper"]) == 0
    text = (out / "gripper.dot").read_text()
    for system in ("PositionController", "name=pos[palm]", "RangeOfMotionController", "command_integrator"):
        assert system in text, system
    assert "station" not in text  # not Dexter's
    assert sorted(p.name for p in out.iterdir()) == ["gripper.dot"]
    captured = capsys.readouterr()
    assert "graphviz's dot is not on PATH: wrote the .dot only" in captured.err
    assert main(["diagram", "--model", str(MIMIC_URDF), "--law", "rom <| pos[palm]", "--out",
                 str(out), "--name", "again"]) == 0
    assert (out / "again.dot").read_text() == text  # deterministic


@pytest.mark.parametrize("argv, message", [
    (["diagram", "--law", "R1", "--task", "palm=0,0,0"], "--task needs --model"),
    (["diagram", "--law", "rom <| pos", "--model", str(MIMIC_URDF)], "needs a --task"),
    (["diagram", "--law", "rom <| pos[nope]", "--model", str(MIMIC_URDF)], "nope"),
])
def test_diagram_on_any_robot_refuses_bad_input_in_one_line(tmp_path, capsys, argv, message):
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()
