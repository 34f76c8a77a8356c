"""Dexter's SDF models: they parse, have the published DOFs, limits, masses and DH kinematics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from dexter_drake.dexter.dh import WAM_DH, WAM_Q_MAX, WAM_Q_MIN, forward_kinematics
from dexter_drake.dexter.paths import MODELS_DIR
from dexter_drake.dexter.robot import ARM_JOINTS, ARMS, HANDS, HEAD_JOINTS, find_model_instance

# docs/models.md (libbarrett wam7w.conf): link masses, kg; continuous joint torques, N·m.
WAM_MASSES = [10.7677, 3.8749, 1.8023, 2.1727, 0.3566, 0.4092, 0.0755]
WAM_EFFORT = [63, 84, 50, 27, 6.9, 6.9, 1.4]


def bare_plant() -> MultibodyPlant:
    """Exactly the contract of the foundation issue: a bare plant, Parser, package.xml, dexter.sdf."""
    plant = MultibodyPlant(time_step=1e-3)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))
    parser.AddModels(str(MODELS_DIR / "dexter.sdf"))
    plant.Finalize()
    return plant


@pytest.fixture(scope="module")
def plant():
    return bare_plant()


@pytest.mark.parametrize("name", sorted(p.name for p in Path(MODELS_DIR).glob("*.sdf")))
def test_every_sdf_parses(name):
    plant = MultibodyPlant(time_step=1e-3)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))
    assert parser.AddModels(str(MODELS_DIR / name))


def test_degrees_of_freedom(plant):
    for arm in ARMS:
        instance = find_model_instance(plant, arm)
        assert plant.num_positions(instance) == 7
        assert plant.num_actuated_dofs(instance) == 7
        assert [plant.get_joint(j).name() for j in plant.GetJointIndices(instance)
                if plant.get_joint(j).num_positions()] == list(ARM_JOINTS)
    for hand in HANDS:
        instance = find_model_instance(plant, hand)
        assert plant.num_positions(instance) == 8
    head = find_model_instance(plant, "head")
    assert plant.num_positions(head) == 2
    assert plant.num_actuated_dofs(head) == 2
    for joint in HEAD_JOINTS:
        plant.GetJointByName(joint, head)
    # 2 x 7 arm joints + 2 x 8 hand joints + 2 head joints, nothing else moves.
    assert plant.num_positions() == 14 + 16 + 2


def test_hands_have_four_actuated_dofs_in_a_sap_plant():
    """The 8 hand joints are moved by 4 actuators (the mimic couplers need a SAP plant)."""
    from dexter_drake.dexter.station import build_station

    station = build_station()
    for hand in HANDS:
        instance = find_model_instance(station.plant, hand)
        assert station.plant.num_actuated_dofs(instance) == 4
    assert station.plant.num_constraints() == 2 * 4  # f2 spread + three distal couplers per hand


def test_arm_flange_pose_equals_standard_dh(plant):
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    for arm in ARMS:
        instance = find_model_instance(plant, arm)
        joints = [plant.GetJointByName(j, instance) for j in ARM_JOINTS]
        base = plant.GetFrameByName("base", instance)
        flange = plant.GetFrameByName("flange", instance)
        worst = 0.0
        for _ in range(100):
            q = rng.uniform(WAM_Q_MIN, WAM_Q_MAX)
            for joint, qi in zip(joints, q, strict=True):
                joint.set_angle(context, qi)
            X_BF = plant.CalcRelativeTransform(context, base, flange).GetAsMatrix4()
            worst = max(worst, np.abs(X_BF - forward_kinematics(q)).max())
        assert worst < 1e-9, (arm, worst)


def test_zero_configuration_flange_height(plant):
    """docs/models.md: with all joints at 0 the flange is at (0, 0, 0.91) m in DH frame 0."""
    np.testing.assert_allclose(forward_kinematics(np.zeros(7))[:3, 3], [0, 0, 0.91], atol=1e-12)


def test_arm_limits_and_masses_are_published(plant):
    for arm in ARMS:
        instance = find_model_instance(plant, arm)
        for i, name in enumerate(ARM_JOINTS):
            joint = plant.GetJointByName(name, instance)
            assert joint.position_lower_limits()[0] == WAM_DH[i].q_min
            assert joint.position_upper_limits()[0] == WAM_DH[i].q_max
            assert plant.GetBodyByName(f"link{i + 1}", instance).default_mass() == WAM_MASSES[i]
            actuator = plant.GetJointActuatorByName(name, instance)
            assert actuator.effort_limit() == WAM_EFFORT[i]


def test_camera_frames_follow_drake_convention(plant):
    """Cameras look along +z; at pan = tilt = 0 that is the world's +x (forward)."""
    context = plant.CreateDefaultContext()
    head = find_model_instance(plant, "head")
    X_WL = plant.CalcRelativeTransform(context, plant.world_frame(),
                                       plant.GetFrameByName("left_camera", head))
    X_WR = plant.CalcRelativeTransform(context, plant.world_frame(),
                                       plant.GetFrameByName("right_camera", head))
    R = X_WL.rotation().matrix()
    np.testing.assert_allclose(R[:, 2], [1, 0, 0], atol=1e-12)  # +z forward
    np.testing.assert_allclose(R[:, 0], [0, -1, 0], atol=1e-12)  # +x right
    np.testing.assert_allclose(R[:, 1], [0, 0, -1], atol=1e-12)  # +y down
    baseline = X_WL.translation() - X_WR.translation()
    np.testing.assert_allclose(baseline, [0, 0.24, 0], atol=1e-12)


def test_box_sits_about_a_metre_from_the_cameras(plant):
    from dexter_drake.dexter.scenario import Scenario

    context = plant.CreateDefaultContext()
    head = find_model_instance(plant, "head")
    p_WL = plant.CalcRelativeTransform(context, plant.world_frame(),
                                       plant.GetFrameByName("left_camera", head)).translation()
    distance = np.linalg.norm(np.array(Scenario().box_position) - p_WL)
    assert 0.9 < distance < 1.1
