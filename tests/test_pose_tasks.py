"""Pose tasks beyond a frame's position: relative tasks (A's pose in B), per-row weights, the 6-D
`pose` level with its orientation rows scaled by a length, parameters in the law (string and YAML
file), and mimic joints (URDF <mimic>) commanded through their leaders."""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.app.cli import main
from dexter_drake.control.composers.prioritized import prioritized_solve
from dexter_drake.control.fields.joints import CommandedJoints
from dexter_drake.control.law.file import LawFileError, load_law_file
from dexter_drake.control.law.language import LawError, parse_law
from dexter_drake.control.loop.reach import (
    ReachError,
    ReachTask,
    build_reach,
    default_joints,
    law_file_tasks,
    run_reach,
)
from dexter_drake.control.primitives.position import PointTarget, PositionController
from dexter_drake.robots.loading import example_robot, load_robot

pytest.importorskip("cmeel")  # example-robot-data
logging.getLogger("drake").setLevel(logging.ERROR)
MIMIC_URDF = Path(__file__).parent / "data" / "mimic_gripper.urdf"


@pytest.fixture(scope="module")
def panda():
    path, packages, _ = example_robot("panda")
    return load_robot(path, packages)


def task_at(primitive, q_full):
    """The primitive's (weighted) task at plant positions q_full, through its ports."""
    context = primitive.CreateDefaultContext()
    x = np.concatenate([q_full, np.zeros(primitive.plant.num_velocities())])
    primitive.GetInputPort("state").FixValue(context, x)
    if primitive.HasInputPort("reference"):
        primitive.GetInputPort("reference").FixValue(context, primitive._reference)
    return primitive.task(context)


def panda_posture(robot, joints):
    q = robot.plant.GetPositions(robot.plant.CreateDefaultContext())
    q[joints.q] = [0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5]
    return q


def test_relative_jacobian_is_the_difference_of_a_pose_in_b(panda):
    """pos[A/B] with orientation: the rows are d/dq of A's position and rotation in B (central
    differences, 1e-6), and the joints inboard of B have zero columns (they move both frames)."""
    plant = panda.plant
    A, B = plant.GetFrameByName("panda_hand_tcp"), plant.GetFrameByName("panda_link3")
    joints = CommandedJoints.of(plant, default_joints(plant, [A]))
    pos = PositionController(plant, joints, [PointTarget(A, orientation=True, relative_to=B)])
    pos.set_references([RigidTransform()])
    q0 = panda_posture(panda, joints)
    J = task_at(pos, q0).jacobian
    context = plant.CreateDefaultContext()

    def pose(q):
        plant.SetPositions(context, q)
        return plant.CalcRelativeTransform(context, B, A)

    h = 1e-6
    for k, index in enumerate(joints.q):
        up, down = q0.copy(), q0.copy()
        up[index] += h
        down[index] -= h
        X_up, X_down = pose(up), pose(down)
        dp = (X_up.translation() - X_down.translation()) / (2 * h)
        turn = (X_up.rotation() @ X_down.rotation().inverse()).ToAngleAxis()
        dtheta = turn.angle() * turn.axis() / (2 * h)
        np.testing.assert_allclose(J[3:, k], dp, atol=1e-6)
        np.testing.assert_allclose(J[:3, k], dtheta, atol=1e-6)
    assert np.abs(J[:, :3]).max() < 1e-12  # panda_joint1..3 are inboard of panda_link3


def test_weights_scale_the_rows_and_favour_the_heavy_ones(panda):
    """weight=w is (W·J, W·e); on a task it cannot meet (3 rows, 2 joints) the heavy row's
    residual falls by orders of magnitude."""
    plant = panda.plant
    frame = plant.GetFrameByName("panda_hand_tcp")
    # joints 1 and 2: the three rows conflict (with 2 and 4 the y row is 0 and x, z are met
    # exactly, weights or not)
    joints = CommandedJoints.of(plant, ["panda_joint1", "panda_joint2"])
    pos = PositionController(plant, joints, [PointTarget(frame)])
    q = plant.GetPositions(plant.CreateDefaultContext())
    q[plant.GetJointByName("panda_joint4").position_start()] = -1.5
    pos.set_references([RigidTransform([0.5, 0.3, 0.3])])
    plain = task_at(pos, q)
    pos.set_weights([1.0, 1.0, 100.0])
    weighted = task_at(pos, q)
    np.testing.assert_allclose(weighted.jacobian, plain.jacobian * [[1], [1], [100]])
    np.testing.assert_allclose(weighted.error, plain.error * [1, 1, 100])
    residual = {}
    for name, task in (("plain", plain), ("weighted", weighted)):
        v = prioritized_solve([(task.jacobian, task.error)], None, 1e-6).velocity
        residual[name] = np.abs(plain.jacobian @ v - plain.error)
    assert residual["weighted"][2] < 1e-2 * residual["plain"][2]
    with pytest.raises(ValueError, match="positive"):
        pos.set_weights([1.0, -1.0, 1.0])
    pos.set_weights([1.0, 1.0])
    with pytest.raises(ValueError, match="2 weights for its 3 task rows"):
        task_at(pos, q)


def test_pose_length_scales_only_the_orientation_rows(panda):
    plant = panda.plant
    frame = plant.GetFrameByName("panda_hand_tcp")
    joints = CommandedJoints.of(plant, default_joints(plant, [frame]))
    q = panda_posture(panda, joints)
    reference = [RigidTransform(RotationMatrix.MakeXRotation(3.0), [0.4, 0.2, 0.5])]
    tasks = {}
    for length in (1.0, 0.2):
        pos = PositionController(plant, joints, [PointTarget(frame, orientation=True)], length=length)
        pos.set_references(reference)
        tasks[length] = task_at(pos, q)
    np.testing.assert_allclose(tasks[0.2].jacobian[:3], 0.2 * tasks[1.0].jacobian[:3], rtol=1e-14)
    np.testing.assert_allclose(tasks[0.2].error[:3], 0.2 * tasks[1.0].error[:3], rtol=1e-14)
    np.testing.assert_array_equal(tasks[0.2].jacobian[3:], tasks[1.0].jacobian[3:])
    with pytest.raises(ValueError, match="length"):
        PositionController(plant, joints, [PointTarget(frame)], length=0.0)


def test_law_parameters_parse_print_and_name_the_bad_token():
    law = parse_law("rom <| kc(gain=10) <| pos[left_gripper](gain=2, weight=[1, 1, 0.5]) "
                    "<| pos[a/b]")
    assert law.names == ("rom", "kc", "pos[left_gripper]", "pos[a/b]")
    assert law.parameters_of("kc") == {"gain": 10.0}
    assert law.parameters_of("pos[left_gripper]") == {"gain": 2.0, "weight": (1.0, 1.0, 0.5)}
    assert law.parameters_of("rom") == {}
    assert parse_law(str(law)) == law
    assert parse_law("rom <| kc <| pos") == parse_law("rom<|kc<|pos")  # no parameters: as before
    for text, token in (("pos(gain=x)", "'x'"), ("pos(gain=)", "gain"), ("pos(3)", "'3'"),
                        ("pos[f](w=[1,2)", "(w=[1,2)"), ("pos(g=1, g=2)", "'g'"),
                        ("pos[f]] <| kc", "pos[f]]"), ("pos(gain=1) x", "pos(gain=1) x")):
        with pytest.raises(LawError, match=re.escape(token)):
            parse_law(text)


def test_reach_applies_the_law_parameters_and_refuses_unknown_ones(panda):
    tasks = [ReachTask("panda_hand_tcp", (0.4, 0.2, 0.5), (3.14159, 0.0, 0.0))]
    reach = build_reach(panda, tasks, "rom(gain=3) <| kc(gain=10, damping=0.5) <| "
                        "pose(length=0.3, kr=1, weight=[1, 1, 1, 2, 2, 2])")
    pose, kc, rom = reach.primitives["pose"], reach.primitives["kc"], reach.primitives["rom"]
    assert (pose.length, pose.kr, list(pose.weights)) == (0.3, 1.0, [1, 1, 1, 2, 2, 2])
    assert (kc.gain, kc.damping, rom.gain) == (10.0, 0.5, 3.0)
    for law, message in (("rom <| kc(gian=3) <| pos", "unknown parameter 'gian' (kc takes: gain"),
                         ("pos(weight=[1, 1])", "'weight' has 2 values for its 3 task rows"),
                         ("pos(gain=-1)", "'gain' must be one positive number"),
                         ("pos(gain=[1, 2])", "'gain' must be one positive number"),
                         ("pos(damping=-1)", "'damping' must be one number")):
        with pytest.raises(ReachError, match=re.escape(message)):
            build_reach(panda, tasks[:1], law)


def test_a_relative_task_holds_two_frames_apart_while_one_reaches(panda):
    """The Panda's hand reaches a world target while its fingers (a mimic pair) open 6 cm apart:
    pos[panda_rightfinger/panda_leftfinger] on finger_joint1, its follower moved with it."""
    tasks = [ReachTask("panda_hand_tcp", (0.45, 0.1, 0.45)),
             ReachTask("panda_rightfinger/panda_leftfinger", (0.0, -0.06, 0.0))]
    reach = build_reach(panda, tasks, "rom <| kc[panda_hand_tcp] <| "
                        "pos[panda_rightfinger/panda_leftfinger] <| pos[panda_hand_tcp]")
    assert reach.joints.names[-1] == "panda_finger_joint1" and len(reach.joints) == 8
    data = run_reach(reach)
    assert data["converged"], [t["error_m"] for t in data["tasks"]]
    q = reach.integrator.full_positions(np.array(data["q_final"]))
    plant = panda.plant
    q1 = q[plant.GetJointByName("panda_finger_joint1").position_start()]
    q2 = q[plant.GetJointByName("panda_finger_joint2").position_start()]
    assert q1 == q2 and abs(q1 - 0.03) < 1e-4


def test_mimic_joints_fold_onto_their_leader():
    """The loader reads <mimic> (q_r = 0.5·q_l + 0.01); the follower is no column of its own;
    its Jacobian column is folded into the leader's (differences of the coupled plant, 1e-7);
    its limits bound the leader; a follower in --joints is refused."""
    robot = load_robot(MIMIC_URDF)
    plant = robot.plant
    [coupler] = robot.couplers
    assert (coupler.follower.name(), coupler.leader.name(), coupler.ratio, coupler.offset) == (
        "right_finger_joint", "left_finger_joint", 0.5, 0.01)
    right = plant.GetFrameByName("right_finger")
    joints = CommandedJoints.of(plant, default_joints(plant, [right], robot.couplers),
                                robot.couplers)
    assert joints.names == ["shoulder_yaw", "shoulder_pitch", "elbow", "left_finger_joint"]
    np.testing.assert_allclose(joints.lower_limits()[3:], [0.0])    # (0.005 - 0.01)/0.5 < 0
    np.testing.assert_allclose(joints.upper_limits()[3:], [0.02])   # (0.02 - 0.01)/0.5
    np.testing.assert_allclose(joints.velocity_limits()[3:], [0.1])  # 0.05 / 0.5
    pos = PositionController(plant, joints, [PointTarget(right)])
    pos.set_references([RigidTransform()])
    q_c = np.array([0.4, -0.3, 0.7, 0.012])
    full = joints.full_positions(plant.GetPositions(plant.CreateDefaultContext()), q_c)
    assert full[coupler.follower.position_start()] == pytest.approx(0.5 * 0.012 + 0.01)
    J = task_at(pos, full).jacobian
    context, h = plant.CreateDefaultContext(), 1e-6
    for k in range(4):
        points = []
        for step in (h, -h):
            q = q_c.copy()
            q[k] += step
            plant.SetPositions(context, joints.full_positions(plant.GetPositions(context), q))
            points.append(right.CalcPoseInWorld(context).translation())
        np.testing.assert_allclose(J[:, k], (points[0] - points[1]) / (2 * h), atol=1e-7)
    with pytest.raises(ValueError, match="mimics 'left_finger_joint'"):
        CommandedJoints.of(plant, ["elbow", "right_finger_joint"], robot.couplers)


def test_reach_on_a_mimic_gripper_converges_with_the_coupling_kept():
    """A palm target and a finger gap (right finger in the left's frame) reached together; the
    follower ends at 0.5·q_l + 0.01, within its own limits."""
    robot = load_robot(MIMIC_URDF)
    plant = robot.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.3, -0.4, 0.5, 0.0, 0.01])  # a palm position the arm reaches
    palm = tuple(plant.GetFrameByName("palm").CalcPoseInWorld(context).translation())
    tasks = [ReachTask("palm", palm),
             ReachTask("right_finger/left_finger", (0.0, -0.05, 0.0))]
    reach = build_reach(robot, tasks, "rom <| pos")
    data = run_reach(reach)
    assert data["converged"], [t["error_m"] for t in data["tasks"]]
    full = reach.integrator.full_positions(np.array(data["q_final"]))
    leader, follower = (robot.plant.GetJointByName(n) for n in ("left_finger_joint", "right_finger_joint"))
    q_l, q_f = full[leader.position_start()], full[follower.position_start()]
    assert q_f == pytest.approx(0.5 * q_l + 0.01, abs=1e-15)
    assert 0.005 <= q_f <= 0.02 and q_l == pytest.approx(0.04 / 3, abs=1e-4)  # 0.02 + 1.5 q_l + 0.01 = 0.05


def test_kc_on_a_frame_a_mimic_joint_moves(panda):
    """φ_kc of the Panda's right finger (moved by finger_joint2, which mimics finger_joint1): κ_m
    of the folded 6 × 8 Jacobian, its gradient equal to central differences of that κ_m over the
    coupled plant (1e-6 relative)."""
    from dexter_drake.control import ManipulabilityController
    from dexter_drake.control.fields.conditioning import kappa

    plant = panda.plant
    finger = plant.GetFrameByName("panda_rightfinger")
    names = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1"]
    joints = CommandedJoints.of(plant, names, panda.couplers)
    kc = ManipulabilityController(plant, joints, [finger], gain=1.0)
    q_c = np.array([0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5, 0.02])
    context = plant.CreateDefaultContext()

    def folded_kappa(q):
        plant.SetPositions(context, joints.full_positions(plant.GetPositions(context), q))
        return kappa(kc.commanded_columns(plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, finger, np.zeros(3), plant.world_frame(),
            plant.world_frame())))

    task = task_at(kc, joints.full_positions(plant.GetPositions(context), q_c))
    assert task.value == pytest.approx(folded_kappa(q_c), rel=1e-9)
    h, differences = 1e-6, []
    for k in range(len(joints)):
        up, down = q_c.copy(), q_c.copy()
        up[k] += h
        down[k] -= h
        differences.append((folded_kappa(up) - folded_kappa(down)) / (2 * h))
    np.testing.assert_allclose(task.jacobian[0], differences, rtol=1e-6,
                               atol=1e-6 * np.abs(differences).max())
    # The finger's own entry is 0 (1e-10 by differences): sliding the reference point along a
    # prismatic tip joint is a unimodular change of J's linear rows, κ_m unchanged.
    assert abs(task.jacobian[0][-1]) < 1e-9


LAW_FILE = """\
levels:
- primitive: pos
  frame: panda_hand_tcp
  target: [0.4, 0.2, 0.5]
  parameters: {gain: 3, weight: [1, 1, 0.5]}
- primitive: orient
  frame: panda_hand_tcp
  target: [3.14159, 0, 0]
- primitive: kc
  parameters: {gain: 10}
- primitive: rom
"""


def test_a_law_file_gives_the_law_its_targets_and_parameters(tmp_path, panda):
    path = tmp_path / "law.yaml"
    path.write_text(LAW_FILE)
    content = load_law_file(path)
    law = content.law()
    assert str(law) == ("rom <| kc(gain=10) <| orient[panda_hand_tcp] <| "
                        "pos[panda_hand_tcp](gain=3, weight=[1, 1, 0.5])")
    [task] = law_file_tasks(content)
    assert (task.frame, task.target, task.rpy) == ("panda_hand_tcp", (0.4, 0.2, 0.5), (3.14159, 0.0, 0.0))
    reach = build_reach(panda, [task], law)
    assert reach.primitives["pos[panda_hand_tcp]"].kp == 3.0
    with pytest.raises(ReachError, match="a target in the law file and a --task"):
        law_file_tasks(content, [ReachTask("panda_hand_tcp", (0.1, 0.1, 0.1))])


@pytest.mark.parametrize("text, message", [
    ("levels:\n- primitiv: pos\n", "primitiv"),
    ("levels: [\n", "law.yaml"),
    ("levels:\n- primitive: pos\n  parameters: {gain: x}\n", "'x'"),
    ("levels:\n- primitive: nope\n", "unknown controller 'nope'"),
    ("levels:\n- primitive: pos\n  frame: 'a b'\n", "'pos[a b]'"),
    ("levels: []\n", "no levels"),
    ("", "empty"),
    ("- 1\n", "law.yaml"),
])
def test_bad_law_files_give_one_line_and_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "law.yaml"
    path.write_text(text)
    with pytest.raises(LawFileError, match=re.escape(message)):
        load_law_file(path)
    code = main(["reach", "--model", str(MIMIC_URDF), "--law", str(path), "--task", "palm=0.2,0,0.3"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "law file" in err[0], err


def test_the_velocity_driver_moves_a_mimic_joint_with_its_leader():
    """add_velocity_driver's desired state: the follower's rows are ρ times its leader's."""
    from pydrake.systems.framework import DiagramBuilder

    from dexter_drake.control import add_velocity_driver

    robot = load_robot(MIMIC_URDF, time_step=1e-3)
    plant = robot.plant
    joints = CommandedJoints.of(plant, ["shoulder_yaw", "shoulder_pitch", "elbow",
                                        "left_finger_joint"], robot.couplers)
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    driver = add_velocity_driver(builder, plant, joints, 0.01)
    D, n, nq = driver.desired_state.D(), len(joints), plant.num_positions()
    follower = robot.couplers[0].follower
    np.testing.assert_array_equal(D[follower.position_start(), :n], [0, 0, 0, 0.5])
    np.testing.assert_array_equal(D[nq + follower.velocity_start(), n:], [0, 0, 0, 0.5])


def test_dexter_refuses_parameters_it_would_ignore():
    """Dexter's station takes its gains from its configuration: a law with parameters is refused
    before anything is built, not silently run without them."""
    from dexter_drake.dexter.controlled_station import build_controlled_station

    def never(name, station):
        raise AssertionError("nothing is built")

    with pytest.raises(LawError, match=r"take no parameters in the law \(kc\(gain\)\)"):
        build_controlled_station({"reach": parse_law("rom <| kc(gain=3) <| pos")}, never)


def test_dexter_takes_law_parameters_through_the_registry_reach_uses():
    """One parameter mechanism: Dexter's registry declares what each factory takes, as reach's
    does; an unknown parameter is refused before the station is built."""
    from dexter_drake.dexter.control import STANDARD_PRIMITIVES
    from dexter_drake.dexter.controlled_station import build_controlled_station

    unknown = "unknown parameter 'gian' (kc takes: gain, weight, damping, lm_damping)"
    with pytest.raises(LawError, match=re.escape(unknown)):
        build_controlled_station({"reach": parse_law("rom <| kc(gian=3) <| pos")}, STANDARD_PRIMITIVES)
    law = parse_law("rom(gain=3) <| kc(gain=20, damping=0.5) <| pos")
    cs = build_controlled_station({"reach": law}, STANDARD_PRIMITIVES)
    kc, rom, pos = (cs.primitives[k] for k in ("kc", "rom", "pos"))
    assert (kc.gain, kc.damping, rom.gain) == (20.0, 0.5, 3.0)
    import inspect

    from dexter_drake.control.primitives.position import PositionController

    assert pos.kp == inspect.signature(PositionController).parameters["kp"].default  # not given
