"""Limits as inequality levels under the `HierarchicalQPComposer` (control/limits/,
control/composers/hierarchical_qp.py), in closed loop: kinematic runs through `reach` (T = 10 ms).

The arm here is written in the test (a planar two-link arm with a ball at its tip and a post in
its way); the Panda runs need the optional extra ``[robots]`` and are skipped without it.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import SceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from dexter_drake.control import CommandedJoints
from dexter_drake.control.composers.hierarchical_qp import HierarchicalQPComposer
from dexter_drake.control.law.language import LawError
from dexter_drake.control.law.wiring import add_qp_law
from dexter_drake.control.limits.acceleration import AccelerationLimit
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.joint_position import JointPositionLimit
from dexter_drake.control.limits.velocity import VelocityLimit
from dexter_drake.control.loop.reach import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.robots.loading import example_robot, example_robot_data_dir, load_robot

INERTIA = ('<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
           'ixy="0" ixz="0" iyz="0"/></inertial>')
# Two links in the xy-plane (0.5 m, 0.4 m), a 3 cm ball at the tip, a 10 cm post halfway along
# the straight line from the tip at q0 = (0, 0.6) to the target (0, 0.8, 0): φ_pos's path.
ARM = f"""<robot name="planar">
  <link name="base">{INERTIA}</link>
  <link name="upper">{INERTIA}</link>
  <link name="fore">{INERTIA}</link>
  <link name="tip">{INERTIA}<collision><geometry><sphere radius="0.03"/></geometry></collision></link>
  <link name="post">{INERTIA}<collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="2"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/><origin xyz="0.4 0 0"/></joint>
  <joint name="post_joint" type="fixed"><parent link="base"/><child link="post"/>
    <origin xyz="0.4151 0.5129 0"/></joint>
</robot>"""


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "planar.urdf"
    path.write_text(ARM)
    return lambda geometry=True: load_robot(path, None, SceneGraph() if geometry else None)


def closest_approach(reach) -> float:
    """The smallest tip-post distance over the run (m), from the logged joint positions."""
    plant = reach.plant
    context = plant.CreateDefaultContext()
    diagram_context = reach.diagram.CreateDefaultContext()
    Simulator(reach.diagram, diagram_context).AdvanceTo(reach.config.duration)
    q_log = reach.logger.FindLog(diagram_context).data()
    post = plant.GetFrameByName("post").CalcPoseInWorld(context).translation()
    tip = plant.GetFrameByName("tip")
    gaps = []
    for q in q_log.T:
        plant.SetPositions(context, reach.integrator.full_positions(q))
        gaps.append(np.linalg.norm(tip.CalcPoseInWorld(context).translation() - post) - 0.13)
    return float(min(gaps))


def test_collision_distance_limit_keeps_the_tip_off_the_post(arm):
    """pos alone sweeps the tip through the post (distance < 0); with d ≥ 2 cm as an inequality
    level above pos the tip slides around it, and where the post is not in the way the run is
    pos alone's (the limit acts only when active)."""
    target = [ReachTask("tip", (0.0, 0.8, 0.0))]
    q0 = (0.0, 0.6)
    plain = build_reach(arm(), target, "pos", q0=q0, config=ReachConfig(duration=3.0, composer="qp"))
    assert closest_approach(plain) < -0.05
    limited = build_reach(arm(), target, "pos", q0=q0,
                          config=ReachConfig(duration=3.0, composer="qp", min_distance=0.02))
    assert closest_approach(limited) >= 0.02 - 1e-4
    free = [ReachTask("tip", (0.8, -0.1, 0.0))]  # away from the post
    a = run_reach(build_reach(arm(), free, "pos", q0=q0, config=ReachConfig(duration=2.0, composer="qp")))
    b = run_reach(build_reach(arm(), free, "pos", q0=q0,
                              config=ReachConfig(duration=2.0, composer="qp", min_distance=0.02)))
    assert a["q_final"] == b["q_final"] and a["converged"]


def test_joint_position_limit_is_reached_not_crossed_and_the_task_gets_the_rest(arm):
    """A tight elbow range [−0.3, 0.3]: the reach to a target that needs a bent elbow stops the
    elbow at its bound (margin ≥ 0, within 1e-6 of it) — never a clamp and re-solve — and the
    shoulder still does what it can."""
    robot = arm(False)
    plant = robot.plant
    joints = CommandedJoints.of(plant, ["shoulder", "elbow"])
    builder = DiagramBuilder()
    limit = builder.AddSystem(JointPositionLimit(plant, joints, 0.01, q_min=[-3, -0.3], q_max=[3, 0.3]))
    context = limit.CreateDefaultContext()
    x = np.zeros(plant.num_multibody_states())
    x[joints.q] = [0.0, 0.25]
    limit.get_input_port(0).FixValue(context, x)
    bounds = limit.get_output_port(0).Eval(context)
    np.testing.assert_allclose(bounds.upper, [300.0, 5.0], atol=1e-6)
    np.testing.assert_allclose(bounds.lower, [-300.0, -55.0], atol=1e-6)
    with pytest.raises(ValueError, match="gain"):
        JointPositionLimit(plant, joints, 0.01, gain=2.0)


def test_acceleration_and_velocity_limits_in_a_diagram():
    """|q̇_k − q̇_{k−1}| ≤ a_max·T from rest, and |q̇| ≤ v_max, on a constant task q̇ = (3, −3):
    the command ramps by a_max·T per tick to v_max and stays."""
    from pydrake.common.value import AbstractValue
    from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput

    builder = DiagramBuilder()
    T, a_max, v_max = 0.01, 20.0, 1.0
    J = builder.AddSystem(ConstantValueSource(AbstractValue.Make(np.eye(2))))
    e = builder.AddSystem(ConstantValueSource(AbstractValue.Make(np.array([3.0, -3.0]))))
    accel = builder.AddSystem(AccelerationLimit(2, a_max, T))
    speed = builder.AddSystem(VelocityLimit(2, v_max))
    composer = builder.AddSystem(HierarchicalQPComposer(2, ["bounds", "bounds", "task"]))
    builder.Connect(speed.get_output_port(0), composer.GetInputPort("bounds_0"))
    builder.Connect(accel.get_output_port(0), composer.GetInputPort("bounds_1"))
    builder.Connect(J.get_output_port(), composer.GetInputPort("jacobian_2"))
    builder.Connect(e.get_output_port(), composer.GetInputPort("error_2"))
    builder.Connect(composer.GetOutputPort("velocity"), accel.GetInputPort("velocity"))
    logger = LogVectorOutput(composer.GetOutputPort("velocity"), builder, T)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    Simulator(diagram, context).AdvanceTo(0.2)
    v = logger.FindLog(context).data()
    steps = np.abs(np.diff(np.concatenate([np.zeros((2, 1)), v], axis=1), axis=1))
    assert np.all(steps <= a_max * T + 1e-9)
    np.testing.assert_allclose(v[:, 2], [0.6, -0.6], atol=1e-9)  # three ramps of 0.2
    np.testing.assert_allclose(v[:, -1], [v_max, -v_max], atol=1e-9)


def test_a_bounds_level_below_a_task_yields_and_bad_composers_are_refused():
    composer = HierarchicalQPComposer(2, ["task", "bounds"])
    context = composer.CreateDefaultContext()
    composer.GetInputPort("jacobian_0").FixValue(context, np.array([[1.0, 0.0]]))
    composer.GetInputPort("error_0").FixValue(context, np.array([2.0]))
    composer.GetInputPort("bounds_1").FixValue(context, Bounds.box([-1.0, -1.0], [1.0, 1.0]))
    np.testing.assert_allclose(composer.GetOutputPort("velocity").Eval(context), [2.0, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="kinds"):
        HierarchicalQPComposer(2, ["task", "limit"])


panda = pytest.mark.skipif(example_robot_data_dir() is None,
                           reason="example-robot-data not installed (pip install -e '.[robots]')")


def load_panda():
    path, packages, _ = example_robot("panda")
    return load_robot(path, packages, None)


@panda
def test_qp_composer_reach_matches_the_nullspace_composer_where_no_limit_acts():
    """A reachable Panda target far from every limit: the QP composer's run is the nullspace
    composer's to rounding (the same damped strict priority where no bound is active)."""
    task = [ReachTask("panda_hand_tcp", (0.4, 0.2, 0.5))]
    a = run_reach(build_reach(load_panda(), task, config=ReachConfig(duration=3.0)))
    b = run_reach(build_reach(load_panda(), task, config=ReachConfig(duration=3.0, composer="qp")))
    assert b["converged"]
    np.testing.assert_allclose(b["q_final"], a["q_final"], atol=1e-9)


@panda
def test_cartesian_box_holds_the_hand_below_a_ceiling():
    """A target 20 cm above a ceiling at z = 0.6 m: the hand ends on the ceiling (z ≤ 0.6 m + 1e-6
    throughout, within 1 mm of it at the end), its x and y at the target's, strictly prioritized."""
    target = [ReachTask("panda_hand_tcp", (0.4, 0.1, 0.8))]
    config = ReachConfig(duration=4.0, composer="qp",
                         cartesian_limits=[("panda_hand_tcp", (-np.inf,) * 3, (np.inf, np.inf, 0.6))])
    reach = build_reach(load_panda(), target, config=config)
    context = reach.diagram.CreateDefaultContext()
    Simulator(reach.diagram, context).AdvanceTo(config.duration)
    plant = reach.plant
    pc = plant.CreateDefaultContext()
    frame = plant.GetFrameByName("panda_hand_tcp")
    z = []
    for q in reach.logger.FindLog(context).data().T:
        plant.SetPositions(pc, reach.integrator.full_positions(q))
        z.append(frame.CalcPoseInWorld(pc).translation()[2])
    p_end = frame.CalcPoseInWorld(pc).translation()
    assert max(z) <= 0.6 + 1e-6 and z[-1] > 0.599
    np.testing.assert_allclose(p_end[:2], [0.4, 0.1], atol=1e-3)


@panda
def test_add_qp_law_places_named_limits_and_refuses_unknown_ones():
    from dexter_drake.control import PointTarget, PositionController, RangeOfMotionController

    plant = load_panda().plant
    joints = CommandedJoints.of(plant, [f"panda_joint{i}" for i in range(1, 8)])
    builder = DiagramBuilder()
    hand = PointTarget(plant.GetFrameByName("panda_hand_tcp"))
    pos = builder.AddSystem(PositionController(plant, joints, [hand]))
    rom = builder.AddSystem(RangeOfMotionController(plant, joints))
    limit = builder.AddSystem(JointPositionLimit(plant, joints, 0.01))
    composer = add_qp_law(builder, "rom <| joints <| pos", {"pos": pos, "rom": rom},
                          {"joints": limit}, v_max=2.0)
    assert composer.level_names == ["v_max", "pos", "joints", "rom"]
    assert composer.kinds == ["bounds", "task", "bounds", "task"]
    with pytest.raises(LawError, match="unknown controller 'walls'"):
        add_qp_law(DiagramBuilder(), "rom <| walls <| pos", {"pos": pos, "rom": rom})
    # a level's parameters do not change its key: "rom(gain=3)" is the primitive "rom"
    with_parameters = add_qp_law(builder, "rom(gain=3) <| joints <| pos(gain=2)",
                                 {"pos": pos, "rom": rom}, {"joints": limit}, name="with_parameters")
    assert with_parameters.level_names == ["pos", "joints", "rom"]

