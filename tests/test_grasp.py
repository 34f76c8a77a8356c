"""Sec. VI-A/B in simulation: reach, wrench closure, conditioning the grasp (φ_cg) of the box."""

from __future__ import annotations

import re

import numpy as np
import pytest

from dexter_drake.phases.grasp import LIFT_MIN, SETTLE_S, run_grasp_trial, scenario_for

MOM_TOLERANCE = 1e-5  # per control sample: numerical noise of κ_m under φ_cg


@pytest.fixture(scope="module")
def trial():
    return run_grasp_trial(scenario_for(0.65, 0.0, 0.0), seed=1, cg_duration=6.0)


@pytest.mark.slow
def test_reach_and_wrench_closure(trial):
    assert trial.reason == "" and trial.held
    assert trial.reach_time < 8.0
    assert trial.residual_N < 1.5  # ρ_f bound of WrenchClosure (10% of the 15 N squeeze)
    assert trial.residual_Nm < 0.6
    assert min(trial.squeeze_N) > 0.8 * 15.0


@pytest.mark.slow
def test_cg_lifts_and_holds_without_slip(trial):
    assert trial.t[-1] >= 5.0
    assert trial.lift_m > LIFT_MIN
    assert trial.max_slip_m < 0.005
    assert trial.min_squeeze_N > 3.0  # never let go


@pytest.mark.slow
def test_cg_raises_mean_manipulability_monotonically(trial):
    t, mom = np.array(trial.t), np.array(trial.mom_mean)
    settled = t >= SETTLE_S
    assert np.all(np.diff(mom[settled]) > -MOM_TOLERANCE)
    assert mom[-1] > mom[0]


def test_unreachable_box_is_a_failed_trial():
    far = run_grasp_trial(scenario_for(1.05, 0.0, 0.0), cg_duration=1.0, reach_timeout=1.5)
    assert not far.held and far.sim_s == 0.0  # refused before any motion
    assert re.match(r"out of reach: the (left|right) wrist would be 1\.1\d\d m from its shoulder", far.reason)
    assert "(at most 0.852 m: the WAM reaches 0.855 m" in far.reason
    slow = run_grasp_trial(scenario_for(0.65, 0.0, 0.0), cg_duration=1.0, reach_timeout=0.3)
    assert not slow.held and slow.reason.startswith("reach not completed: a palm is")
