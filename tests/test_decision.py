"""The read-distance decision (end of Sec. VI-C): measured, ordered by spatial frequency."""

from __future__ import annotations

from dexter_drake.dexter.read_reliability import synthetic_reliable_px_per_period as reliable_px_per_period
from dexter_drake.perception.decision import choose_stage, required_distance

STAGES = {"table": 0.95, "manipulable": 0.75, "acute": 0.5}


def test_finer_patterns_must_come_closer():
    z = {c: required_distance(c, reliable_px_per_period(c)) for c in ("high", "medium", "low")}
    assert z["high"] < z["medium"] <= z["low"]
    # Nyquist: no pattern is read reliably below 2 pixels per period.
    assert reliable_px_per_period("high") >= 2.0


def test_the_robot_goes_only_as_far_as_the_pattern_needs():
    low, high = reliable_px_per_period("low"), reliable_px_per_period("high")
    assert choose_stage("low", STAGES, low).stage == "table"
    assert choose_stage("high", STAGES, high).stage in ("manipulable", "acute")
    assert choose_stage("high", {"table": 0.95}, high).stage is None  # the table alone is not enough


def test_rho_star_from_rendered_views_read_from_pixels():
    """ρ* as the inspection uses it: rendered views, the pixels-only reader (read_reliability)."""
    from dexter_drake.dexter.read_reliability import rendered_reliable_px_per_period

    rho = rendered_reliable_px_per_period("high")
    assert rho >= 2.0  # Nyquist
    z_star = 837.0 * 2.0 / 1000.0 / rho
    assert 0.5 < z_star < 0.93  # closer than the table (≈ 0.94 m), farther than the acute stage
