"""The seeded random grasp map's parts (scripts/measure_grasp_map.py), no closed-loop simulation:
the draw, the exact interval, the stage of a failure's reason, the summary and the figure."""

from __future__ import annotations

import math

import pytest

from dexter_drake.app.plots import grasp_contacts_figure, grasp_map_figure
from dexter_drake.dexter.workspace import WORKSPACE, random_poses
from dexter_drake.experiments.grasp_contacts import failure_cause
from dexter_drake.experiments.workspace import clopper_pearson, failed_stage, grasp_map_summary
from dexter_drake.phases.grasp import SLIP_MAX, hold_failure, reach_failure


def test_random_poses_are_seeded_distinct_and_in_the_workspace():
    poses = random_poses(30, 2026)
    assert poses == random_poses(30, 2026) and poses != random_poses(30, 2027)
    assert len(set(poses)) == 30 and all(WORKSPACE.contains(*p) for p in poses)
    assert random_poses(10, 2026) == poses[:10]  # a shorter run is the longer run's first poses


def test_clopper_pearson_matches_the_exact_interval():
    low, high = clopper_pearson(5, 10)  # the beta quantiles B(0.025; 5, 6), B(0.975; 6, 5)
    assert low == pytest.approx(0.187086, abs=1e-6) and high == pytest.approx(0.812914, abs=1e-6)
    low, high = clopper_pearson(200, 200)  # all held: the lower end solves p^n = 0.025
    assert high == 1.0 and low == pytest.approx(0.025 ** (1 / 200), rel=1e-12)
    assert clopper_pearson(0, 10)[0] == 0.0
    assert clopper_pearson(0, 10)[1] == pytest.approx(1 - 0.025 ** (1 / 10), rel=1e-12)
    with pytest.raises(ValueError, match="k <= n"):
        clopper_pearson(11, 10)


def test_a_failure_reason_names_its_stage():
    assert failed_stage("") == ""
    assert failed_stage(reach_failure(0.02, 8.0)) == "reach"
    assert failed_stage("out of reach: the left wrist would be 0.9 m from its shoulder") == "reach"
    assert failed_stage("no wrench closure in 4 s: squeeze 1.0/2.0 N") == "wc"
    for reason in (hold_failure(False, 0.05, 0.0), hold_failure(True, 0.0, 0.0),
                   hold_failure(True, 0.05, 2 * SLIP_MAX)):
        assert reason and failed_stage(reason) == "cg"
    assert failed_stage("crashed: boom") == "crashed"


def _pose(held: bool, slip: float, reason: str = "", cpu: float = 10.0) -> dict:
    return {"x": 0.65, "y": 0.0, "yaw": 0.1, "held": held, "reason": reason, "stage": failed_stage(reason),
            "max_slip_m": slip, "lift_m": 0.05, "cpu_s": cpu, "wall_s": 2 * cpu}


def test_the_summary_counts_the_held_and_the_failures_by_stage():
    results = [_pose(True, 0.001, cpu=10), _pose(True, 0.003, cpu=20),
               _pose(False, 0.008, hold_failure(True, 0.05, 0.008), cpu=30)]
    s = grasp_map_summary(results)
    assert (s["trials"], s["held"]) == (3, 2) and s["rate"] == pytest.approx(2 / 3)
    assert s["ci95"] == pytest.approx(list(clopper_pearson(2, 3)))
    assert s["failures_by_stage"] == {"cg": 1}
    assert s["median_cpu_s"] == 20 and s["median_wall_s"] == 40 and s["max_held_slip_m"] == 0.003
    assert math.isnan(s["least_held_squeeze_N"]) and s["held_below_squeeze_floor"] == 0  # none logged
    results[0]["min_squeeze_N"], results[1]["min_squeeze_N"], results[2]["min_squeeze_N"] = 12.0, 9.0, 1.0
    s = grasp_map_summary(results)  # the failed trial's squeeze does not count
    assert s["least_held_squeeze_N"] == 9.0 and s["squeeze_floor_N"] == pytest.approx(0.7 * 15.0)
    assert s["held_below_squeeze_floor"] == 1
    assert math.isnan(grasp_map_summary([])["rate"])


def test_the_figure_draws_held_and_failed_poses():
    results = [_pose(True, 0.001), _pose(False, math.nan, reach_failure(0.02, 8.0))]
    data = {"seed": 1, "drawn": 5, "cg_duration_s": 2.0, "workspace": WORKSPACE.to_dict(), "poses": results,
            "summary": grasp_map_summary(results)}
    figure = grasp_map_figure(data)
    assert "1/2 held" in figure.texts[0].get_text() and "2 of 5" in figure.texts[0].get_text()
    assert [t.get_text() for t in figure.axes[0].texts] == ["reach"]
    assert "given poses" in grasp_map_figure({**data, "seed": None}).texts[0].get_text()


def _sample(t: float, left_y: float, squeeze: float, links: dict) -> dict:
    return {"t": t, "squeeze_N": {"left": squeeze, "right": 15.0}, "links_N": links, "lift_m": 0.01 * t,
            "p_PO": {"left": [0.0, left_y, 0.1], "right": [0.0, 0.0, 0.1]}}


def test_the_cause_of_a_slip_is_when_and_which_link_let_go():
    both = {"left/f1_prox_link": 8.0, "left/f2_prox_link": 7.0, "right/f1_prox_link": 15.0}
    one = {"left/f1_prox_link": 3.0, "right/f1_prox_link": 15.0}
    samples = [_sample(0.0, 0.0, 0.0, {}), _sample(1.0, 0.0, 15.0, both), _sample(1.5, 0.002, 6.0, one),
               _sample(2.0, 0.007, 3.0, one), _sample(2.5, 0.02, 2.0, one)]
    trace = {"trial": {"reach_time": 0.5, "closure_time": 1.0}, "samples": samples}
    cause = failure_cause(trace)
    assert cause["stage"] == "cg" and cause["slip_at_s"] == pytest.approx(1.0)
    assert cause["slip_m"] == pytest.approx(0.007) and cause["squeeze_at_N"]["left"] == 3.0
    assert cause["least_squeeze_N"] == {"left": 2.0, "right": 15.0}
    assert cause["lost"] == ["left/f2_prox_link"] and cause["gained"] == []


def test_the_cause_of_no_closure_is_the_squeeze_and_the_links_at_the_end():
    end = {"left/palm": 1.0, "right/f1_prox_link": 0.1}
    samples = [_sample(t, 0.0, 1.0, end) for t in (0.0, 1.0, 1.1, 1.2, 1.3, 2.0, 4.0)]
    moments, closed_at = (2.0, 0.9, 0.5, 0.4, 0.7, 0.5, 0.8), (0, 0, 1, 1, 0, 1, 0)
    for s, moment, closed in zip(samples, moments, closed_at, strict=True):
        s.update(residual_N=0.3, residual_Nm=moment, closed=bool(closed), in_contact=s["t"] >= 1.0)
    trace = {"trial": {"reach_time": 0.5, "closure_time": math.nan}, "samples": samples, "bounds": [1.5, 0.6]}
    cause = failure_cause(trace)
    assert cause["stage"] == "wc" and cause["touching"] == ["left/palm"] and cause["squeeze_N"]["left"] == 1.0
    assert cause["residual_Nm"] == 0.8 and cause["least_residual_Nm"] == 0.4 and cause["bounds"] == [1.5, 0.6]
    assert cause["median_residual_Nm"] == 0.6 and cause["above_bound"] == pytest.approx(3 / 6)
    assert cause["longest_closed_s"] == pytest.approx(0.1)  # closed at 1.1 and 1.2, not the 0.3 s held


def test_the_contacts_figure_draws_a_row_per_trace():
    links = {"left/f1_prox_link": 8.0, "right/f1_prox_link": 15.0}
    samples = [_sample(t, 0.001 * t, 10.0, links) for t in (0.0, 1.0, 2.0)]
    trace = {"pose": [0.6, 0.0, 0.0], "trial": {"reach_time": 0.5, "closure_time": 1.0, "reason": "slipped"},
             "samples": samples}
    figure = grasp_contacts_figure([trace, trace])
    assert len(figure.axes) == 4 and "slipped" in figure.axes[0].get_title()
    assert len(figure.axes[0].lines) == 2 + 2 + 1  # two squeezes, two links, the closure line
