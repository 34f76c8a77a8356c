"""`CollisionDistanceLimit`: signed distances kept above d_min, as an inequality level."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.control.limits.limit import _check_period_and_gain, _StateLimit


class CollisionDistanceLimit(_StateLimit):
    """d_k + T·ḋ_k ≥ d_min for every monitored pair within `influence` (module docstring).

    The pairs, their distances and gradients ∂d_k/∂q are φ_obs's (`CollisionAvoidance`, built here
    with d0 = `influence`; the attribute `avoidance` is that object, e.g. for `ignore_pairs_within`,
    `ignored_bodies`, held objects).

    .. pydrake_system::

        name: CollisionDistanceLimit
        input_ports:
        - state
        - query_object
        output_ports:
        - bounds

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``query_object`` (input): abstract, a `QueryObject` (the scene graph's query output),
          whose poses are the configuration of ``state``.
        - ``bounds`` (output): abstract, a `Bounds` over the n commanded joints,
          one row per monitored pair, named ``A|B``.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (names, Joint objects or a `CommandedJoints`), the columns of
            the bounds.
        period: T, the control period over which q̇ is held, s (> 0).
        d_min: The distance every pair keeps, m (0 ≤ d_min < influence).
        influence: Pairs closer than this are monitored, m.
        gain: The fraction of the remaining slack one step may use, in (0, 1]; 1 reaches the limit.
        ignored_bodies: Bodies whose geometry is never monitored.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: `period` not positive, `gain` outside (0, 1], not 0 ≤ d_min < influence, or a
            bad joint (`CommandedJoints.of`).
    """

    default_name = "collision_limit"

    def __init__(self, plant: MultibodyPlant, joints, period: float, *, d_min: float = 0.01,
                 influence: float = 0.05, gain: float = 1.0,
                 ignored_bodies: Iterable | None = None, name: str | None = None):
        from dexter_drake.control.primitives.collision import CollisionAvoidance

        super().__init__(plant, joints, name=name)
        _check_period_and_gain(period, gain)
        if not 0 <= d_min < influence:
            raise ControlError(f"need 0 <= d_min ({d_min}) < influence ({influence})")
        self.period, self.gain, self.d_min, self.influence = period, gain, d_min, influence
        self.avoidance = CollisionAvoidance(plant, self.joints, d0=influence,
                                            clearance=0.5 * influence, ignored_bodies=ignored_bodies)
        self._query_port = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))

    def _key(self, context: Context) -> bytes | None:
        return None  # the query's geometry (held objects, ignored pairs) is not in the key

    def ignore_pairs_within(self, context: Context, distance: float) -> list[tuple[str, str]]:
        """Ignore from now on every body pair closer than `distance` at `context`.

        Pairs in contact at the start belong to the model (see `CollisionAvoidance`).

        Args:
            context: This system's context (its ``state`` and ``query_object`` connected).
            distance: The threshold, m.

        Returns:
            The (body A, body B) name pairs now ignored.
        """
        return self.avoidance.ignore_pairs_within(self._avoidance_context(context), distance)

    def kept_pairs(self, context: Context) -> int | None:
        """How many collision pairs this limit keeps apart (`CollisionAvoidance.kept_pairs`).

        Args:
            context: This system's context (its ``state`` and ``query_object`` connected).

        Returns:
            The number of monitored pairs; 0 where every pair is ignored and the limit keeps
            nothing apart; None where Drake cannot compute every distance.
        """
        return self.avoidance.kept_pairs(self._avoidance_context(context))

    def _avoidance_context(self, context: Context) -> Context:
        avoidance_context = self.avoidance.CreateDefaultContext()
        self.avoidance.GetInputPort("state").FixValue(avoidance_context, self._state_port.Eval(context))
        self.avoidance.GetInputPort("query_object").FixValue(
            avoidance_context, AbstractValue.Make(self._query_port.Eval(context)))
        return avoidance_context

    def compute_bounds(self, context: Context) -> Bounds:
        """Args:
            context: This system's context.

        Returns:
            The bounds on q̇ for this context.
        """
        query = self._query_port.Eval(context)
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        pairs = self.avoidance.monitored_pairs(plant_context, query)
        if not pairs:
            return Bounds(np.zeros((0, self.num_joints)), np.zeros(0), np.zeros(0))
        d = np.array([p.distance for p in pairs])
        return Bounds(np.array([p.gradient for p in pairs]), self.gain * (self.d_min - d) / self.period,
                      np.full(len(d), np.inf), tuple(f"{p.name_A}|{p.name_B}" for p in pairs))
