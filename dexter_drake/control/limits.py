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

from collections.abc import Iterable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context, LeafSystem

from dexter_drake.control.hierarchical import Bounds
from dexter_drake.control.joints import CommandedJoints
from dexter_drake.control.primitive import ScratchContext


class Limit(LeafSystem):
    """Base class: a system with output ``bounds`` (a `Bounds` over the n commanded joints).

    Subclasses implement `compute_bounds(context) -> Bounds`; it is computed once per distinct
    input (`_key`). `num_joints`: n.

    .. pydrake_system::

        name: Limit
        output_ports:
        - bounds
    """

    def __init__(self, num_joints: int, name: str, state_only: bool = False):
        super().__init__()
        self.set_name(name)
        self.num_joints = num_joints
        n = num_joints
        # state_only: the bounds depend on the discrete state alone (no feedthrough, no loop).
        self.DeclareAbstractOutputPort(
            "bounds", lambda: AbstractValue.Make(Bounds(np.zeros((0, n)), np.zeros(0), np.zeros(0))),
            self._calc_bounds, {self.xd_ticket() if state_only else self.all_sources_ticket()})
        self._memo_key: bytes | None = None
        self._memo: Bounds | None = None

    def compute_bounds(self, context: Context) -> Bounds:  # pragma: no cover - abstract
        raise NotImplementedError

    def bounds(self, context: Context) -> Bounds:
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

    def __init__(self, plant: MultibodyPlant, joints, name: str):
        self.plant = plant
        self.joints = CommandedJoints.of(plant, joints)
        super().__init__(len(self.joints), name)
        self.scratch = ScratchContext(plant)
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())

    def _key(self, context: Context) -> bytes | None:
        return self._state_port.Eval(context).tobytes()


def _check_period_and_gain(period: float, gain: float) -> None:
    if not period > 0:
        raise ValueError(f"the control period must be positive, got {period}")
    if not 0 < gain <= 1:
        raise ValueError(f"gain must be in (0, 1], got {gain}")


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


class CartesianPositionLimit(_StateLimit):
    """A frame's origin kept in half-spaces nᵢᵀ p_WF ≤ bᵢ (world frame; module docstring).

    Give `lower`/`upper` (3 values each, m, ±inf for none: an axis-aligned box) or `normals`
    (k × 3) with `offsets` (k); `point` (p_FP, m) moves the limited point off the frame's origin.

    .. pydrake_system::

        name: CartesianPositionLimit
        input_ports:
        - state
        output_ports:
        - bounds
    """

    def __init__(self, plant: MultibodyPlant, joints, frame, period: float, lower=None, upper=None,
                 normals=None, offsets=None, point=None, gain: float = 1.0,
                 name: str | None = None):
        super().__init__(plant, joints, name or f"cartesian_limit[{frame.name()}]")
        _check_period_and_gain(period, gain)
        self.frame, self.period, self.gain = frame, period, gain
        self.p_FP = np.zeros(3) if point is None else np.asarray(point, float).reshape(3)
        rows, offs = [], []
        if lower is not None or upper is not None:
            lo = np.full(3, -np.inf) if lower is None else np.asarray(lower, float).reshape(3)
            hi = np.full(3, np.inf) if upper is None else np.asarray(upper, float).reshape(3)
            if np.any(lo > hi):
                raise ValueError(f"box lower {lo} exceeds upper {hi}")
            for i in range(3):
                if np.isfinite(hi[i]):
                    rows.append(np.eye(3)[i])
                    offs.append(hi[i])
                if np.isfinite(lo[i]):
                    rows.append(-np.eye(3)[i])
                    offs.append(-lo[i])
        if normals is not None:
            N = np.atleast_2d(np.asarray(normals, float))
            b = np.asarray(offsets, float).reshape(-1)
            if N.shape[1] != 3 or b.shape != (N.shape[0],):
                raise ValueError("normals must be k × 3 with k offsets")
            rows.extend(N)
            offs.extend(b)
        if not rows:
            raise ValueError("a Cartesian limit needs a box (lower/upper) or half-spaces (normals, offsets)")
        self.normals, self.offsets = np.array(rows), np.array(offs)
        if not (np.all(np.isfinite(self.normals)) and np.all(np.isfinite(self.offsets))):
            raise ValueError("half-space normals and offsets must be finite")

    def position(self, plant_context: Context) -> np.ndarray:
        """p_WP, the limited point in the world (m)."""
        return self.plant.CalcPointsPositions(plant_context, self.frame, self.p_FP[:, None],
                                              self.plant.world_frame())[:, 0]

    def compute_bounds(self, context: Context) -> Bounds:
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        world = self.plant.world_frame()
        J = self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, self.p_FP, world, world)[:, self.joints.v]
        slack = self.offsets - self.normals @ self.position(plant_context)
        upper = self.gain * slack / self.period
        return Bounds(self.normals @ J, np.full(len(upper), -np.inf), upper)


class CollisionDistanceLimit(_StateLimit):
    """d_k + T·ḋ_k ≥ d_min for every monitored pair within `influence` (module docstring).

    The pairs, their distances and gradients ∂d_k/∂q are φ_obs's (`CollisionAvoidance`, built here
    with d0 = `influence`; `avoidance` is that object, e.g. for `ignore_pairs_within`,
    `ignored_bodies`, held objects). Input ``query_object``: the scene graph's query output, whose
    poses are the configuration of ``state``.

    .. pydrake_system::

        name: CollisionDistanceLimit
        input_ports:
        - state
        - query_object
        output_ports:
        - bounds
    """

    def __init__(self, plant: MultibodyPlant, joints, period: float, d_min: float = 0.01,
                 influence: float = 0.05, gain: float = 1.0,
                 ignored_bodies: Iterable | None = None, name: str = "collision_limit"):
        from dexter_drake.control.collision import CollisionAvoidance

        super().__init__(plant, joints, name)
        _check_period_and_gain(period, gain)
        if not 0 <= d_min < influence:
            raise ValueError(f"need 0 <= d_min ({d_min}) < influence ({influence})")
        self.period, self.gain, self.d_min, self.influence = period, gain, d_min, influence
        self.avoidance = CollisionAvoidance(plant, self.joints, d0=influence,
                                            clearance=0.5 * influence, ignored_bodies=ignored_bodies)
        self._query_port = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))

    def _key(self, context: Context) -> bytes | None:
        return None  # the query's geometry (held objects, ignored pairs) is not in the key

    def ignore_pairs_within(self, context: Context, distance: float) -> list[tuple[str, str]]:
        """Ignore from now on every body pair closer than `distance` at `context` (this system's
        context): pairs in contact at the start belong to the model (see `CollisionAvoidance`)."""
        avoidance_context = self.avoidance.CreateDefaultContext()
        self.avoidance.GetInputPort("state").FixValue(avoidance_context, self._state_port.Eval(context))
        self.avoidance.GetInputPort("query_object").FixValue(
            avoidance_context, AbstractValue.Make(self._query_port.Eval(context)))
        return self.avoidance.ignore_pairs_within(avoidance_context, distance)

    def compute_bounds(self, context: Context) -> Bounds:
        query = self._query_port.Eval(context)
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        pairs = self.avoidance.monitored_pairs(plant_context, query)
        if not pairs:
            return Bounds(np.zeros((0, self.num_joints)), np.zeros(0), np.zeros(0))
        d = np.array([p.distance for p in pairs])
        return Bounds(np.array([p.gradient for p in pairs]), self.gain * (self.d_min - d) / self.period,
                      np.full(len(d), np.inf), tuple(f"{p.name_A}|{p.name_B}" for p in pairs))
