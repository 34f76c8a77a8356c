"""A kinematic plant for a control law: the commanded joint velocity integrated to positions.

`CommandIntegrator` stands in for a robot's dynamics where only kinematics matters (a law's
course, its priorities, its convergence): at the control period T it integrates the composer's
commanded velocity by explicit Euler, q[k+1] = q[k] + T·q̇[k] — exact for a velocity held over
each period — and publishes the plant's state with zero velocities for the primitives to read.
Being a discrete system at period T, it also samples the law once per tick: the primitives and
the composer are evaluated at the tick, not at every integrator stage.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from dexter_drake.control.fields.joints import CommandedJoints


class CommandIntegrator(LeafSystem):
    """Euler integration of the commanded joints' velocity: q[k+1] = q[k] + T·q̇[k].

    .. pydrake_system::

        name: command_integrator
        input_ports:
        - velocity
        output_ports:
        - commanded_positions
        - positions
        - state

    Ports:
        - ``velocity`` (input): vector, the commanded joints' velocity q̇ (n), rad/s or m/s, in
          `joints`' order.
        - ``commanded_positions`` (output): vector, the commanded joints' positions q (n).
        - ``positions`` (output): vector, the plant's positions (n_q), the other joints at their
          values in `q_full0`, the mimic joints following their leaders.
        - ``state`` (output): vector, the plant's [q; v] (n_q + n_v), v = 0.

        The outputs are functions of the discrete state only (updated every `period`).

    Args:
        plant: The robot's plant (finalized); only its sizes are read.
        joints: The commanded joints.
        q_full0: The plant's initial positions (n_q,), rad (or m).
        period: The control period T, s.
    """

    def __init__(self, plant: MultibodyPlant, joints: CommandedJoints, q_full0: np.ndarray,
                 period: float):
        super().__init__()
        self.set_name("command_integrator")
        self.joints, self.period = joints, period
        self.q_full0 = np.asarray(q_full0, float).copy()
        n, nq, nv = len(joints), plant.num_positions(), plant.num_velocities()
        self._state = self.DeclareDiscreteState(self.q_full0[joints.q])
        self._velocity = self.DeclareVectorInputPort("velocity", n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort("commanded_positions", n, self._calc_commanded, ticket)
        self.DeclareVectorOutputPort("positions", nq, self._calc_positions, ticket)
        self.DeclareVectorOutputPort("state", nq + nv, self._calc_state, ticket)
        self._nv = nv

    def _update(self, context, discrete_state) -> None:
        q = context.get_discrete_state(self._state).get_value()
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            q + self.period * self._velocity.Eval(context))

    def full_positions(self, q_commanded: np.ndarray) -> np.ndarray:
        """The plant's positions: the commanded joints at q_commanded (and the mimic joints following
        them), the others at their values in q_full0.

        Args:
            q_commanded: The commanded joints' positions (n,), rad (or m).

        Returns:
            A new array of the plant's positions (n_q,).
        """
        return self.joints.full_positions(self.q_full0.copy(), q_commanded)

    def _calc_commanded(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._state).get_value())

    def _calc_positions(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.full_positions(context.get_discrete_state(self._state).get_value()))

    def _calc_state(self, context, output: BasicVector) -> None:
        q = self.full_positions(context.get_discrete_state(self._state).get_value())
        output.SetFromVector(np.concatenate([q, np.zeros(self._nv)]))
