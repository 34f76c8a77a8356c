"""φ_orient: hold a frame's orientation in the world (a held object's, through the hand holding it).

Not one of the paper's named primitives. A barcode is read only while its label faces the
cameras, but nothing in φ_kc, φ_rom or φ_vc cares how the grasped box is turned (φ_vc ascends the
localizability of a point, which has no orientation), so under φ_cg and φ_R3 the box may roll out
of view of its own label. φ_orient keeps R_WF at its reference R_WT: J = J_ω of F (3 × n),
e = k·θ·a with θ·a the angle-axis of R_WT·R_WFᵀ. Its reference is the frame's orientation when
`hold_current` is called (at wrench closure, when the label still faces the robot upright).
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.controllers.position import orientation_error
from dexter_drake.controllers.primitive import Primitive, Task


class OrientationController(Primitive):
    """φ_orient on `frame` (e.g. the left palm, which carries the grasped box)."""

    def __init__(self, plant: MultibodyPlant, joints, frame, gain: float = 2.0,
                 name: str = "orient"):
        super().__init__(plant, joints, name)
        self.frame = frame
        self.gain = gain
        self.R_WT = RotationMatrix()

    def hold_current(self, plant_context) -> None:
        """Make the frame's current orientation the reference."""
        self.R_WT = self.plant.CalcRelativeTransform(plant_context, self.plant.world_frame(),
                                                     self.frame).rotation()
        self.forget()

    def compute_task(self, plant_context) -> Task:
        W = self.plant.world_frame()
        J_w = self.commanded_columns(self.plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, np.zeros(3), W, W))[:3]
        R_WF = self.plant.CalcRelativeTransform(plant_context, W, self.frame).rotation()
        error = orientation_error(self.R_WT, R_WF)
        return Task(J_w, self.gain * error, value=float(np.linalg.norm(error)))
