"""The WAM's reach, the grasp height on the face, and the workspace it leaves (arm_reach.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from dexter_drake.dexter.arm_reach import RAISE_MAX
from dexter_drake.dexter.grasp_geometry import CONTACT_GEOMETRIES, grasp_targets
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.workspace import REQUIRED, WORKSPACE, grasp_height_at


@pytest.fixture(scope="module")
def station():
    return build_station(Scenario())


def test_the_reach_is_the_wam_links_with_the_elbow_straightened():
    height = grasp_height_at(0.65, 0.0, 0.0)
    assert height.radius == pytest.approx(math.hypot(0.55, 0.045) + math.hypot(0.30, 0.045), abs=1e-4)
    assert height.reachable and height.raise_m == 0.0  # the middle of the table: the face's centre
    assert max(height.wrist_distances.values()) < 0.80


def test_a_far_yawed_box_is_grasped_higher_on_its_face_or_refused_with_numbers():
    raised = grasp_height_at(0.669, -0.046, -0.321)  # a measured sweep's trial 0: the reach failed
    assert raised.reachable and 0.0 < raised.raise_m <= RAISE_MAX
    assert max(raised.wrist_distances.values()) <= raised.radius
    assert grasp_height_at(0.669, -0.046, -0.321).raise_m == raised.raise_m  # deterministic
    out = grasp_height_at(0.712, 0.002, 0.333)
    assert not out.reachable and out.raise_m == pytest.approx(RAISE_MAX)
    reason = out.failure()
    assert reason.startswith("out of reach: the right wrist would be 0.8") and "at most 0.852 m" in reason
    assert "the WAM reaches 0.855 m" in reason
    assert REQUIRED.contains(0.712, 0.002, 0.333) and not WORKSPACE.contains(0.712, 0.002, 0.333)
    assert WORKSPACE.contains(0.669, -0.046, -0.321)


def test_the_raised_footprint_stays_on_the_face(station):
    """At the highest grasp every contact face of both hands lies 10 mm or more inside the box's
    0.20 m face, and the two footprints' centres are level (no gravity moment about the squeeze)."""
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    X_WB = RigidTransform(RotationMatrix.MakeZRotation(0.3), [0.70, 0.05, 0.80])
    height = None
    for x in np.linspace(0.70, 0.75, 51):  # find a pose that needs the highest grasp
        X_WB = RigidTransform(RotationMatrix.MakeZRotation(0.3), [x, 0.05, 0.80])
        height = grasp_targets(X_WB, station)
        if height.raise_m == pytest.approx(RAISE_MAX):
            break
    assert height.raise_m == pytest.approx(RAISE_MAX)
    context = plant.CreateDefaultContext()
    top = X_WB.translation()[2] + 0.10
    for side, X_WP in zip(("left", "right"), height.targets, strict=True):
        instance = station.indices.hand(side)
        P = plant.GetFrameByName("palm_surface", instance)
        for body_name, geometry_name in CONTACT_GEOMETRIES:
            body = plant.GetBodyByName(body_name, instance)
            (geometry,) = [g for g in plant.GetCollisionGeometriesForBody(body)
                           if inspector.GetName(g).split("::")[-1] == geometry_name]
            X_PB = plant.CalcRelativeTransform(context, P, body.body_frame())
            X_PG = X_PB @ inspector.GetPoseInFrame(geometry)
            shape = inspector.GetShape(geometry)
            half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
            corners = [X_WP @ X_PG @ (half * (2 * np.array(index) - 1)) for index in np.ndindex(2, 2, 2)]
            assert max(c[2] for c in corners) <= top - 0.010, (side, body_name)
    assert height.targets[0].translation()[2] == pytest.approx(height.targets[1].translation()[2])


def test_fig5_poses_need_no_raise_so_fig5_is_the_paper_grasp():
    from dexter_drake.phases.grasp import fig5_poses

    assert all(grasp_height_at(x, y, yaw).raise_m == 0.0 for _, x, y, yaw in fig5_poses(30, 0))
