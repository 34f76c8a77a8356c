"""φ_rom, the range-of-motion controller: descend c_rom toward the centre of each joint's range.

c_rom(q) = −Σ cos(π (q_i − q̄_i)/(q_max − q_min)) (Eqs. 6–7, q̄ = (q_max + q_min)/2 the
range's centre, as the text says); φ_rom follows p_rom = −dc_rom/dq (Eq. 8).

Only bounded joints are weighed. A joint with an infinite limit (a URDF "continuous" revolute
joint, an unbounded prismatic one) has no centre: φ_rom treats it as centred everywhere — its
column of the gradient is 0 and it has no term in c_rom — so it moves only for the other tasks.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.range_of_motion import rom_constants, rom_field
from dexter_drake.control.primitives.primitive import PotentialField, Task, potential_task


class RangeOfMotionController(PotentialField):
    """φ_rom: a 1 × n potential task descending c_rom over the commanded joints' limits.

    A joint with an infinite limit is centred everywhere (column 0, no term in c_rom; module
    docstring); a finite range must be non-empty (q_max > q_min).

    .. pydrake_system::

        name: RangeOfMotionController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 1 × n ndarray, dc_rom/dqᵀ (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of 1, −gain·‖∇c_rom‖².
        - ``value`` (output): vector of 1, c_rom (dimensionless).

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        subset: The commanded joints in the field (Joint objects or names; default all of them; the
            other columns are zero).
        gain: α, 1/s.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: A finite range that is empty (q_max ≤ q_min), a joint of `subset` not
            commanded, or a bad joint (`CommandedJoints.of`).
    """

    default_name = "rom"

    def __init__(self, plant: MultibodyPlant, joints, *, subset=None, gain: float = 2.0,
                 name: str | None = None):
        super().__init__(plant, joints, name=name)
        self.mask = self.joints.mask(subset)
        self.gain = gain
        self.q_min = self.joints.lower_limits()[self.mask]
        self.q_max = self.joints.upper_limits()[self.mask]
        empty = [n for n, lo, hi in zip(np.array(self.joints.names)[self.mask], self.q_min,
                                        self.q_max, strict=True)
                 if np.isfinite(lo) and np.isfinite(hi) and not hi > lo]
        if empty:
            raise ControlError(f"φ_rom needs q_max > q_min; joint(s) without: {', '.join(empty)}")
        # The field's constants once, and the positions' indices of the joints in the field.
        self._centre, self._scale = rom_constants(self.q_min, self.q_max)
        self._q_index = self.joints.q[self.mask]

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: J = dc_rom/dqᵀ, e = −gain·‖∇c_rom‖².

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is c_rom.
        """
        q = self.plant.GetPositions(plant_context)[self._q_index]
        gradient = np.zeros(self.num_joints)
        gradient[self.mask], value = rom_field(q, self._centre, self._scale)
        return potential_task(gradient, self.gain, ascend=False, value=value)
