"""Where Dexter's palms meet the box: the paddle grasp's contact faces and the palms' targets.

The targets put both ``palm_surface`` frames `STANDOFF` outside the box's ±y faces (in the box's
frame, so a yawed box is met square), palms facing the box, and the contact faces' centroid
(`contact_centre_P`) on the face's centre — or up to `arm_reach.RAISE_MAX` above it where a wrist
would otherwise lie beyond the arm's reach (`grasp_targets`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from dexter_drake.dexter.arm_reach import REACH_MARGIN, ArmReach, GraspHeight, arm_reach_of, grasp_height

STANDOFF = 0.012  # m, palm_surface outside the face: knuckles (5.4 mm proud) + 6.6 mm clearance


# What touches the box in the paddle grasp: F1's and F2's proximal links, F3's knuckle on the palm.
CONTACT_GEOMETRIES = (("f1_prox_link", "collision"), ("f2_prox_link", "collision"),
                      ("palm", "f3_knuckle_collision"))


def box_half_extents(station) -> np.ndarray:
    """Half the box's size (x, y, z) from its collision geometry in the plant (m)."""
    inspector = station.scene_graph.model_inspector()
    (geometry,) = station.plant.GetCollisionGeometriesForBody(station.box)
    shape = inspector.GetShape(geometry)
    return 0.5 * np.array([shape.width(), shape.depth(), shape.height()])


def contact_centre_P(station, side: str = "left") -> np.ndarray:
    """p_PC: the area centroid of the paddle grasp's contact faces (`CONTACT_GEOMETRIES`' faces
    toward the object, spread 0) in the hand's ``palm_surface`` frame P, z = 0 (m)."""
    plant = station.plant
    inspector = station.scene_graph.model_inspector()
    instance = station.indices.hand(side)
    context = plant.CreateDefaultContext()
    P = plant.GetFrameByName("palm_surface", instance)
    weighted, total = np.zeros(3), 0.0
    for body_name, geometry_name in CONTACT_GEOMETRIES:
        body = plant.GetBodyByName(body_name, instance)
        X_PB = plant.CalcRelativeTransform(context, P, body.body_frame())
        (geometry,) = [g for g in plant.GetCollisionGeometriesForBody(body)
                       if inspector.GetName(g).split("::")[-1] == geometry_name]
        X_PG = X_PB @ inspector.GetPoseInFrame(geometry)
        if abs(X_PG.rotation().matrix()[2, 2]) < 1 - 1e-9:
            raise ValueError(f"{body_name}'s {geometry_name} is not parallel to the palm")
        shape = inspector.GetShape(geometry)
        area = shape.width() * shape.depth()
        weighted += area * X_PG.translation()
        total += area
    p_PC = weighted / total
    p_PC[2] = 0.0
    return p_PC


def palm_targets(X_WB: RigidTransform, half: np.ndarray, p_PC: np.ndarray | None = None,
                 raise_m: float = 0.0) -> list[RigidTransform]:
    """X_WT of the left and right palm_surface: `STANDOFF` outside the box's +y and −y faces, with
    the point p_PC of each palm (`contact_centre_P`; None: the palm's origin) on the face's centre,
    or `raise_m` above it (`arm_reach.grasp_height`).

    Only the box's yaw is used (it rests on the table). The left palm's z (approach) is −y_B, its
    x is −z_W; the right palm's z is +y_B, its x +z_W — both hands' y then point along +x_B.
    """
    yaw = math.atan2(X_WB.rotation().matrix()[1, 0], X_WB.rotation().matrix()[0, 0])
    R_WB = RotationMatrix.MakeZRotation(yaw)
    x_B, y_B = R_WB.matrix()[:, 0], R_WB.matrix()[:, 1]
    z_W = np.array([0.0, 0.0, 1.0])
    p_WB = X_WB.translation() + raise_m * z_W
    offset = (half[1] + STANDOFF) * y_B
    left = RotationMatrix(np.column_stack([-z_W, x_B, -y_B]))
    right = RotationMatrix(np.column_stack([z_W, x_B, y_B]))
    p_PC = np.zeros(3) if p_PC is None else np.asarray(p_PC, dtype=float)
    # p_WP = p_WFace − R_WP p_PC: the contact centre C, not the palm's origin, meets the face.
    return [RigidTransform(left, p_WB + offset - left @ p_PC),
            RigidTransform(right, p_WB - offset - right @ p_PC)]


def grasp_geometry(station) -> tuple[ArmReach, np.ndarray, np.ndarray]:
    """What `grasp_targets` needs from the station's models: the arms' reach, the box's half size
    and the palms' contact centre p_PC."""
    return (arm_reach_of(station.plant, station.indices), box_half_extents(station),
            contact_centre_P(station))


def grasp_targets(X_WB: RigidTransform, station, geometry=None, margin: float = REACH_MARGIN
                  ) -> GraspHeight:
    """The palms' targets on the box at X_WB at the lowest height on its faces that both arms
    reach with `margin` to spare (`arm_reach.grasp_height`); `geometry`: `grasp_geometry(station)`
    when already computed."""
    reach, half, p_PC = geometry if geometry is not None else grasp_geometry(station)
    return grasp_height(lambda h: palm_targets(X_WB, half, p_PC, h), reach, margin)
