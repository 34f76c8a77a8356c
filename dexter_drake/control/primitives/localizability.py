"""φ_vc, the visual conditioning controller: ascend the measure of localizability (Eqs. 3, 5).

MoL is read (docs/design.md) as the conditioning of the map G = ∂γ/∂r from the feature's
Cartesian position to the four image angles of the stereo pair, MoL = sqrt(det(Gᵀ G)) (it rises as
the feature comes closer, as Table I and Fig. 6 report). MoL is invariant to moving cameras and
feature together, so it is evaluated with the feature expressed in the head's camera bar frame H,
where the camera poses X_HC are constant: then

    ∂MoL/∂q = ∇_p MoL(p_HF) · J_HF,

with J_HF the Jacobian of the feature point F measured and expressed in H over the commanded
joints: the arm joints move F (the feature moves with the hand that holds it), the head joints
move H (the cameras move with the head). The paper's φ_vc is "dexterous": any subset of arm and
head joints may ascend the field (`joints`).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.localizability import localizability_3d, localizability_3d_and_gradient
from dexter_drake.control.primitives.primitive import PotentialField, Task, potential_task


class VisualConditioningController(PotentialField):
    """φ_vc: a 1 × n potential task ascending the MoL of a feature point F fixed in a frame B.

    .. pydrake_system::

        name: VisualConditioningController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 1 × n ndarray, ∂MoL/∂qᵀ (zero outside `subset`) (n the commanded
          joints).
        - ``error`` (output): abstract, an ndarray of 1, α‖∇MoL‖².
        - ``value`` (output): vector of 1, the MoL.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        feature_frame: B, the frame the feature is fixed in (e.g. the palm frame of the hand
            holding the box).
        p_BF: The feature's position in B (3,), m (e.g. the barcode centre).
        cameras: The stereo pair's camera frames (Drake's convention), two or more, fixed on one
            body, whose frame is H.
        subset: The commanded joints that may ascend the field (Joint objects or names; default
            all).
        gain: α, 1/s.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: Fewer than two cameras or cameras on different bodies, a joint of `subset` not
            commanded, or a bad joint (`CommandedJoints.of`).
    """

    default_name = "vc"

    def __init__(self, plant: MultibodyPlant, joints, feature_frame, p_BF, cameras, *, subset=None,
                 gain: float = 0.1, name: str | None = None):
        super().__init__(plant, joints, name=name)
        cameras = list(cameras)
        if len(cameras) < 2 or len({c.body().index() for c in cameras}) != 1:
            raise ControlError("φ_vc needs two or more camera frames fixed on one body (a stereo head)")
        self.H = cameras[0].body().body_frame()
        context = plant.CreateDefaultContext()
        self.camera_poses = []
        for camera in cameras:
            X_HC = plant.CalcRelativeTransform(context, self.H, camera)
            self.camera_poses.append((X_HC.rotation().matrix(), X_HC.translation()))
        self.set_feature(feature_frame, p_BF)
        self.mask = self.joints.mask(subset)
        self.gain = gain

    def set_feature(self, feature_frame, p_BF) -> None:
        """Attach the feature to another frame (e.g. when the hand grasps the object).

        Args:
            feature_frame: B, the frame the feature is fixed in.
            p_BF: The feature's position in B (3,), m.
        """
        self.feature_frame = feature_frame
        self.p_BF = np.asarray(p_BF, dtype=float).copy()
        self.forget()

    def feature_in_head(self, plant_context) -> np.ndarray:
        """p_HF, the feature in the camera bar's frame H.

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            p_HF (3,), m.
        """
        return self.plant.CalcPointsPositions(plant_context, self.feature_frame,
                                              self.p_BF[:, None], self.H)[:, 0]

    def localizability(self, plant_context) -> float:
        """The MoL of the feature (`localizability_3d` in H).

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            The MoL.
        """
        return localizability_3d(self.feature_in_head(plant_context), self.camera_poses)

    def compute_value(self, plant_context) -> float:
        """MoL alone (no Jacobian, no second derivatives): the task's value.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The MoL.
        """
        return self.localizability(plant_context)

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: J = ∇_p MoL(p_HF)·J_HF, e = α‖∇MoL‖².

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is the MoL.
        """
        p_HF = self.feature_in_head(plant_context)
        J_HF = self.commanded_columns(self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.feature_frame, self.p_BF[:, None],
            self.H, self.H))
        value, gradient_p = localizability_3d_and_gradient(p_HF, self.camera_poses)
        gradient = gradient_p @ J_HF
        gradient[~self.mask] = 0.0
        return potential_task(gradient, self.gain, ascend=True, value=value)
