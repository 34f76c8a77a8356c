"""ChainKinematics and relative_jacobian on a programmatic DH WAM, against dh.py and differences."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    BallRpyJoint,
    FixedOffsetFrame,
    PrismaticJoint,
    SpatialInertia,
)

from dexter_drake.control.fields.kinematics import ChainKinematics, relative_jacobian, revolute_chain_hessian
from dexter_drake.control.fields.manipulability import manipulability, manipulability_gradient_from_jacobian
from dexter_drake.dexter import dh
from dexter_drake.dexter.dh_plant import add_dh_chain

P_FLANGE_GRASP = np.array([0.01, -0.02, 0.12])  # a point off the flange axis, in the flange frame


def random_configurations(count: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(dh.WAM_Q_MIN, dh.WAM_Q_MAX, (count, 7))


@pytest.fixture(scope="module")
def one_arm():
    plant = MultibodyPlant(0.0)
    chain = add_dh_chain(plant, dh.WAM_DH, plant.world_frame(), "wam")
    plant.Finalize()
    return plant, plant.CreateDefaultContext(), chain


@pytest.fixture(scope="module")
def two_arms():
    """Dexter-like torso: shoulders 0.7 m apart, each DH frame 0 rolled so z points outward."""
    plant = MultibodyPlant(0.0)
    world = plant.world_frame()
    shoulders = {
        "left": RigidTransform(RollPitchYaw(-np.pi / 2, 0.0, 0.1), [0.0, 0.35, 1.2]),
        "right": RigidTransform(RollPitchYaw(np.pi / 2, 0.0, -0.1), [0.0, -0.35, 1.2]),
    }
    frames, chains = {}, {}
    for side, X_WS in shoulders.items():
        frames[side] = plant.AddFrame(FixedOffsetFrame(f"{side}_shoulder", world, X_WS))
        chains[side] = add_dh_chain(plant, dh.WAM_DH, frames[side], f"{side}_wam")
    X_FH = RigidTransform(RollPitchYaw(0.0, 0.0, np.pi), [0.0, 0.0, 0.06])  # hand mount, docs/models.md
    hands = {
        side: plant.AddFrame(FixedOffsetFrame(f"{side}_hand", chains[side].flange_frame, X_FH))
        for side in chains
    }
    plant.Finalize()
    return plant, plant.CreateDefaultContext(), chains, frames, hands


def set_arm(plant, context, chain, q):
    for joint, angle in zip(chain.joints, q, strict=True):
        joint.set_angle(context, angle)


def central_difference(f, plant, context, joints, h=1e-6):
    """Stack of (f(q + h e_k) − f(q − h e_k)) / 2h over the given joints' positions."""
    q0 = plant.GetPositions(context).copy()
    out = []
    for joint in joints:
        k = joint.position_start()
        q = q0.copy()
        q[k] += h
        plant.SetPositions(context, q)
        f_plus = f()
        q[k] -= 2 * h
        plant.SetPositions(context, q)
        out.append((f_plus - f()) / (2 * h))
    plant.SetPositions(context, q0)
    return np.array(out)


def dh_point_jacobian(q, p_nP):
    """[z_{i-1}; z_{i-1} × (p_P − p_{i-1})] from dh.frame_poses, for P at p_nP in frame n."""
    X = dh.frame_poses(q)
    p_P = X[-1][:3, :3] @ p_nP + X[-1][:3, 3]
    z = np.array([Xi[:3, 2] for Xi in X[:-1]]).T
    o = np.array([Xi[:3, 3] for Xi in X[:-1]]).T
    return np.vstack([z, np.cross(z.T, (p_P[:, None] - o).T).T])


def test_flange_pose_matches_dh(one_arm):
    plant, context, chain = one_arm
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints)
    for q in random_configurations(100, seed=1):
        plant.SetPositions(context, q)
        np.testing.assert_allclose(
            kin.pose(context).GetAsMatrix4(), dh.forward_kinematics(q), rtol=0, atol=1e-9
        )


def test_jacobian_matches_dh(one_arm):
    plant, context, chain = one_arm
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints)
    for q in random_configurations(100, seed=2):
        plant.SetPositions(context, q)
        np.testing.assert_allclose(kin.jacobian(context), dh.geometric_jacobian(q), atol=1e-9)


def test_point_jacobian_and_translational_jacobian(one_arm):
    plant, context, chain = one_arm
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints, p_EP=P_FLANGE_GRASP)
    at_flange = ChainKinematics(plant, chain.flange_frame, chain.joints)
    for q in random_configurations(50, seed=3):
        plant.SetPositions(context, q)
        J = dh_point_jacobian(q, P_FLANGE_GRASP)
        np.testing.assert_allclose(kin.jacobian(context), J, atol=1e-9)
        np.testing.assert_allclose(kin.translational_jacobian(context), J[3:], atol=1e-9)
        np.testing.assert_allclose(
            at_flange.translational_jacobian(context, P_FLANGE_GRASP), J[3:], atol=1e-9
        )
        X = dh.forward_kinematics(q)
        np.testing.assert_allclose(
            kin.point(context), X[:3, :3] @ P_FLANGE_GRASP + X[:3, 3], atol=1e-9
        )


def assert_hessian_matches_differences(kin, plant, context, rtol=1e-6):
    H = kin.hessian(context)
    H_fd = central_difference(lambda: kin.jacobian(context), plant, context, kin.joints)
    assert H.shape == (kin.num_joints, 6, kin.num_joints)
    assert np.linalg.norm(H - H_fd) <= rtol * np.linalg.norm(H)


def test_hessian_matches_central_differences(one_arm):
    plant, context, chain = one_arm
    for p_EP in (None, P_FLANGE_GRASP):
        kin = ChainKinematics(plant, chain.flange_frame, chain.joints, p_EP=p_EP)
        for q in random_configurations(200, seed=4):
            plant.SetPositions(context, q)
            assert_hessian_matches_differences(kin, plant, context)


def test_hessian_of_a_partial_chain(one_arm):
    """Shoulder joints only (1, 2, 4: non-contiguous), the other joints held: same formula."""
    plant, context, chain = one_arm
    joints = [chain.joints[i] for i in (0, 1, 3)]
    kin = ChainKinematics(plant, chain.bodies[4].body_frame(), joints, p_EP=[0.0, 0.1, 0.0])
    for q in random_configurations(50, seed=5):
        plant.SetPositions(context, q)
        assert_hessian_matches_differences(kin, plant, context)


def test_chain_in_two_arm_plant(two_arms):
    """Right arm's columns out of the 14-dof plant: in its shoulder frame it is dh.py's WAM."""
    plant, context, chains, shoulders, hands = two_arms
    right = chains["right"]
    in_shoulder = ChainKinematics(
        plant, right.flange_frame, right.joints, frame_A=shoulders["right"]
    )
    in_world = ChainKinematics(plant, right.flange_frame, right.joints)
    hand_point = ChainKinematics(plant, hands["right"], right.joints, p_EP=P_FLANGE_GRASP)
    assert list(in_world.velocity_indices) == [j.velocity_start() for j in right.joints]
    R_WS = shoulders["right"].CalcPoseInWorld(context).rotation().matrix()
    q_left, q_right = random_configurations(50, seed=6), random_configurations(50, seed=7)
    for ql, qr in zip(q_left, q_right, strict=True):
        set_arm(plant, context, chains["left"], ql)
        set_arm(plant, context, right, qr)
        np.testing.assert_allclose(
            in_shoulder.pose(context).GetAsMatrix4(), dh.forward_kinematics(qr), atol=1e-9
        )
        J_S = dh.geometric_jacobian(qr)
        np.testing.assert_allclose(in_shoulder.jacobian(context), J_S, atol=1e-9)
        J_W = in_world.jacobian(context).reshape(2, 3, 7)
        np.testing.assert_allclose(J_W, R_WS @ J_S.reshape(2, 3, 7), atol=1e-9)
        assert_hessian_matches_differences(in_shoulder, plant, context)
        assert_hessian_matches_differences(hand_point, plant, context)


def test_relative_jacobian_matches_differences_of_relative_pose(two_arms):
    plant, context, chains, _, hands = two_arms
    frame_A, frame_B = hands["left"], hands["right"]
    joints = chains["left"].joints + chains["right"].joints
    world = plant.world_frame()
    for ql, qr in zip(
        random_configurations(30, seed=8), random_configurations(30, seed=9), strict=True
    ):
        set_arm(plant, context, chains["left"], ql)
        set_arm(plant, context, chains["right"], qr)
        J_AB = relative_jacobian(plant, context, frame_A, frame_B, joints, P_FLANGE_GRASP)
        X_AB = plant.CalcRelativeTransform(context, frame_A, frame_B)
        R_WA = frame_A.CalcRotationMatrixInWorld(context).matrix()

        def p_AQ():
            return plant.CalcPointsPositions(context, frame_B, P_FLANGE_GRASP, frame_A)[:, 0]

        def R_AB():
            return plant.CalcRelativeTransform(context, frame_A, frame_B).rotation().matrix()

        dp = central_difference(p_AQ, plant, context, joints)  # (k, 3), in A
        R0 = X_AB.rotation().matrix()
        dR = central_difference(R_AB, plant, context, joints)  # (k, 3, 3)
        S = dR @ R0.T  # [ω_AB]× in A, per joint
        w_A = np.stack([S[:, 2, 1], S[:, 0, 2], S[:, 1, 0]], axis=1)
        np.testing.assert_allclose(J_AB[:3], R_WA @ w_A.T, atol=1e-7)
        np.testing.assert_allclose(J_AB[3:], R_WA @ dp.T, atol=1e-7)

        # The docstring's formula: J_AQ = J_WQ − J_WAq, Aq the point of A coincident with Q.
        p_AQ_A = p_AQ()
        J_WQ = relative_jacobian(plant, context, world, frame_B, joints, P_FLANGE_GRASP)
        J_WAq = relative_jacobian(plant, context, world, frame_A, joints, p_AQ_A)
        np.testing.assert_allclose(J_AB, J_WQ - J_WAq, atol=1e-12)


def manipulability_gradient(J, H):
    """dκ/dq_i = κ·trace((JJᵀ)⁻¹ sym(H_i Jᵀ)), κ = sqrt(det(JJᵀ)) (test-only reference)."""
    M = J @ J.T
    kappa = np.sqrt(np.linalg.det(M))
    HJ = H @ J.T  # (n, 6, 6)
    return kappa * np.einsum("ab,iba->i", np.linalg.inv(M), 0.5 * (HJ + HJ.transpose(0, 2, 1)))


def test_manipulability_gradient_from_hessian(one_arm):
    plant, context, chain = one_arm
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints, p_EP=P_FLANGE_GRASP)

    def kappa():
        J = kin.jacobian(context)
        return np.sqrt(np.linalg.det(J @ J.T))

    for q in random_configurations(20, seed=10):
        plant.SetPositions(context, q)
        J = kin.jacobian(context)
        grad = manipulability_gradient(J, revolute_chain_hessian(J))
        grad_fd = central_difference(kappa, plant, context, chain.joints)
        np.testing.assert_allclose(grad, grad_fd, atol=1e-7 * max(1.0, np.abs(grad).max()))


def test_rejects_chains_the_hessian_cannot_handle(one_arm):
    plant, _, chain = one_arm
    flange = chain.flange_frame
    with pytest.raises(ValueError, match="root to tip"):
        ChainKinematics(plant, flange, chain.joints[::-1])
    with pytest.raises(ValueError, match="wam_joint5"):
        ChainKinematics(plant, chain.bodies[3].body_frame(), chain.joints)
    with pytest.raises(ValueError, match="wam_joint1"):
        ChainKinematics(plant, flange, chain.joints, frame_A=chain.bodies[0].body_frame())

    ball_plant = MultibodyPlant(0.0)
    ball_body = ball_plant.AddRigidBody("ball", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    ball = ball_plant.AddJoint(BallRpyJoint("ball", ball_plant.world_frame(), ball_body.body_frame()))
    arm = add_dh_chain(ball_plant, dh.WAM_DH, ball_body.body_frame(), "wam")
    ball_plant.Finalize()
    with pytest.raises(ValueError, match="'ball' is ball_rpy, not revolute or prismatic"):
        ChainKinematics(ball_plant, arm.flange_frame, (ball, *arm.joints))


def test_prismatic_joints_hessian_and_manipulability_gradient_match_differences():
    """A WAM on a slider (prismatic, then 7 revolute) with a prismatic joint mid-chain too: the
    closed-form Hessian and ∂κ_m/∂q hold for prismatic columns [0; a] (kinematics.py)."""
    plant = MultibodyPlant(0.0)
    carriage = plant.AddRigidBody("carriage", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    slider = plant.AddJoint(
        PrismaticJoint("slider", plant.world_frame(), carriage.body_frame(), [1.0, 0.6, 0.0])
    )
    arm = add_dh_chain(plant, dh.WAM_DH, carriage.body_frame(), "wam")
    tool = plant.AddRigidBody("tool", arm.flange_frame.body().model_instance(),
                              SpatialInertia.SolidSphereWithMass(0.1, 0.01))
    extend = plant.AddJoint(
        PrismaticJoint("extend", arm.flange_frame, tool.body_frame(), [0.3, 0.0, 1.0])
    )
    plant.Finalize()
    context = plant.CreateDefaultContext()
    kin = ChainKinematics(plant, tool.body_frame(), (slider, *arm.joints, extend), p_EP=P_FLANGE_GRASP)
    rng = np.random.default_rng(11)
    for q in random_configurations(10, seed=12):
        plant.SetPositions(context, np.concatenate([[rng.uniform(-0.5, 0.5)], q, [rng.uniform(0, 0.2)]]))
        assert_hessian_matches_differences(kin, plant, context)
        J = kin.jacobian(context)
        grad = manipulability_gradient_from_jacobian(J)
        grad_fd = central_difference(lambda: manipulability(kin.jacobian(context)), plant, context,
                                     kin.joints)
        assert np.linalg.norm(grad - grad_fd) <= 1e-6 * np.linalg.norm(grad)
