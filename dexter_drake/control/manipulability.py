"""φ_kc, the kinematic conditioning controller: ascend the measure of manipulability (Eqs. 2, 4).

κ_m = sqrt(det(J Jᵀ)) (Yoshikawa) of each end frame's 6 × n spatial Jacobian w.r.t. the commanded
joints that move it (root to tip; the other commanded joints' columns are zero and do not change
κ_m). With several frames the objective is their mean κ_m — the paper's bimanual objective
(Sec. VI-B) generalised. The gradient comes in closed form from J's columns (the chain's
kinematic Hessian contracted analytically: no AutoDiff, no finite differences, no n × 6 × n
tensor; κ_m and its gradient in one compiled call, `conditioning.manipulability_and_gradient`); it
holds for revolute and prismatic joints alike (a prismatic column is [0; a], for which
the Hessian's two cases, `dexter_drake.control.conditioning.revolute_chain_hessian`, still hold).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame

from dexter_drake.control.conditioning import manipulability, manipulability_and_gradient
from dexter_drake.control.kinematics import ChainKinematics
from dexter_drake.control.primitive import PotentialField, Task, potential_task


class ManipulabilityController(PotentialField):
    """φ_kc: a 1 × n potential task ascending the mean κ_m of `frames` (Eq. 4).

    frames: the end frames (e.g. one flange, or both of a bimanual robot); each must be moved by
    at least six commanded joints (κ_m of a 6 × k Jacobian with k < 6 is identically 0). gain α
    sets e = α‖∇κ‖² (so J⁺e = α∇κ).

    .. pydrake_system::

        name: ManipulabilityController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value
    """

    def __init__(self, plant: MultibodyPlant, joints, frames: Sequence[Frame], gain: float = 5.0,
                 name: str = "kc"):
        super().__init__(plant, joints, name)
        if not frames:
            raise ValueError("φ_kc needs at least one frame")
        self.gain = gain
        self.frames = list(frames)
        self._chains, self._columns = [], []
        for frame in self.frames:
            followers = self.joints.followers_moving(frame)
            if followers:
                raise ValueError(f"φ_kc: frame '{frame.name()}' is moved by mimic joint(s) "
                                 f"{', '.join(j.name() for j in followers)}; κ_m's closed-form "
                                 "gradient takes a chain of independent joints")
            chain, columns = self.joints.chain_to(frame)
            if len(chain) < 6:
                raise ValueError(
                    f"φ_kc: only {len(chain)} commanded joints move frame '{frame.name()}'; κ_m of its "
                    "6 × n spatial Jacobian is identically 0 below n = 6")
            self._chains.append(ChainKinematics(plant, frame, chain))
            self._columns.append(columns)

    def frame_manipulability(self, plant_context) -> list[float]:
        """κ_m of each frame, in the order of `frames`."""
        return [manipulability(c.jacobian(plant_context)) for c in self._chains]

    arm_manipulability = frame_manipulability

    def compute_task(self, plant_context) -> Task:
        gradient = np.zeros(self.num_joints)
        values = []
        for chain, columns in zip(self._chains, self._columns, strict=True):
            value, frame_gradient = manipulability_and_gradient(chain.jacobian(plant_context))
            values.append(value)
            gradient[columns] += frame_gradient
        k = len(self._chains)
        return potential_task(gradient / k, self.gain, ascend=True, value=sum(values) / k)
