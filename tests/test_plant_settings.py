"""The plant settings measured side by side (experiments/plant_settings, scripts/measure_plant_settings.py):
the settings build what they name, the summary counts what the rows hold, and the committed page's
tables are the committed rows' (no closed-loop simulation)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from dexter_drake.dexter.scenario import Scenario
from dexter_drake.experiments.plant_settings import BASELINE, SETTINGS, summarize_setting

ROOT = Path(__file__).resolve().parents[1]


def test_a_setting_builds_the_scenario_it_names():
    s = SETTINGS["5ms-lagged-10ms"].scenario(0.66, 0.02, 0.1)
    assert s.time_step == 0.005 and s.control_period == 0.010
    assert s.plant_config.discrete_contact_approximation == "lagged"
    assert s.box_position[:2] == [0.66, 0.02] and s.box_yaw == 0.1
    base = SETTINGS[BASELINE].scenario(0.65, 0.0, 0.0)
    assert (base.time_step, base.control_period) == (0.002, 0.005)  # 3b932fa's
    assert Scenario().plant_config.contact_model == base.plant_config.contact_model


def row(held, ascent, slip_mm=1.0, x=0.6, cpu=3.0, closure=4.9):
    return {"x": x, "y": 0.0, "yaw": 0.0, "held": held, "max_slip_m": slip_mm / 1e3,
            "closure_time_s": closure, "kappa_start": 0.1, "kappa_end": 0.1 + ascent,
            "kappa_series": [0.1, 0.1 + ascent], "cpu_s": cpu}


def test_the_summary_counts_held_and_compares_the_ascent_with_the_baseline():
    baseline = {(r["x"], 0.0, 0.0): r for r in (row(True, 0.02, x=0.6), row(True, 0.04, x=0.7))}
    rows = [row(True, 0.01, slip_mm=2.0, x=0.6, cpu=2.0, closure=5.0),
            row(True, 0.04, slip_mm=4.0, x=0.7, cpu=4.0), row(False, math.nan, x=0.8, cpu=9.0)]
    s = summarize_setting(rows, baseline)
    assert (s["trials"], s["held"]) == (3, 2) and s["rate"] == pytest.approx(2 / 3)
    low, high = s["ci95"]
    assert 0.09 < low < 0.1 and 0.99 < high < 1.0  # Clopper–Pearson for 2 of 3
    assert s["ascent_ratio"] == pytest.approx(0.75)  # median of 0.5 and 1.0
    assert s["max_kappa_diff"] == pytest.approx(0.01)
    assert s["max_held_slip_mm"] == pytest.approx(4.0) and s["median_cpu_s"] == 4.0
    assert s["closure_shift_s"] == pytest.approx(0.05)


def test_the_page_s_tables_are_the_committed_rows(tmp_path):
    """Rewriting the report from docs/plant_settings/rows.jsonl leaves docs/plant_settings.md as
    committed (a table typed in, or rows added without the report, would differ)."""
    page = ROOT / "docs" / "plant_settings.md"
    copy = tmp_path / "plant_settings.md"
    copy.write_text(page.read_text())
    (tmp_path / "out").mkdir()
    rows = ROOT / "docs" / "plant_settings" / "rows.jsonl"
    (tmp_path / "out" / "rows.jsonl").write_text(rows.read_text())
    subprocess.run([sys.executable, str(ROOT / "scripts" / "measure_plant_settings.py"), "--report",
                    "--out", str(tmp_path / "out"), "--page", str(copy)], check=True, cwd=ROOT,
                   capture_output=True)
    assert copy.read_text() == page.read_text()
