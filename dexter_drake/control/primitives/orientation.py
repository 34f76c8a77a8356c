"""φ_orient: hold a frame's orientation in the world (a held object's, through the hand holding it).

Not one of the paper's named primitives. A barcode is read only while its label faces the
cameras, but nothing in φ_kc, φ_rom or φ_vc cares how the grasped box is turned (φ_vc ascends the
localizability of a point, which has no orientation), so under φ_cg and φ_R3 the box may roll out
of view of its own label. φ_orient keeps R_WF at its reference R_WT: J = J_ω of F (3 × n),
e = k·θ·a with θ·a the angle-axis of R_WT·R_WFᵀ. Its reference is the frame's orientation when
`hold_current` is called (at wrench closure, when the label still faces the robot upright).

`face(normal_F, point_F, toward)` then turns that reference about the world's vertical, every
tick, so that a face of the held object (outward normal n_F through point p_F, fixed in F) looks
horizontally at the mean of the `toward` frames' origins (e.g. both cameras): a box grasped
yawed on the table is turned to show its label square to the eyes, while its tilt stays as
grasped (the label upright).

With `relative_to` = B, φ_orient holds R_BF (F's orientation in B) at R_BT instead: J is the
angular rows of Drake's Jacobian of F's spatial velocity measured and expressed in B, the error
θ·a of R_BT·R_BFᵀ in B (``orient[F/B]`` in a law; `face` applies to world references only).
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.primitives.position import orientation_error
from dexter_drake.control.primitives.primitive import Primitive, Task


class OrientationController(Primitive):
    """φ_orient on `frame` (e.g. the left palm, which carries the grasped box).

    .. pydrake_system::

        name: OrientationController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 3 × n ndarray, J_ω of F (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of 3, k·θ·a (rate-limited), rad/s.
        - ``value`` (output): vector of 1, the angle θ to the reference, rad.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        frame: F, the frame whose orientation is held.
        gain: k, 1/s.
        max_rate: The commanded turn's rate at most, rad/s.
        name: The system's name; default a unique name from `default_name`.
        relative_to: B, to hold R_BF instead of R_WF; None: the world.
    """

    default_name = "orient"

    def __init__(self, plant: MultibodyPlant, joints, frame, *, gain: float = 2.0,
                 max_rate: float = float("inf"), name: str | None = None, relative_to=None):
        super().__init__(plant, joints, name=name)
        self.frame = frame
        self.relative_to = relative_to  # B (a Frame), or None: the world
        self.gain = gain
        self.max_rate = max_rate  # rad/s: the commanded turn's rate at most
        self.R_WT = RotationMatrix()
        self._facing = None  # (n_F, p_F, frames): `face`

    def hold_current(self, plant_context) -> None:
        """Make the frame's current orientation the reference (and stop facing).

        Args:
            plant_context: A plant context at the configuration.
        """
        self.R_WT = self.plant.CalcRelativeTransform(plant_context, self.plant.world_frame(),
                                                     self.frame).rotation()
        self._facing = None
        self.forget()

    def face(self, normal_F, point_F, toward) -> None:
        """Turn the held reference about the vertical so that a face of F looks horizontally at the mean
        origin of the frames `toward`.

        Args:
            normal_F: The face's outward unit normal, in F.
            point_F: A point of the face, in F, m.
            toward: The frames to look at (e.g. both cameras).
        """
        self._facing = (np.asarray(normal_F, dtype=float), np.asarray(point_F, dtype=float),
                        list(toward))
        self.forget()

    def reference(self, plant_context, X_WF) -> RotationMatrix:
        """R_WT now: the held orientation, turned about the vertical when facing.

        Args:
            plant_context: A plant context at the configuration.
            X_WF: The frame's pose at `plant_context`.

        Returns:
            R_WT (R_BT for a relative reference, never turned).
        """
        if self._facing is None or self.relative_to is not None:
            return self.R_WT
        normal_F, point_F, toward = self._facing
        W = self.plant.world_frame()
        target = np.mean([self.plant.CalcRelativeTransform(plant_context, W, f).translation()
                          for f in toward], axis=0)
        n_W = self.R_WT @ normal_F  # the face's normal if F had its held orientation
        to_target = target - X_WF @ point_F
        turn = np.arctan2(to_target[1], to_target[0]) - np.arctan2(n_W[1], n_W[0])
        return RotationMatrix.MakeZRotation(float(np.angle(np.exp(1j * turn)))) @ self.R_WT

    @property
    def task_rows(self) -> int:
        """Three rows: the angular velocity of the frame."""
        return 3

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: J_ω of F and k·θ·a, its rate at most max_rate.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is the angle θ, rad.
        """
        W = self.plant.world_frame() if self.relative_to is None else self.relative_to
        J_w = self.commanded_columns(self.plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, np.zeros(3), W, W))[:3]
        X_WF = self.plant.CalcRelativeTransform(plant_context, W, self.frame)
        error = orientation_error(self.reference(plant_context, X_WF), X_WF.rotation())
        angle = float(np.linalg.norm(error))
        if self.gain * angle <= self.max_rate:
            return Task(J_w, self.gain * error, value=angle)
        return Task(J_w, (self.max_rate / angle) * error, value=angle)
