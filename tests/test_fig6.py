"""Fig. 6: MoL under phi_R3 <| phi_wc (Sec. VI-C); the two-handed series reuses the recorded
inspection that test_fig10 ran in this process, when it ran first."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dexter_drake.app.cli import main
from dexter_drake.experiments.fig6 import two_handed
from dexter_drake.phases.inspection import ACUTE_TIMEOUT

# One worker runs the modules that share `recorded_inspection` (a per-process cache): see
# pyproject.toml's --dist loadgroup.
pytestmark = [pytest.mark.xdist_group("recorded_inspection"), pytest.mark.slow]



def test_two_handed_mol_rises_under_r3():
    series = two_handed(seed=0)
    t, mol = np.array(series["t"]), np.array(series["mol"])
    assert series["available"] and t.size > 10
    assert abs(t[0]) < 1e-9 and t[-1] <= ACUTE_TIMEOUT + 0.5
    assert mol[-1] > 2.0 * mol[0]  # measured: 1.09 -> 4.1
    assert series["stopped_by"] == "distance"


def test_fig6_json_schema(capsys):
    assert main(["fig6", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("one_handed", "two_handed"):
        assert set(report[key]) >= {"t", "mol"}
        assert len(report[key]["t"]) == len(report[key]["mol"])
    one, two = report["one_handed"], report["two_handed"]
    assert one["available"] and one["held"] and two["t"]
    # The paper's claim: the MoL rises under phi_R3 in both cases, more for the one-handed object.
    assert one["mol"][-1] > one["mol"][0] and two["mol"][-1] > two["mol"][0]
    assert one["rise"] > two["rise"]
