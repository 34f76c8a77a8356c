"""φ_track, gaze: keep a feature centred between the two cameras' optical axes (head joints only).

Not one of the paper's named primitives: Dexter's head follows what it inspects, and the measure
of localizability cannot do it — MoL hardly depends on where in the image the feature is (an image
angle's sensitivity to the feature's position is 1/range whatever the bearing), so φ_vc would let
the object leave the view. The task is the mean image angles of the feature F,
ū = (u_L + u_R)/2 and v̄ = (v_L + v_R)/2 with u = atan2(x_C, z_C), v = atan2(y_C, z_C), driven to
zero: J = ∂(ū, v̄)/∂q over the joints it may move (`subset`, e.g. a head's pan and tilt; 2 × n,
zero elsewhere), e = −k·(ū, v̄). With only head joints, as a superior level it takes nothing
from the arms. `cameras` picks
the views to centre in: both (the mean), or one — at half a metre the parallax of a 0.24 m
baseline puts a centred feature 200 px off-centre in each image, so an inspection that reads the
left image centres the feature in the left one.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.errors import ControlError
from dexter_drake.control.primitives.primitive import Primitive, Task


class GazeController(Primitive):
    """φ_track on the feature point F fixed in `feature_frame` at p_BF.

    .. pydrake_system::

        name: GazeController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 2 × n ndarray, ∂(ū, v̄)/∂q (zero outside `subset`) (n the
          commanded joints).
        - ``error`` (output): abstract, an ndarray of 2, −k·(ū, v̄), rad/s.
        - ``value`` (output): vector of 1, ‖(ū, v̄)‖, rad.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        feature_frame: B, the frame the feature is fixed in.
        p_BF: The feature's position in B (3,), m.
        cameras: The camera frames (Drake's convention: +z forward), one or more.
        subset: The commanded joints that may move (Joint objects or names; default all).
        gain: k, 1/s.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: No camera, a joint of `subset` not commanded, or a bad joint
            (`CommandedJoints.of`).
    """

    default_name = "track"

    def __init__(self, plant: MultibodyPlant, joints, feature_frame, p_BF, cameras, *, subset=None,
                 gain: float = 3.0, name: str | None = None):
        super().__init__(plant, joints, name=name)
        self.gain = gain
        self.cameras = list(cameras)
        if not self.cameras:
            raise ControlError("φ_track needs at least one camera frame")
        self.head_columns = self.joints.mask(subset)
        self.set_feature(feature_frame, p_BF)

    def set_feature(self, feature_frame, p_BF) -> None:
        """Attach the feature to another frame (e.g. when the hand grasps the object).

        Args:
            feature_frame: B, the frame the feature is fixed in.
            p_BF: The feature's position in B (3,), m.
        """
        self.feature_frame = feature_frame
        self.p_BF = np.asarray(p_BF, dtype=float).copy()
        self.forget()

    def image_angles(self, plant_context) -> np.ndarray:
        """(ū, v̄): the feature's mean image angles over the cameras.

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            (ū, v̄) (2,), rad.
        """
        angles = np.zeros(2)
        for C in self.cameras:
            x, y, z = self.plant.CalcPointsPositions(plant_context, self.feature_frame,
                                                     self.p_BF[:, None], C)[:, 0]
            angles += [np.arctan2(x, z), np.arctan2(y, z)]
        return angles / len(self.cameras)

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: J = ∂(ū, v̄)/∂q, e = −k·(ū, v̄).

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is ‖(ū, v̄)‖, rad.
        """
        J = np.zeros((2, self.num_joints))
        angles = np.zeros(2)
        for C in self.cameras:
            x, y, z = self.plant.CalcPointsPositions(plant_context, self.feature_frame,
                                                     self.p_BF[:, None], C)[:, 0]
            angles += [np.arctan2(x, z), np.arctan2(y, z)]
            J_CF = self.commanded_columns(self.plant.CalcJacobianTranslationalVelocity(
                plant_context, JacobianWrtVariable.kV, self.feature_frame, self.p_BF[:, None], C, C))
            du = np.array([z, 0.0, -x]) / (x * x + z * z)
            dv = np.array([0.0, z, -y]) / (y * y + z * z)
            J += np.vstack([du @ J_CF, dv @ J_CF])
        J /= len(self.cameras)
        angles /= len(self.cameras)
        J[:, ~self.head_columns] = 0.0
        return Task(J, -self.gain * angles, value=float(np.linalg.norm(angles)))
