"""Limits as inequality levels: systems that publish `Bounds` on the commanded joint velocity q̇.

Each acts only where it is active (a bound of the hierarchical QP, `hierarchical_solve`), over the
control period T for which q̇ is held (q → q + T·q̇):

* `JointPositionLimit`: q_min ≤ q + T·q̇ ≤ q_max, i.e. (q_min − q)/T ≤ q̇ ≤ (q_max − q)/T, scaled by
  `gain` ∈ (0, 1] (the fraction of the remaining range one step may use; 1 reaches the limit);
* `VelocityLimit`: −v_max ≤ q̇ ≤ v_max;
* `AccelerationLimit`: |q̇ − q̇_prev| ≤ a_max·T, q̇_prev the command of the previous tick (kept in
  this system's discrete state, sampled from the composer's ``velocity`` at period T);
* `CartesianPositionLimit`: a frame's origin p_WF kept in a box or in half-spaces nᵢᵀ p ≤ bᵢ:
  nᵢᵀ J_WF q̇ ≤ gain·(bᵢ − nᵢᵀ p_WF)/T (J_WF its translational Jacobian);
* `CollisionDistanceLimit`: every monitored pair's signed distance d_k (Drake's
  ``ComputeSignedDistancePairwiseClosestPoints``, as φ_obs reads it, `CollisionAvoidance`) kept at
  d_k + T·ḋ_k ≥ d_min: ∂d_k/∂q q̇ ≥ gain·(d_min − d_k)/T, for the pairs within `influence`.

These are the first-order (one Euler step) forms the velocity-level peers use (Drake's DiffIK
constraints, mink's and pink's limits). Output ``bounds`` (abstract, a `Bounds`); input ``state``
(the plant's [q; v]) where the limit depends on the configuration.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, LeafSystem

from dexter_drake.control._names import default_system_name
from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.joints import CommandedJoints
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.primitives.primitive import ScratchContext


class Limit(LeafSystem):
    """Base class: a system with output ``bounds`` (a `Bounds` over the n commanded joints).

    Subclasses implement `compute_bounds(context) -> Bounds`; it is computed once per distinct
    input (`_key`).

    .. pydrake_system::

        name: Limit
        output_ports:
        - bounds

    Ports:
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints.

    Args:
        num_joints: n, the number of commanded joints.
        name: The system's name; default a unique name from `default_name`.
        state_only: The bounds depend on the discrete state alone (no direct feedthrough).

    Attributes:
        num_joints: n.
    """

    default_name = "limit"

    def __init__(self, num_joints: int, *, name: str | None = None, state_only: bool = False):
        super().__init__()
        self.set_name(default_system_name(self.default_name) if name is None else name)
        self.num_joints = num_joints
        n = num_joints
        # state_only: the bounds depend on the discrete state alone (no feedthrough, no loop).
        self.DeclareAbstractOutputPort(
            "bounds", lambda: AbstractValue.Make(Bounds(np.zeros((0, n)), np.zeros(0), np.zeros(0))),
            self._calc_bounds, {self.xd_ticket() if state_only else self.all_sources_ticket()})
        self._memo_key: bytes | None = None
        self._memo: Bounds | None = None

    def compute_bounds(self, context: Context) -> Bounds:  # pragma: no cover - abstract
        """The bounds at `context`, computed afresh; subclasses implement it.

        Args:
            context: This system's context.

        Returns:
            The bounds on q̇.

        Raises:
            NotImplementedError: In the base class.
        """
        raise NotImplementedError

    def bounds(self, context: Context) -> Bounds:
        """The bounds at `context`, recomputed only when the inputs they depend on change.

        Args:
            context: This system's context.

        Returns:
            The bounds on q̇ (the object the ``bounds`` port outputs).
        """
        key = self._key(context)
        if key is None or key != self._memo_key:
            self._memo = self.compute_bounds(context)
            self._memo_key = key
        return self._memo

    def _key(self, context: Context) -> bytes | None:
        """The bytes of every input the bounds depend on (None: recompute every time)."""
        return b""

    def _calc_bounds(self, context, output) -> None:
        output.set_value(self.bounds(context))


class _StateLimit(Limit):
    """A limit that reads the plant's state [q; v] (input ``state``)."""

    def __init__(self, plant: MultibodyPlant, joints, *, name: str | None):
        self.plant = plant
        self.joints = CommandedJoints.of(plant, joints)
        super().__init__(len(self.joints), name=name)
        self.scratch = ScratchContext(plant)
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())

    def _key(self, context: Context) -> bytes | None:
        return self._state_port.Eval(context).tobytes()


def _check_period_and_gain(period: float, gain: float) -> None:
    if not period > 0:
        raise ControlError(f"the control period must be positive, got {period}")
    if not 0 < gain <= 1:
        raise ControlError(f"gain must be in (0, 1], got {gain}")
