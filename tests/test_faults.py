"""Faults, not only good luck: each one ends in a result or a failed stage with its reason — never
a NaN in a held trial, a hang or a traceback."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexter_drake.dexter.scenario import Scenario, ScenarioError
from dexter_drake.dexter.vision import localize_box
from dexter_drake.perception.camera_model import CameraModel
from dexter_drake.phases.grasp import run_grasp_trial, scenario_for


def _grasp(**faults):
    scenario = scenario_for(0.64, 0.03, 0.2)
    for name, value in faults.items():
        setattr(scenario, name, value)
    scenario.validate()
    return run_grasp_trial(scenario, cg_duration=1.5, reach_timeout=6.0)


@pytest.mark.parametrize("faults", [{"box_mass_kg": 1.2}, {"table_friction_scale": 0.5}],
                         ids=["box 2x heavier", "table friction halved"])
@pytest.mark.slow
def test_grasp_faults_hold_or_say_why(faults):
    trial = _grasp(**faults)
    if trial.held:
        assert trial.reason == ""
        assert math.isfinite(trial.max_slip_m) and trial.max_slip_m < 0.005
        assert math.isfinite(trial.lift_m) and trial.lift_m > 0.02
    else:
        assert trial.reason.split(":")[0] in ("reach not completed", "no wrench closure", "dropped",
                                              "not lifted") or trial.reason.startswith("slipped")


def test_camera_noise_three_times_still_localizes():
    noisy = CameraModel(read_noise_dn=3.0, full_well_electrons=20000.0 / 9)  # σ ×3 (read and shot)
    scenario = Scenario(seed=4, box_yaw=0.25)
    scenario.box_position = [0.62, 0.06, scenario.box_position[2]]
    fix = localize_box(scenario, camera_model=noisy)
    assert fix.error_m < 0.005 and fix.yaw_error_rad < np.radians(2.0)


def test_box_partly_out_of_one_cameras_view():
    scenario = Scenario(seed=5, box_yaw=-0.2)
    scenario.box_position = [0.62, -0.36, scenario.box_position[2]]  # near the table's right edge
    try:
        fix = localize_box(scenario)
    except ValueError as e:  # a clear, one-line reason
        assert str(e).startswith("localization") and len(str(e).splitlines()) == 1
        return
    assert np.all(np.isfinite(fix.p_WBo_estimate)) and math.isfinite(fix.yaw_estimate)
    assert fix.error_m < 0.01 and fix.yaw_error_rad < np.radians(3.0)


def test_fault_values_out_of_range_are_scenario_errors():
    with pytest.raises(ScenarioError, match="box_mass_kg"):
        Scenario(box_mass_kg=-1.0).validate()
    with pytest.raises(ScenarioError, match="table_friction_scale"):
        Scenario(table_friction_scale=0.0).validate()
