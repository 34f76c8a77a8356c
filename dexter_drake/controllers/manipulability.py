"""φ_kc, the kinematic conditioning controller: ascend the measure of manipulability (Eqs. 2, 4).

κ_m = sqrt(det(J Jᵀ)) of an arm's 6 × 7 flange Jacobian (Yoshikawa). The gradient comes in closed
form from J's columns (the revolute chain's kinematic Hessian contracted analytically: no AutoDiff,
no finite differences, no n × 6 × n tensor). With
both arms, the objective is the mean κ_m of the two — the paper's bimanual objective (Sec. VI-B).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from dexter_drake.conditioning import manipulability, manipulability_gradient_from_jacobian
from dexter_drake.controllers.primitive import PotentialField, Task, potential_task
from dexter_drake.kinematics import ChainKinematics
from dexter_drake.robot import ARM_JOINTS


def arm_chain(plant: MultibodyPlant, arm) -> ChainKinematics:
    """The WAM's flange w.r.t. j1..j7, measured in the world (κ_m does not depend on the frame)."""
    return ChainKinematics(
        plant, plant.GetFrameByName("flange", arm), [plant.GetJointByName(j, arm) for j in ARM_JOINTS]
    )


class ManipulabilityController(PotentialField):
    """φ_kc: a 1 × 16 potential task ascending κ_m of one arm, or the mean κ_m of both.

    arms: "left", "right" or "both". gain α sets e = α‖∇κ‖² (so J⁺e = α∇κ).
    """

    def __init__(self, plant: MultibodyPlant, arms: str = "both", gain: float = 5.0,
                 name: str = "kc"):
        super().__init__(plant, name)
        sides = {"both": ("left", "right"), "left": ("left",), "right": ("right",)}
        if arms not in sides:
            raise ValueError(f"arms must be 'left', 'right' or 'both', got {arms!r}")
        self.gain = gain
        self._chains = [arm_chain(plant, self.indices.arm(s)) for s in sides[arms]]
        commanded = list(self.indices.commanded_v)
        self._columns = [np.array([commanded.index(v) for v in c.velocity_indices])
                         for c in self._chains]

    def arm_manipulability(self, plant_context) -> list[float]:
        return [manipulability(c.jacobian(plant_context)) for c in self._chains]

    def compute_task(self, plant_context) -> Task:
        gradient = np.zeros(self.num_joints)
        values = []
        for chain, columns in zip(self._chains, self._columns, strict=True):
            J = chain.jacobian(plant_context)
            values.append(manipulability(J))
            gradient[columns] += manipulability_gradient_from_jacobian(J)
        k = len(self._chains)
        return potential_task(gradient / k, self.gain, ascend=True, value=sum(values) / k)
