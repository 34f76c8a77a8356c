"""`VelocityLimit`: −v_max ≤ q̇ ≤ v_max as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import Limit


class VelocityLimit(Limit):
    """−v_max ≤ q̇ ≤ v_max (v_max a scalar or n values, > 0, inf for none).

    .. pydrake_system::

        name: VelocityLimit
        output_ports:
        - bounds
    """

    def __init__(self, num_joints: int, v_max, name: str = "velocity_limit"):
        super().__init__(num_joints, name)
        v = np.broadcast_to(np.asarray(v_max, float), (num_joints,)).copy()
        if not np.all(v > 0):
            raise ValueError(f"v_max must be positive, got {v_max}")
        self._bounds = Bounds.box(-v, v)

    def compute_bounds(self, context: Context) -> Bounds:
        return self._bounds
