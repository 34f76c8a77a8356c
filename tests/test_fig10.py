"""Fig. 10 on one trial: one recorded inspection, all nine Fig. 9 patterns read at its three stages
(Sec. VI-C). Runs in this process so that test_fig6 reuses the same recorded inspection."""

from __future__ import annotations

import pytest

from dexter_drake.experiments.fig10 import fig10, paper_claims
from dexter_drake.perception.barcodes import pattern_names

# One worker runs the modules that share `recorded_inspection` (a per-process cache): see
# pyproject.toml's --dist loadgroup.
pytestmark = [pytest.mark.xdist_group("recorded_inspection"), pytest.mark.slow]


STAGES = ("table", "manipulable", "acute")
CLASSES = ("low", "medium", "high")


@pytest.fixture(scope="module")
def report():
    return fig10(trials=1, seed=0, jobs=1, progress=False)


def test_schema(report):
    assert report["trials"] == 1 and report["failures"] == []
    for key in ("error", "px_per_period", "px_per_period_pinhole", "unreadable"):
        assert set(report[key]) == set(CLASSES)
        for cls in CLASSES:
            assert set(report[key][cls]) == set(STAGES)
    assert set(report["distance_m"]) == set(STAGES)
    assert set(report["decoded"]) == set(pattern_names())
    assert report["reads_per_bar"] == {c: 3 for c in CLASSES}  # one trial x three patterns per class
    for cls in CLASSES:
        for stage in STAGES:
            assert 0.0 <= report["error"][cls][stage] <= 1.0


def test_stages_come_closer_and_px_per_period_grows(report):
    d = report["distance_m"]
    assert d["table"] > d["manipulable"] > d["acute"]
    for cls in CLASSES:
        px = report["px_per_period"][cls]
        assert px["table"] < px["manipulable"] < px["acute"]
        for stage in STAGES:  # the measured projected width agrees with f·T/Z
            assert px[stage] == pytest.approx(report["px_per_period_pinhole"][cls][stage], rel=0.05)


def test_paper_pattern_on_one_trial(report):
    e = report["error"]
    assert all(e["low"][s] == 0.0 for s in STAGES)  # low: classified at every stage
    assert report["px_per_period"]["high"]["table"] < 2.0  # high: below Nyquist on the table ...
    assert e["high"]["table"] == 1.0 and report["unreadable"]["high"]["table"] == 1.0
    assert e["high"]["acute"] == 0.0  # ... and classified after R3
    for name in ("ROBOT", "DEXTER", "AMHERST"):  # zxing-cpp reads the high class at R3
        assert report["decoded"][name]["acute"] == 1.0
    assert all(c["passed"] for c in paper_claims(report)), paper_claims(report)
