"""`JointPositionLimit`: q_min ≤ q + T·q̇ ≤ q_max as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context

from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import _check_period_and_gain, _StateLimit


class JointPositionLimit(_StateLimit):
    """q_min ≤ q + T·q̇ ≤ q_max as bounds on q̇ (module docstring); ±inf limits never act.

    q_min, q_max default to the joints' own limits (`CommandedJoints`). margin (rad or m): the
    step aims that far inside each limit, so that the rounding of q + T·q̇ never crosses it.

    .. pydrake_system::

        name: JointPositionLimit
        input_ports:
        - state
        output_ports:
        - bounds
    """

    def __init__(self, plant: MultibodyPlant, joints, period: float, q_min=None, q_max=None,
                 gain: float = 1.0, margin: float = 1e-9, name: str = "joint_position_limit"):
        super().__init__(plant, joints, name)
        _check_period_and_gain(period, gain)
        self.period, self.gain, self.margin = period, gain, margin
        self.q_min = self.joints.lower_limits() if q_min is None else np.asarray(q_min, float)
        self.q_max = self.joints.upper_limits() if q_max is None else np.asarray(q_max, float)
        if self.q_min.shape != (self.num_joints,) or self.q_max.shape != (self.num_joints,):
            raise ValueError(f"need {self.num_joints} lower and upper limits")
        if np.any(self.q_min > self.q_max):
            raise ValueError("a lower joint limit exceeds its upper limit")

    def compute_bounds(self, context: Context) -> Bounds:
        q = self._state_port.Eval(context)[self.joints.q]
        k = self.gain / self.period
        with np.errstate(invalid="ignore"):
            lower = np.where(np.isfinite(self.q_min), k * (self.q_min + self.margin - q), -np.inf)
            upper = np.where(np.isfinite(self.q_max), k * (self.q_max - self.margin - q), np.inf)
        # A joint already within the margin of both limits (a range narrower than 2·margin) stays.
        lower, upper = np.minimum(lower, upper), np.maximum(lower, upper)
        return Bounds.box(lower, upper, self.joints.names)
