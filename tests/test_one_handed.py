"""One-handed grasp of the small object (the set-up of Fig. 6a): reach, close, lift, hold 5 s."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dexter_drake.phases.one_handed import (
    LIFT_MIN,
    RESIDUAL_BOUND_N,
    SLIP_BOUND,
    object_in_palm,
    run_one_handed_grasp,
)

R3_WC = "rom <| kc <| vc <| obs <| wc"  # φ_R3 ◁ φ_wc, for Fig. 6a


@pytest.fixture(scope="module")
def trial():
    return run_one_handed_grasp(move_duration=5.0, extra_laws={"R3wc": R3_WC}, keep_simulation=True)


@pytest.mark.slow
def test_grasps_and_holds_the_cube_while_the_arm_moves(trial):
    assert trial.held, trial.reason
    assert trial.residual_N <= RESIDUAL_BOUND_N
    assert trial.t[-1] >= 5.0 - 1e-9
    assert trial.max_slip_m < SLIP_BOUND
    assert trial.lift_m > LIFT_MIN
    assert min(np.array(trial.object_z) - trial.object_position[2]) > -0.005  # never pressed into the table


@pytest.mark.slow
def test_the_reach_aims_at_the_stereo_estimate_and_vc_follows_it_in_the_palm(trial):
    # Measured: 0.5 mm and 0.07 deg from the rendered stereo pair (README).
    assert trial.localization_error_m < 0.003, trial.localization_error_m
    assert np.degrees(trial.yaw_error_rad) < 2.0
    assert np.linalg.norm(np.subtract(trial.object_position_estimate, trial.object_position)) \
        == pytest.approx(trial.localization_error_m)
    g = trial.grasped
    vc = g.cs.primitives["vc"]
    assert vc.feature_frame.name() == "palm_surface"
    np.testing.assert_allclose(vc.p_BF, trial.p_PO_believed)  # the grasp-time estimate, fixed


@pytest.mark.slow
def test_record_is_plain_data(trial):
    d = trial.to_dict()
    assert "grasped" not in d
    json.dumps(d, allow_nan=False)


@pytest.mark.slow
def test_a_later_law_continues_from_the_grasped_state(trial):
    g = trial.grasped
    plant_context = g.cs.plant_context(g.context)
    p0 = object_in_palm(g.cs, plant_context)
    g.cs.select(g.context, "R3wc")
    t0 = g.context.get_time()
    g.simulator.AdvanceTo(t0 + 1.0)
    assert np.linalg.norm(object_in_palm(g.cs, plant_context) - p0) < SLIP_BOUND
    assert g.cs.primitives["wc"].grasp_state(g.context).in_contact["left"]
    times, mol = g.cs.log(g.context, "vc")
    assert mol[times >= t0][-1] > mol[times >= t0][0]  # φ_vc ascends the MoL
