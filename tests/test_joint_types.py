"""Every 1-DOF joint a URDF declares: continuous (unbounded) revolute joints and prismatic joints.

The models are written here (robots the rest of the tests never see); all runs are kinematic
(`dexter_drake.control.loop.reach`, T = 10 ms), a few seconds each.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform

from dexter_drake.control import CommandedJoints, PositionController, RangeOfMotionController
from dexter_drake.control.composers.joint_limited import limit_clamped_solve
from dexter_drake.control.fields.range_of_motion import rom_gradient, rom_potential
from dexter_drake.control.loop.reach import ReachConfig, ReachTask, build_reach, mid_range, run_reach
from dexter_drake.control.primitives.position import PointTarget
from dexter_drake.robots.loading import load_robot

INERTIA = ('<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
           'ixy="0" ixz="0" iyz="0"/></inertial>')


def chain_urdf(name: str, joints) -> str:
    """A serial chain: joints = [(type, axis, xyz of the joint in its parent, (lo, hi) or None)]."""
    links = [f'<link name="link0">{INERTIA}</link>']
    body = []
    for k, (kind, axis, xyz, limits) in enumerate(joints, start=1):
        links.append(f'<link name="link{k}">{INERTIA}</link>')
        limit = "" if limits is None else (f'<limit lower="{limits[0]}" upper="{limits[1]}" '
                                           'effort="100" velocity="2"/>')
        body.append(f'<joint name="j{k}" type="{kind}"><parent link="link{k - 1}"/>'
                    f'<child link="link{k}"/><origin xyz="{xyz}"/><axis xyz="{axis}"/>{limit}</joint>')
    tip = len(joints)
    links.append(f'<link name="tool">{INERTIA}</link>')
    body.append(f'<joint name="tool_joint" type="fixed"><parent link="link{tip}"/><child link="tool"/>'
                '<origin xyz="0 0 0.1"/></joint>')
    return f'<robot name="{name}">{"".join(links)}{"".join(body)}</robot>'


# A 7-joint arm whose forearm roll (j5) and wrist roll (j7) are continuous: no limits at all.
ARM = [("revolute", "0 0 1", "0 0 0.1", (-2.8, 2.8)), ("revolute", "0 1 0", "0 0 0.2", (-1.7, 1.7)),
       ("revolute", "0 0 1", "0 0 0.3", (-2.8, 2.8)), ("revolute", "0 1 0", "0 0 0.05", (-2.9, 0.1)),
       ("continuous", "0 0 1", "0 0 0.3", None), ("revolute", "0 1 0", "0 0 0.05", (-1.5, 2.5)),
       ("continuous", "0 0 1", "0 0 0.1", None)]
# A prismatic base slide (x) and lift (z) under a 3-joint planar-ish arm.
SLIDER = [("prismatic", "1 0 0", "0 0 0.1", (-0.5, 0.5)), ("prismatic", "0 0 1", "0 0 0.1", (0.0, 0.4)),
          ("revolute", "0 0 1", "0 0 0.1", (-2.8, 2.8)), ("revolute", "0 1 0", "0 0 0.2", (-1.7, 1.7)),
          ("revolute", "0 1 0", "0 0 0.3", (-2.5, 2.5))]


@pytest.fixture
def model(tmp_path):
    def load(name, joints):
        path = tmp_path / f"{name}.urdf"
        path.write_text(chain_urdf(name, joints))
        return path
    return load


def targets(path, seed: int, count: int):
    """Tool positions at random configurations: bounded joints in the middle 60 %, continuous
    ones anywhere in [−π, π] (reachable by construction)."""
    robot = load_robot(path)
    plant = robot.plant
    joints = CommandedJoints.of(plant, [f"j{k}" for k in range(1, 8)])
    lo, hi = joints.lower_limits(), joints.upper_limits()
    bounded = np.isfinite(lo)
    mid = np.where(bounded, (np.where(bounded, lo, 0) + np.where(bounded, hi, 0)) / 2, 0.0)
    half = np.where(bounded, 0.6 * (np.where(bounded, hi, 0) - np.where(bounded, lo, 0)) / 2, np.pi)
    context = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool")
    out = []
    for q in np.random.default_rng(seed).uniform(mid - half, mid + half, (count, len(joints))):
        plant.SetPositions(context, q)
        out.append(tuple(tool.CalcPoseInWorld(context).translation()))
    return out


def test_continuous_joints_are_unbounded_and_centred_everywhere_in_rom(model):
    """Drake reads 'continuous' as ±inf limits; φ_rom weighs only the bounded joints (the
    continuous columns are 0 at any angle, their cosines out of c_rom), the bounded entries are
    those of the bounded joints alone bit for bit, and the clamp never holds an unbounded joint."""
    plant = load_robot(model("arm7", ARM)).plant
    joints = CommandedJoints.of(plant, [f"j{k}" for k in range(1, 8)])
    lo, hi = joints.lower_limits(), joints.upper_limits()
    bounded = np.isfinite(lo) & np.isfinite(hi)
    assert list(np.flatnonzero(~bounded)) == [4, 6] and np.all(np.isinf(lo[~bounded]))
    np.testing.assert_array_equal(mid_range(joints)[~bounded], 0.0)
    rom = RangeOfMotionController(plant, joints)
    context = plant.CreateDefaultContext()
    for q in np.random.default_rng(1).uniform(-7.0, 7.0, (5, 7)):
        q[bounded] = np.clip(q[bounded], lo[bounded], hi[bounded])
        plant.SetPositions(context, q)
        task = rom.compute_task(context)
        np.testing.assert_array_equal(task.jacobian[0, ~bounded], 0.0)
        np.testing.assert_array_equal(task.jacobian[0, bounded],
                                      rom_gradient(q[bounded], lo[bounded], hi[bounded]))
        assert task.value == rom_potential(q[bounded], lo[bounded], hi[bounded])
        assert rom_potential(q, lo, hi) == task.value
    big = np.zeros(7)
    big[4] = big[6] = 1e3  # 1000 rad on the rolls: still centred, still never clamped
    assert rom_potential(big, lo, hi) == rom_potential(np.zeros(7), lo, hi)
    assert rom_potential(mid_range(joints), lo, hi) == -5.0  # five bounded joints, all centred
    J = np.eye(7)[[4]]
    clamped = limit_clamped_solve([(J, np.array([50.0]))], big, lo, hi, period=0.01)
    assert not clamped.clamped.any() and clamped.velocity[4] == pytest.approx(50.0)


def test_reach_with_the_default_law_converges_with_continuous_joints(model):
    """`reach` with rom ◁ kc ◁ pos from mid-range (0 on the rolls) converges below 1 mm on every
    reachable target, the bounded joints inside their limits; κ_m at the end beside pos alone's."""
    path = model("arm7", ARM)
    for target in targets(path, seed=4, count=4):
        tasks = [ReachTask("tool", target)]
        data = run_reach(build_reach(load_robot(path), tasks, config=ReachConfig(duration=6.0)))
        assert data["law"] == "rom <| kc <| pos"
        assert data["converged"] and data["tasks"][0]["error_m"] < 1e-3, data["tasks"][0]["error_m"]
        assert data["min_limit_margin_rad"] >= 0
        alone = run_reach(build_reach(load_robot(path), tasks, "pos", config=ReachConfig(duration=6.0)))
        assert data["mom"][-1] >= alone["mom"][-1]


def test_prismatic_joints_in_pos_and_rom(model):
    """Prismatic columns: φ_pos's Jacobian (m/m) and φ_rom's gradient match central differences,
    and rom ◁ pos reaches a target that needs the slide."""
    path = model("slider", SLIDER)
    plant = load_robot(path).plant
    names = [f"j{k}" for k in range(1, 6)]
    joints = CommandedJoints.of(plant, names)
    tool = plant.GetFrameByName("tool")
    pos = PositionController(plant, joints, [PointTarget(tool)])
    rom = RangeOfMotionController(plant, joints)
    context = plant.CreateDefaultContext()
    q0 = np.array([0.2, 0.1, 0.4, 0.5, -0.6])
    plant.SetPositions(context, q0)
    pos.set_references([RigidTransform()])
    J = pos.compute_task(context).jacobian
    g = rom.compute_task(context).jacobian[0]
    h = 1e-6
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = h
        p, c = [], []
        for s in (1, -1):
            plant.SetPositions(context, q0 + s * dq)
            p.append(tool.CalcPoseInWorld(context).translation())
            c.append(rom.compute_task(context).value)
        np.testing.assert_allclose(J[:, k], (p[0] - p[1]) / (2 * h), atol=1e-8)
        assert g[k] == pytest.approx((c[0] - c[1]) / (2 * h), abs=1e-6)
    np.testing.assert_allclose(J[:, 0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(J[:, 1], [0, 0, 1], atol=1e-12)
    data = run_reach(build_reach(load_robot(path), [ReachTask("tool", (0.75, 0.0, 0.6))], "rom <| pos"))
    assert data["converged"] and data["tasks"][0]["error_m"] < 1e-3
    assert data["q_final"][0] > 0.1  # the slide moved: the arm alone reaches 0.7 m at most
