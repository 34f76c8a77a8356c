"""One of the head's cameras and one label quad, alone: the views that Table I and ρ* measure.

The camera C sits at the world origin looking along +x_W (x_C = −y_W, y_C = −z_W, z_C = +x_W) — as
the head's cameras look at the box — with the head's intrinsics, renderer and lights
(`dexter.cameras`); the label is posed fronto-parallel ahead of it, lit as on the box's
robot-facing side.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from dexter_drake.dexter.cameras import add_camera, area_average
from dexter_drake.dexter.labelled_box import X_BQ, label_mesh
from dexter_drake.perception.barcodes import Pattern

# The camera C at the world origin looking along +x_W (x_C = -y_W, y_C = -z_W, z_C = +x_W), as the
# head's cameras look at the box, so the label sits and is lit as on the box's robot-facing side.
R_WC = RotationMatrix(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))


X_WC = RigidTransform(R_WC, [0.0, 0.0, 0.0])


def _label_sdf(pattern: Pattern) -> str:
    """A free body carrying only the label quad (its inertia matters to no one: nothing moves)."""
    return f"""<?xml version="1.0"?>
<sdf version="1.9"><model name="label"><link name="label">
  <inertial><mass>0.01</mass><inertia><ixx>1e-5</ixx><iyy>1e-5</iyy><izz>1e-5</izz></inertia></inertial>
  <visual name="label"><geometry><mesh><uri>{label_mesh(pattern).as_uri()}</uri></mesh></geometry></visual>
</link></model></sdf>"""


class LabelCamera:
    """One camera at X_WC and one label quad whose pose is set per view (module docstring)."""

    def __init__(self, pattern: Pattern):
        builder = DiagramBuilder()
        self.plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        instance = Parser(self.plant).AddModelsFromString(_label_sdf(pattern), "sdf")[0]
        self.plant.Finalize()
        self.body = self.plant.GetBodyByName("label", instance)
        self.camera = add_camera(builder, scene_graph, scene_graph.world_frame_id(), X_WC, "camera")
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()

    def render(self, depth_m: float, lateral_m: float = 0.0) -> np.ndarray:
        """RGB image (H × W × 3 uint8) with the label fronto-parallel at `depth_m` ahead of the
        camera, shifted `lateral_m` along -y_W (the image's +u)."""
        X_WQ = RigidTransform(X_BQ.rotation(), [depth_m, -lateral_m, 0.0])
        self.plant.SetFreeBodyPose(self.plant.GetMyMutableContextFromRoot(self.context), self.body, X_WQ)
        image = self.camera.color_image_output_port().Eval(self.camera.GetMyContextFromRoot(self.context))
        return area_average(np.array(image.data[..., :3]))
