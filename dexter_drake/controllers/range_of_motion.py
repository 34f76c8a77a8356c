"""φ_rom, the range-of-motion controller: descend c_rom toward the centre of each joint's range.

c_rom(q) = −Σ cos(π (q_i − q̄_i)/(q_max − q_min)) (Eqs. 6–7, q̄ the range's centre as DESIGN.md §5
reads it); φ_rom follows p_rom = −dc_rom/dq (Eq. 8).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from dexter_drake.conditioning import rom_gradient, rom_potential
from dexter_drake.controllers.primitive import PotentialField, Task, potential_task


class RangeOfMotionController(PotentialField):
    """φ_rom: a 1 × 16 potential task descending c_rom over the selected commanded joints.

    joints: a boolean mask or index list over the 16 commanded joints (default: the 14 arm joints;
    the head is left to φ_vc).
    """

    def __init__(self, plant: MultibodyPlant, joints=None, gain: float = 2.0, name: str = "rom"):
        super().__init__(plant, name)
        mask = np.zeros(self.num_joints, dtype=bool)
        mask[np.arange(14) if joints is None else np.asarray(joints)] = True
        self.mask = mask
        self.gain = gain
        self.q_min = plant.GetPositionLowerLimits()[self.indices.commanded_q][mask]
        self.q_max = plant.GetPositionUpperLimits()[self.indices.commanded_q][mask]

    def compute_task(self, plant_context) -> Task:
        q = self.plant.GetPositions(plant_context)[self.indices.commanded_q][self.mask]
        gradient = np.zeros(self.num_joints)
        gradient[self.mask] = rom_gradient(q, self.q_min, self.q_max)
        return potential_task(gradient, self.gain, ascend=False,
                              value=rom_potential(q, self.q_min, self.q_max))
