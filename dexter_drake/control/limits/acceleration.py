"""`AccelerationLimit`: |q̇ − q̇_prev| ≤ a_max·T as an inequality level."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Context

from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import Limit, _check_period_and_gain


class AccelerationLimit(Limit):
    """|q̇ − q̇_prev| ≤ a_max·T: q̇_prev the previous tick's command (module docstring).

    Input ``velocity``: the composer's command (connect the composer's ``velocity`` output); it is
    sampled into this system's state every `period`, starting at `q̇_0` (default 0: the robot
    starts at rest).

    .. pydrake_system::

        name: AccelerationLimit
        input_ports:
        - velocity
        output_ports:
        - bounds
    """

    def __init__(self, num_joints: int, a_max, period: float, initial_velocity=None,
                 name: str = "acceleration_limit"):
        super().__init__(num_joints, name, state_only=True)
        _check_period_and_gain(period, 1.0)
        a = np.broadcast_to(np.asarray(a_max, float), (num_joints,)).copy()
        if not np.all(a > 0):
            raise ValueError(f"a_max must be positive, got {a_max}")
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
        previous = context.get_discrete_state(0).value()
        step = self.a_max * self.period
        return Bounds.box(previous - step, previous + step)
