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
