"""`AccelerationLimit`: |q̇ − q̇_prev| ≤ a_max·T as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import Limit, _check_period_and_gain


class AccelerationLimit(Limit):
    """|q̇ − q̇_prev| ≤ a_max·T: q̇_prev the previous tick's command (module docstring).

    The composer's command is sampled into this system's discrete state every `period`, starting
    at `initial_velocity` (default 0: the robot starts at rest).

    .. pydrake_system::

        name: AccelerationLimit
        input_ports:
        - velocity
        output_ports:
        - bounds

    Ports:
        - ``velocity`` (input): vector, the composer's command q̇ (n); connect the composer's
          ``velocity`` output.
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints;
          it depends on the discrete state only.

    Args:
        num_joints: n, the number of commanded joints.
        a_max: The acceleration bound, rad/s² (or m/s²), a scalar or n values, > 0.
        period: T, the control period over which q̇ is held, s (> 0).
        initial_velocity: q̇_prev before the first sample (n,), rad/s; default 0.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: `period` is not positive or an `a_max` is not positive.
    """

    default_name = "acceleration_limit"

    def __init__(self, num_joints: int, a_max, period: float, *, initial_velocity=None,
                 name: str | None = None):
        super().__init__(num_joints, name=name, state_only=True)
        _check_period_and_gain(period, 1.0)
        a = np.broadcast_to(np.asarray(a_max, float), (num_joints,)).copy()
        if not np.all(a > 0):
            raise ControlError(f"a_max must be positive, got {a_max}")
        self.a_max, self.period = a, period
        v0 = np.zeros(num_joints) if initial_velocity is None else np.asarray(initial_velocity, float)
        self._previous = self.DeclareDiscreteState(v0)
        self._velocity_port = self.DeclareVectorInputPort("velocity", num_joints)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)

    def _sample(self, context, discrete_state) -> None:
        discrete_state.set_value(0, self._velocity_port.Eval(context))

    def _key(self, context: Context) -> bytes | None:
        return context.get_discrete_state(0).value().tobytes()

    def compute_bounds(self, context: Context) -> Bounds:
        """Args:
            context: This system's context.

        Returns:
            The bounds on q̇ for this context.
        """
        previous = context.get_discrete_state(0).value()
        step = self.a_max * self.period
        return Bounds.box(previous - step, previous + step)
