"""`VelocityLimit`: −v_max ≤ q̇ ≤ v_max as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import Limit


class VelocityLimit(Limit):
    """−v_max ≤ q̇ ≤ v_max.

    .. pydrake_system::

        name: VelocityLimit
        output_ports:
        - bounds

    Ports:
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints. A constant box.

    Args:
        num_joints: n, the number of commanded joints.
        v_max: The velocity bound, rad/s (or m/s): a scalar or n values, > 0, inf for none.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: A `v_max` is not positive.
    """

    default_name = "velocity_limit"

    def __init__(self, num_joints: int, v_max, *, name: str | None = None):
        super().__init__(num_joints, name=name)
        v = np.broadcast_to(np.asarray(v_max, float), (num_joints,)).copy()
        if not np.all(v > 0):
            raise ControlError(f"v_max must be positive, got {v_max}")
        self._bounds = Bounds.box(-v, v)

    def compute_bounds(self, context: Context) -> Bounds:
        """Args:
            context: This system's context.

        Returns:
            The bounds on q̇ for this context.
        """
        return self._bounds
