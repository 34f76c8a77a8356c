"""`JointPositionLimit`: q_min ≤ q + T·q̇ ≤ q_max as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import _check_period_and_gain, _StateLimit


class JointPositionLimit(_StateLimit):
    """q_min ≤ q + T·q̇ ≤ q_max as bounds on q̇ (module docstring); ±inf limits never act.

    .. pydrake_system::

        name: JointPositionLimit
        input_ports:
        - state
        output_ports:
        - bounds

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints. A box, one row per joint.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (names, Joint objects or a `CommandedJoints`), the columns of
            the bounds.
        period: T, the control period over which q̇ is held, s (> 0).
        q_min: Lower limits (n,), rad (or m); default the joints' own (`CommandedJoints`).
        q_max: Upper limits (n,); default the joints' own.
        gain: The fraction of the remaining slack one step may use, in (0, 1]; 1 reaches the limit.
        margin: The step aims this far inside each limit, rad (or m), so that the rounding of
            q + T·q̇ never crosses it.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: `period` not positive, `gain` outside (0, 1], limits not n values each, a lower
            limit above its upper, or a bad joint (`CommandedJoints.of`).
    """

    default_name = "joint_position_limit"

    def __init__(self, plant: MultibodyPlant, joints, period: float, *, q_min=None, q_max=None,
                 gain: float = 1.0, margin: float = 1e-9, name: str | None = None):
        super().__init__(plant, joints, name=name)
        _check_period_and_gain(period, gain)
        self.period, self.gain, self.margin = period, gain, margin
        self.q_min = self.joints.lower_limits() if q_min is None else np.asarray(q_min, float)
        self.q_max = self.joints.upper_limits() if q_max is None else np.asarray(q_max, float)
        if self.q_min.shape != (self.num_joints,) or self.q_max.shape != (self.num_joints,):
            raise ControlError(f"need {self.num_joints} lower and upper limits")
        if np.any(self.q_min > self.q_max):
            raise ControlError("a lower joint limit exceeds its upper limit")

    def compute_bounds(self, context: Context) -> Bounds:
        """Args:
            context: This system's context.

        Returns:
            The bounds on q̇ for this context.
        """
        q = self._state_port.Eval(context)[self.joints.q]
        k = self.gain / self.period
        with np.errstate(invalid="ignore"):
            lower = np.where(np.isfinite(self.q_min), k * (self.q_min + self.margin - q), -np.inf)
            upper = np.where(np.isfinite(self.q_max), k * (self.q_max - self.margin - q), np.inf)
        # A joint already within the margin of both limits (a range narrower than 2·margin) stays.
        lower, upper = np.minimum(lower, upper), np.maximum(lower, upper)
        return Bounds.box(lower, upper, self.joints.names)
