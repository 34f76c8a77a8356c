"""Robots beyond the three of test_any_robot.py, and a composer wired by hand (issue 25).

PR2 with both wrists, the 5-joint SO-100 under the default law, Talos's models, a QP level that
fails, and a `NullspaceComposer` wired by hand that damps each level as its primitive says. The
robots need the optional extra ``[robots]`` (example-robot-data); those tests skip without it.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from dexter_drake.control import (
    CommandedJoints,
    ManipulabilityController,
    NullspaceComposer,
    PointTarget,
    PositionController,
    RangeOfMotionController,
    prioritized_solve,
)
from dexter_drake.control.composers.hierarchical import QPFailedError
from dexter_drake.control.composers.hierarchical_qp import HierarchicalQPComposer
from dexter_drake.control.composers.joint_limited import limit_clamped_solve
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.loop.reach import (
    ReachConfig,
    ReachTask,
    build_reach,
    default_joints,
    run_reach,
)
from dexter_drake.robots.loading import (
    RobotModelError,
    drop_fixed_mimics,
    example_robot,
    example_robot_data_dir,
    load_robot,
)

ROBOT_DATA = example_robot_data_dir()
needs_robots = pytest.mark.skipif(ROBOT_DATA is None, reason="example-robot-data not installed "
                                                             "(pip install -e '.[robots]')")


def robot(relative: str):
    return load_robot(ROBOT_DATA / relative, {"example-robot-data": ROBOT_DATA})


def reachable_targets(loaded, frames, seed: int, fraction: float = 0.6):
    """The frames' positions at one seeded configuration in the middle `fraction` of the ranges
    of the joints that move them (so the targets are reachable together)."""
    plant = loaded.plant
    joints = CommandedJoints.of(plant, default_joints(plant, [plant.GetFrameByName(f) for f in frames],
                                                      loaded.couplers), loaded.couplers)
    lo, hi = joints.lower_limits(), joints.upper_limits()
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    mid, half = (lo + hi) / 2, fraction * (hi - lo) / 2
    q_c = np.random.default_rng(seed).uniform(mid - half, mid + half)
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    joints.full_positions(q, q_c)
    plant.SetPositions(context, q)
    return [ReachTask(f, tuple(plant.GetFrameByName(f).CalcPoseInWorld(context).translation()))
            for f in frames]


def test_fixed_mimics_and_absent_transmissions_are_dropped_and_errors_name_the_file(tmp_path):
    urdf = """<robot name="r">
      <link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="fixed"><parent link="b"/><child link="c"/>
        <mimic joint="j1" multiplier="1"/></joint>
      <transmission name="t"><joint name="absent"/></transmission>
    </robot>"""
    text = drop_fixed_mimics(urdf)
    assert "<mimic" not in text and "<transmission" not in text and 'name="j1"' in text
    kept = urdf.replace('type="fixed"', 'type="revolute"').replace(
        '<transmission name="t"><joint name="absent"/></transmission>', "")
    assert drop_fixed_mimics(kept) == kept  # a mimic between moving joints is kept, text untouched
    path = tmp_path / "r.urdf"
    path.write_text(urdf)
    assert load_robot(path).plant.num_positions() == 1
    broken = tmp_path / "broken.urdf"
    broken.write_text(urdf.replace('<child link="b"/>', '<child link="nowhere"/>'))
    with pytest.raises(RobotModelError, match="broken.urdf") as error:
        load_robot(broken)
    assert "<literal-string>" not in str(error.value)


@needs_robots
@pytest.mark.parametrize("model", ["talos_left_arm", "talos_reduced"])
def test_talos_models_load(model):
    loaded = robot(f"robots/talos_data/robots/{model}.urdf")
    assert loaded.plant.num_positions() >= 7


@needs_robots
def test_so100_reaches_with_the_default_law_conditioning_its_translational_kappa():
    """Five joints move the SO-100's gripper: φ_kc ascends κ_m of its 3 × 5 translational
    Jacobian (its gradient matches central differences), and reach says so."""
    loaded = robot("robots/so_arm_description/urdf/so100.urdf")
    plant = loaded.plant
    frame = plant.GetFrameByName("gripper")
    joints = CommandedJoints.of(plant, default_joints(plant, [frame]))
    kc = ManipulabilityController(plant, joints, [frame])
    assert kc.measured_rows == ["translational"] and "translational" in kc.notes[0]
    context = plant.CreateDefaultContext()
    q_c = (joints.lower_limits() + joints.upper_limits()) / 2 + 0.2
    q = plant.GetPositions(context)

    def at(q_commanded):
        joints.full_positions(q, q_commanded)
        plant.SetPositions(context, q)
        return context

    gradient = kc.compute_task(at(q_c)).jacobian[0]
    central = [(kc.frame_manipulability(at(q_c + h))[0] - kc.frame_manipulability(at(q_c - h))[0]) / 2e-6
               for h in 1e-6 * np.eye(len(q_c))]
    np.testing.assert_allclose(gradient, central, rtol=1e-5, atol=1e-9)
    assert np.abs(gradient).max() > 1e-4
    out = run_reach(build_reach(loaded, reachable_targets(loaded, ["gripper"], seed=0)))
    assert out["law"] == "rom <| kc <| pos" and out["converged"]
    assert any("translational" in note for note in out["notes"])
    assert out["mom"][-1] > 0


@needs_robots
def test_pr2_reaches_with_both_wrists():
    """Both wrists share the torso lift (13 mm/s): held at its speed limit, it no longer slows
    both arms to its own speed, and reachable targets converge."""
    loaded = robot("robots/pr2_description/urdf/pr2.urdf")
    tasks = reachable_targets(loaded, ["l_wrist_roll_link", "r_wrist_roll_link"], seed=0)
    out = run_reach(build_reach(loaded, tasks))
    assert out["converged"], [t["error_m"] for t in out["tasks"]]


@needs_robots
def test_the_qp_composer_converges_on_tiago_dual_where_the_nullspace_composer_does():
    """Both arms of Tiago-dual under the default law: φ_kc's level keeps its direction at the
    speed bounds (it reversed every tick there, 2.4 mm short, before)."""
    loaded = robot("robots/tiago_description/robots/tiago_dual.urdf")
    tasks = [ReachTask("arm_left_tool_link", (0.5, 0.3, 0.9)),
             ReachTask("arm_right_tool_link", (0.5, -0.3, 0.9))]
    for composer in ("nullspace", "qp"):
        out = run_reach(build_reach(loaded, tasks, config=ReachConfig(composer=composer)))
        assert out["converged"], (composer, [t["error_m"] for t in out["tasks"]])


def test_a_joint_at_its_speed_limit_is_held_and_the_others_make_up_the_rest():
    """One slow joint: plain priority saturation scales the whole command to it; the clamped
    solve holds it at its limit and meets the task with the others."""
    J = np.array([[1.0, 1.0, 1.0]])
    e = np.array([3.0])
    v_max = np.array([0.1, 10.0, 10.0])
    wide = np.full(3, 10.0)
    scaled = prioritized_solve([(J, e)], v_max).velocity
    np.testing.assert_allclose(scaled, 0.1)  # the whole command scaled to the slow joint's limit
    clamped = limit_clamped_solve([(J, e), (np.eye(3)[:1], np.zeros(1))], np.zeros(3), -wide, wide,
                                  0.01, v_max)
    np.testing.assert_allclose(J @ clamped.velocity, e, rtol=1e-12)
    assert clamped.velocity[0] == pytest.approx(0.1) and np.all(np.abs(clamped.velocity) <= v_max)
    assert clamped.clamped.tolist() == [True, False, False]


def test_a_failed_qp_level_is_one_line_naming_the_level_and_the_time(monkeypatch):
    import dexter_drake.control.composers.hierarchical as hierarchical

    composer = HierarchicalQPComposer(2, ["bounds", "task"], level_names=["box", "pos"])
    context = composer.CreateDefaultContext()
    context.SetTime(0.38)
    composer.GetInputPort("bounds_0").FixValue(context, Bounds(np.eye(2), -np.ones(2), np.ones(2)))
    composer.GetInputPort("jacobian_1").FixValue(context, np.array([[1.0, 1.0]]))
    composer.GetInputPort("error_1").FixValue(context, np.array([5.0]))  # beyond the box: a QP
    monkeypatch.setattr(hierarchical.daqp, "solve", lambda *a, **k: (np.zeros(2), 0.0, -1, {}))
    with pytest.raises(QPFailedError, match=r"level 'pos' at t = 0\.380 s \(DAQP exit flag -1") as e:
        composer.GetOutputPort("velocity").Eval(context)
    assert "\n" not in str(e.value)


@needs_robots
def test_a_composer_wired_by_hand_damps_each_level_as_its_primitive_says():
    """rom ◁ kc ◁ pos on the Panda wired to a `NullspaceComposer` with no damping given: the
    potential fields get damping 1 and φ_pos its own, as `add_law` would give them."""
    path, packages, _ = example_robot("panda")
    loaded = load_robot(path, packages)
    plant = loaded.plant
    frame = plant.GetFrameByName("panda_hand_tcp")
    joints = CommandedJoints.of(plant, [f"panda_joint{i}" for i in range(1, 8)])
    builder = DiagramBuilder()
    pos = builder.AddSystem(PositionController(plant, joints, [PointTarget(frame)]))
    pos.lm_damping = 0.0625
    kc = builder.AddSystem(ManipulabilityController(plant, joints, [frame]))
    rom = builder.AddSystem(RangeOfMotionController(plant, joints))
    levels = [pos, kc, rom]  # most superior first
    composer = builder.AddSystem(NullspaceComposer(len(joints), 3))
    for k, p in enumerate(levels):
        builder.Connect(p.GetOutputPort("jacobian"), composer.GetInputPort(f"jacobian_{k}"))
        builder.Connect(p.GetOutputPort("error"), composer.GetInputPort(f"error_{k}"))
    for name in ("state", "reference"):
        builder.ExportInput(pos.GetInputPort(name), f"pos_{name}")
    builder.ExportInput(kc.GetInputPort("state"), "kc_state")
    builder.ExportInput(rom.GetInputPort("state"), "rom_state")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    x = np.zeros(plant.num_multibody_states())
    x[joints.q] = (joints.lower_limits() + joints.upper_limits()) / 2 + 0.3
    for name in ("pos_state", "kc_state", "rom_state"):
        diagram.GetInputPort(name).FixValue(context, x)
    diagram.GetInputPort("pos_reference").FixValue(context, [RigidTransform([0.4, 0.2, 0.5])])
    velocity = composer.GetOutputPort("velocity").Eval(composer.GetMyContextFromRoot(context))
    tasks = [(p.GetOutputPort("jacobian").Eval(p.GetMyContextFromRoot(context)),
              p.GetOutputPort("error").Eval(p.GetMyContextFromRoot(context))) for p in levels]
    plain = [(np.asarray(J), e) for J, e in tasks]
    expected = prioritized_solve(plain, damping=[1e-3, 1.0, 1.0], lm_damping=[0.0625, 0.0, 0.0]).velocity
    np.testing.assert_array_equal(velocity, expected)
    alike = prioritized_solve(plain, damping=1e-3).velocity  # what the old default gave
    assert not np.allclose(velocity, alike)
