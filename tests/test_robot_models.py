"""robots.loading: any URDF into a welded plant, meshes Drake cannot use converted or dropped."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from pydrake.geometry import SceneGraph

from dexter_drake.robots.loading import RobotModelError, load_robot, read_stl

TRIANGLES = np.array([[[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], [[0, 0, 0], [0, 0.1, 0], [0, 0, 0.1]],
                      [[0, 0, 0], [0, 0, 0.1], [0.1, 0, 0]], [[0.1, 0, 0], [0, 0, 0.1], [0, 0.1, 0]]])

URDF = """<robot name="arm">
  <link name="base"><visual><geometry><mesh filename="base.dae"/></geometry></visual></link>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="arm.dae"/></geometry></visual>
    <collision><geometry><mesh filename="arm.stl"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def binary_stl(triangles) -> bytes:
    body = b"".join(struct.pack("<3f", 0, 0, 0) + struct.pack("<9f", *t.ravel()) + b"\0\0"
                    for t in triangles)
    return b"solid but binary".ljust(80, b"\0") + struct.pack("<I", len(triangles)) + body


def ascii_stl(triangles) -> bytes:
    facets = "".join("facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in t)
                     + "endloop\nendfacet\n" for t in triangles)
    return f"solid s\n{facets}endsolid s\n".encode()


def test_read_stl_binary_and_ascii():
    np.testing.assert_allclose(read_stl(binary_stl(TRIANGLES)), TRIANGLES, atol=1e-7)
    np.testing.assert_allclose(read_stl(ascii_stl(TRIANGLES)), TRIANGLES)
    with pytest.raises(RobotModelError):
        read_stl(b"solid nothing\nendsolid\n")


def test_load_robot_welds_the_root_converts_stl_and_drops_dae(tmp_path):
    (tmp_path / "arm.stl").write_bytes(binary_stl(TRIANGLES))
    (tmp_path / "arm.urdf").write_text(URDF)
    robot = load_robot(tmp_path / "arm.urdf", scene_graph=SceneGraph())
    plant = robot.plant
    assert plant.num_positions() == 1  # the root welded: no floating base
    assert robot.dropped_meshes == 2  # both .dae visuals
    arm = plant.GetBodyByName("arm")
    assert len(plant.GetCollisionGeometriesForBody(arm)) == 1  # the .stl, as an .obj
    assert len(plant.GetVisualGeometriesForBody(arm)) == 1  # its collision shape, drawn
    assert robot.skeleton_bodies == ["base"]  # nothing left to draw it with
    with pytest.raises(RobotModelError, match="not found"):
        load_robot(tmp_path / "missing.urdf")
    (tmp_path / "bad.urdf").write_text("<robot")
    with pytest.raises(RobotModelError, match="not XML"):
        load_robot(tmp_path / "bad.urdf")
