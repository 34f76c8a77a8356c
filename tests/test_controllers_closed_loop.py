"""The primitives in closed loop in the station (simulated): each does what the paper says."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from dexter_drake.control.law.language import parse_law
from dexter_drake.control.primitives.position import PointTarget
from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.controlled_station import build_controlled_station
from dexter_drake.dexter.robot import find_model_instance

TARGET = RigidTransform([0.55, 0.35, 1.0])  # reachable by the left flange


def make_primitive(name, station):
    dexter = DexterControl(station.plant)
    if name == "kc":
        return dexter.kc("left")
    if name == "rom":
        return dexter.rom()
    if name == "pos":
        return dexter.pos([PointTarget(dexter.flange("left"))])
    if name == "vc":
        return dexter.vc(dexter.hand_frame("left", "grasp_point"), [0, 0, 0])
    if name == "orient":
        return dexter.orient(dexter.hand_frame("left", "palm_surface"))
    raise KeyError(name)


@pytest.fixture(scope="module")
def controlled():
    laws = {n: parse_law(n) for n in ("kc", "rom", "pos", "vc", "orient")}
    laws["kc_pos"] = parse_law("kc <| pos")
    return build_controlled_station(laws, make_primitive, references={"pos.reference": [TARGET]})


def run(controlled, law, duration):
    context = controlled.create_context()
    controlled.select(context, law)
    Simulator(controlled.diagram, context).AdvanceTo(duration)
    return context


@pytest.mark.slow
def test_kc_alone_raises_manipulability_monotonically(controlled):
    context = run(controlled, "kc", 6.0)
    t, kappa = controlled.log(context, "kc")
    assert np.all(np.diff(kappa) > -1e-9)  # monotone up to numerical noise
    assert kappa[-1] > 5 * kappa[0]
    # converging: the last second gains far less than the first
    assert kappa[-1] - kappa[t > 5.0][0] < 0.1 * (kappa[t > 1.0][0] - kappa[0])


@pytest.mark.slow
def test_rom_alone_converges_to_the_range_centre(controlled):
    context = run(controlled, "rom", 6.0)
    plant = controlled.plant
    q = plant.GetPositions(controlled.plant_context(context))
    for arm in ("left_arm", "right_arm"):
        instance = find_model_instance(plant, arm)
        assert plant.GetJointByName("j4", instance).get_angle(
            controlled.plant_context(context)) == pytest.approx(1.1, abs=5e-3)
        assert plant.GetJointByName("j5", instance).get_angle(
            controlled.plant_context(context)) == pytest.approx(-1.76, abs=5e-3)
    assert np.isfinite(q).all()


@pytest.mark.slow
def test_pos_alone_and_kc_subject_to_pos(controlled):
    """φ_pos reaches the target within 1 mm; φ_kc ◁ φ_pos reaches it too, with a higher κ_m."""
    context = run(controlled, "pos", 4.0)
    pos, kc = controlled.primitives["pos"], controlled.primitives["kc"]
    p = pos.point_positions(controlled.plant_context(context))[0]
    assert np.linalg.norm(p - TARGET.translation()) < 1e-3
    kappa_pos_alone = kc.arm_manipulability(controlled.plant_context(context))[0]

    context = run(controlled, "kc_pos", 6.0)
    t, distance = controlled.log(context, "pos")
    _, kappa = controlled.log(context, "kc")
    settled = t > 3.0
    assert distance[settled].max() < 1e-3  # the point stays within 1 mm while κ_m is optimised
    assert kappa[-1] > kappa_pos_alone + 0.02
    assert np.all(np.diff(kappa[settled]) > -1e-4)


@pytest.mark.slow
def test_vc_alone_raises_the_localizability_of_a_hand_held_point(controlled):
    context = run(controlled, "vc", 3.0)
    _, mol = controlled.log(context, "vc")
    assert mol[-1] > 1.5 * mol[0]
    assert np.all(np.diff(mol) > -1e-9)


@pytest.mark.slow
def test_orient_facing_turns_a_face_about_the_vertical_toward_the_cameras(controlled):
    """φ_orient's `face`: a direction fixed in the palm (a held label's normal) ends looking
    horizontally at the cameras' midpoint, its tilt from the horizontal kept."""
    context = controlled.create_context()
    plant = controlled.plant
    plant_context = controlled.plant_context(context)
    orient = controlled.primitives["orient"]
    W = plant.world_frame()
    R_WF = plant.CalcRelativeTransform(plant_context, W, orient.frame).rotation()
    n_W0 = np.array([-0.9, -0.4, 0.15]) / np.linalg.norm([-0.9, -0.4, 0.15])  # away from the eyes
    p_F = np.array([0.0, 0.0, 0.1])
    cameras = DexterControl(plant).cameras()
    orient.hold_current(plant_context)
    orient.face(R_WF.inverse() @ n_W0, p_F, cameras)
    controlled.select(context, "orient")
    Simulator(controlled.diagram, context).AdvanceTo(3.0)
    X_WF = plant.CalcRelativeTransform(plant_context, W, orient.frame)
    n_W = X_WF.rotation() @ (R_WF.inverse() @ n_W0)
    eyes = np.mean([plant.CalcRelativeTransform(plant_context, W, c).translation() for c in cameras], axis=0)
    to_eyes = eyes - X_WF @ p_F
    turn = np.arctan2(to_eyes[1], to_eyes[0]) - np.arctan2(n_W[1], n_W[0])
    assert abs(np.angle(np.exp(1j * turn))) < np.radians(1.0)
    assert n_W[2] == pytest.approx(n_W0[2], abs=0.01)  # the tilt as held
    start = np.arctan2(to_eyes[1], to_eyes[0]) - np.arctan2(n_W0[1], n_W0[0])
    assert abs(np.angle(np.exp(1j * start))) > np.radians(15)  # it had to turn
