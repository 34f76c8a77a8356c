"""φ_obs: self-collision and table avoidance from the scene graph's signed distances.

Hart & Grupen, Sec. V-B: the most superior primitive of every control law, R1 = φ_rom ◁ φ_kc ◁
φ_pos ◁ φ_obs, keeps the robot off itself and off the table with a potential field on the
distances to obstacles (Latombe, "Robot Motion Planning", ref. [19]; Khatib's FIRST-order
repulsive potential). For every monitored pair k (geometries A, B) at signed distance d_k,

    U_k = ½ η (1/d_k − 1/d0)²   for d_k < d0,   0 beyond  (d0: the field's range, 0.10 m),
    ∂d_k/∂q = nhat_BA_Wᵀ (J_WCa − J_WCb),        ∇U = Σ_k (∂U_k/∂d_k) ∂d_k/∂q,

where Ca, Cb are the witness points (fixed on bodies A and B at their current places), J_WCa their
translational Jacobians over the n commanded joints and nhat_BA_W the unit normal from B to A
(Drake's ``SignedDistancePair``: d = nhat_BA_W · (p_WCa − p_WCb)). Below d_floor (1 mm, and
through penetration) U continues as its tangent line, so ∇U stays finite and points outward.

**The task (a design choice: strict priority makes this level an equality constraint).** A single
descent row on ΣU would block only one direction: a subordinate φ_pos could still push a hand into
the table along any direction orthogonal to ∇U. So φ_obs publishes one row per pair inside the
clearance shell d_k < ``clearance`` (3 cm):

    J_k = ∂d_k/∂q (1 × n),     e_k = gain · (clearance + release − d_k) > 0.

Inside the shell no subordinate can change d_k (strict priority), and the pair separates at a rate
of at least gain·release, so it leaves the shell in finite time; outside it φ_obs is silent and
subordinates move freely. With no pair in the shell the task is one zero row with zero error (the
composer skips J = 0). The field ΣU is the task's ``value`` (for logs) and :meth:`potential` /
:meth:`potential_gradient` expose it.

Limits. (1) Equality rows are a stand-in for the inequalities ḋ_k ≥ −ξ(d_k − d_s) of a QP: inside
the shell a pair moves apart even if the subordinates would have moved it apart faster or not at
all, and a subordinate that keeps pushing inward makes the pair chatter at the shell with an
amplitude of about (its normal speed + gain·release) × control period plus the joint tracking lag.
(2) Rows of nearby pairs on one body are nearly parallel; the composer's damped inversion and
rank threshold handle that, at the price of separating those pairs at an averaged rate. (3) The
rows use the distance's gradient, which jumps where the closest features switch (an edge to a
face); the field is only piecewise smooth there. (4) Pairs involving ``ignored_bodies`` (for Dexter
the box and the small object, which the hands must touch to grasp) are not obstacles at all.

Ports: ``state`` (from `Primitive`), ``query_object`` (abstract, the station's ``query_object``,
whose geometry poses are the configuration of ``state``); outputs ``jacobian``/``error``/``value``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Capsule, Cylinder, HalfSpace, QueryObject, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable, RigidBody
from pydrake.systems.framework import Context

from dexter_drake.control.errors import ControlError
from dexter_drake.control.primitives.primitive import Primitive, Task

BELIEVED_SURFACE_POINTS = 4  # per edge of a believed held box's surface lattice (`hold`)
BROAD_PHASE_MARGIN = 1e-6  # m: slack on the believed box's broad-phase bounds (rounding)
D_FLOOR = 1e-3  # m: below it the repulsive potential continues as its tangent line


def has_collision_geometry(plant: MultibodyPlant) -> bool:
    """Whether any body of `plant` has collision geometry registered with a scene graph.

    Args:
        plant: The plant.

    Returns:
        True if some body has collision geometry.
    """
    return plant.geometry_source_is_registered() and any(
        plant.GetCollisionGeometriesForBody(plant.get_body(BodyIndex(i)))
        for i in range(plant.num_bodies()))


def repulsive_potential(d: np.ndarray, d0: float, eta: float, d_floor: float = D_FLOOR):
    """Latombe's first-order repulsive potential U(d) = ½η(1/d − 1/d0)² and dU/dd, elementwise.

    Zero for d ≥ d0; for d < d_floor the tangent line at d_floor (finite through penetration).

    Args:
        d: Signed distances, m (any shape).
        d0: The field's range, m.
        eta: η, the potential's scale, J·m² if U is read as an energy.
        d_floor: Below it U continues as its tangent line, m.

    Returns:
        (U, dU/dd), arrays of the shape of `d`.
    """
    d = np.asarray(d, dtype=float)
    dc = np.maximum(d, d_floor)
    s = np.where(dc < d0, 1.0 / dc - 1.0 / d0, 0.0)
    U = 0.5 * eta * s * s
    dU = -eta * s / (dc * dc)
    U = U + np.where(d < d_floor, dU * (d - d_floor), 0.0)
    return U, dU


@dataclass(frozen=True)
class MonitoredPair:
    """One pair within range, as φ_obs and `CollisionDistanceLimit` read it.

    Attributes:
        name_A: Geometry A's ``body/geometry`` name.
        name_B: Geometry B's ``body/geometry`` name.
        distance: The signed distance d, m.
        gradient: ∂d/∂q over the commanded joints (n,), m/rad; None beyond
            `CollisionAvoidance.monitored_pairs`'s ``gradient_within``.
    """

    name_A: str
    name_B: str
    distance: float
    gradient: np.ndarray | None  # None beyond monitored_pairs(gradient_within=…)


class CollisionAvoidance(Primitive):
    """φ_obs (Sec. V-B, ref. [19]): per-pair separation rows inside a clearance shell.

    .. pydrake_system::

        name: CollisionAvoidance
        input_ports:
        - state
        - query_object
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``query_object`` (input): abstract, a `QueryObject` (the station's ``query_object``), whose
          geometry poses are the configuration of ``state``.
        - ``jacobian`` (output): abstract, a k × n ndarray, one row ∂d_k/∂q per pair inside the shell (one
          zero row if none) (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of k, gain·(clearance + release − d_k), m/s.
        - ``value`` (output): vector of 1, ΣU over the monitored pairs.

    Args:
        plant: The plant, finalized, registered with a scene graph whose collision filters are
            applied (filtered pairs are never reported).
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names).
        name: The system's name; default a unique name from `default_name`.
        d0: The range of the potential and of the distance query, m.
        clearance: The shell inside which a pair gets a task row, m (0 < clearance < d0).
        release: How far beyond the shell a row aims, so a pair leaves it in finite time, m.
        gain: 1/s.
        eta: The potential's scale η (`repulsive_potential`).
        ignored_bodies: Bodies that are not obstacles (default none).

    Raises:
        ControlError: The plant has no collision geometry, not 0 < clearance < d0, or a bad joint
            (`CommandedJoints.of`).
    """

    default_name = "obs"

    def __init__(
        self,
        plant: MultibodyPlant,
        joints,
        *, name: str | None = None,
        d0: float = 0.10,
        clearance: float = 0.03,
        release: float = 0.005,
        gain: float = 5.0,
        eta: float = 1e-4,
        ignored_bodies: Iterable[RigidBody] | None = None,
    ):
        super().__init__(plant, joints, name=name)
        if not has_collision_geometry(plant):
            raise ControlError("φ_obs needs collision geometry: the plant has none registered")
        if not 0 < clearance < d0:
            raise ControlError(f"need 0 < clearance ({clearance}) < d0 ({d0})")
        self.d0, self.clearance, self.release, self.gain, self.eta = d0, clearance, release, gain, eta
        self.ignored_bodies = {b.index() for b in ignored_bodies or ()}
        self.ignored_pairs: set[frozenset] = set()  # see ignore_pairs_within
        # Held objects: body index → (frame F it moves with, indices of the bodies holding it).
        self._held: dict = {}
        # Believed held boxes: body index → (frame F, surface points p_FS, bodies not obstacles).
        self._believed: dict = {}
        self._query_port = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject())
        )
        self._query: QueryObject | None = None
        self._geometries: dict = {}
        self._lattice_geometries: dict = {}  # geometry id → `_lattice_geometry`
        self._pairs: dict = {}  # (id_A, id_B) → `_pair`; cleared when hold, release, ignore change
        commanded = [j for j in plant.GetJointIndices() if plant.get_joint(j).num_velocities() == 1
                     and plant.get_joint(j).velocity_start() in set(self.joints.v.tolist())]
        self._moved_bodies = set(plant.GetBodiesKinematicallyAffectedBy(commanded))

    def hold(self, body: RigidBody, frame, holders: Iterable[RigidBody],
             X_FB: RigidTransform | None = None, size: Iterable[float] | None = None) -> None:
        """From now on `body` (a grasped object) moves with `frame` (the holding palm).

        Its pairs with the `holders` (the hands: their contacts are the grasp) stay ignored; its
        pairs with everything else are monitored, their witness point on the object moving with
        `frame` — so φ_obs keeps a held box off the head, the torso and the table by moving the
        arms, as it does for the hands themselves.

        With `X_FB` and `size` the held object is what the robot *believes*: a box of `size`
        fixed in `frame` at X_FB (e.g. the stereo estimate recorded when the grasp closed), not the
        body's true geometry, whose pairs are then all ignored. Its distances to the other
        geometries are those of `BELIEVED_SURFACE_POINTS`³ lattice points on its surface
        (`QueryObject.ComputeSignedDistanceToPoint`), per obstacle geometry the nearest one —
        exact where a corner or an edge of the box is nearest (a plane, the table), an
        overestimate of at most the lattice's sagitta against a curved obstacle facing a face.

        Args:
            body: The grasped body.
            frame: F, the frame it moves with (the holding palm).
            holders: The bodies holding it (the hands).
            X_FB: The believed box's pose in F; with `size`, the belief replaces the body's geometry.
            size: The believed box's edge lengths (3,), m.
        """
        holder_indices = {b.index() for b in holders}
        if X_FB is None:
            self._held[body.index()] = (frame, holder_indices)
        else:
            half = 0.5 * np.asarray(list(size), dtype=float)
            grid = np.linspace(-1.0, 1.0, BELIEVED_SURFACE_POINTS)
            lattice = np.array([(x, y, z) for x in grid for y in grid for z in grid
                                if max(abs(x), abs(y), abs(z)) == 1.0]) * half
            p_FS = np.array([X_FB.multiply(p) for p in lattice])
            self._believed[body.index()] = (frame, p_FS, holder_indices | {body.index()})
        self.forget()
        self._pairs.clear()

    def let_go(self, body: RigidBody) -> None:
        """`body` is no longer held: its pairs are ignored again (if it is an ignored body).

        (Not `release`: that name is the clearance margin's attribute.)

        Args:
            body: The body `hold` was given.
        """
        self._held.pop(body.index(), None)
        self._believed.pop(body.index(), None)
        self.forget()
        self._pairs.clear()

    def ignore_pairs_within(self, context: Context, distance: float) -> list[tuple[str, str]]:
        """Ignore from now on every body pair closer than `distance` at `context`'s configuration.

        For a model whose collision shapes overlap by design (Baxter's links penetrate their
        neighbours' at every posture): pairs in contact at the start are part of the robot, not
        obstacles — the "default in collision" pairs of MoveIt's allowed-collision matrix.

        Args:
            context: This system's context (``state`` and ``query_object`` connected).
            distance: The threshold, m.

        Returns:
            The newly ignored pairs' body names.
        """
        query = self._query_port.Eval(context)
        self.scratch.set_state(self._state_port.Eval(context))
        inspector = query.inspector()
        ignored = []
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=distance):
            body_A, body_B = (self._geometry(inspector, g)[0] for g in (pair.id_A, pair.id_B))
            key = frozenset((body_A.index(), body_B.index()))
            if key not in self.ignored_pairs:
                self.ignored_pairs.add(key)
                ignored.append((body_A.name(), body_B.name()))
        self.forget()
        self._pairs.clear()
        return ignored

    def kept_pairs(self, context: Context, within: float = 10.0) -> int | None:
        """How many geometry pairs near each other are monitored at `context`'s configuration:
        neither ignored (`ignore_pairs_within`) nor out of the commanded joints' reach.

        Args:
            context: This system's context (its ``state`` and ``query_object`` connected).
            within: Count the pairs closer than this, m.

        Returns:
            The number of monitored pairs within `within`; None where Drake cannot compute every
            such distance (a shape pair it has no signed distance for).
        """
        query = self._query_port.Eval(context)
        inspector = query.inspector()
        try:
            pairs = query.ComputeSignedDistancePairwiseClosestPoints(max_distance=within)
        except RuntimeError:
            return None
        return sum(bool(self._pair(inspector, p.id_A, p.id_B)) for p in pairs)

    def _believed_pairs(self, plant_context: Context, query: QueryObject,
                        gradient_within: float | None) -> list[MonitoredPair]:
        """Pairs of each believed held box (see `hold`) with the geometries within d0."""
        inspector = query.inspector()
        world = self.plant.world_frame()
        pairs = []
        for frame, p_FS, skipped in self._believed.values():
            p_WS = self.plant.CalcPointsPositions(plant_context, frame, p_FS.T, world).T
            nearest = self._nearest_to_lattice(query, inspector, p_WS, skipped)
            for id_G, (k, result) in nearest.items():
                body_G, X_BG, name_G = self._geometry(inspector, id_G)
                name = f"believed_{frame.name()}/{k}"
                if gradient_within is not None and result.distance >= gradient_within:
                    pairs.append(MonitoredPair(name, name_G, float(result.distance), None))
                    continue
                J_WS = self.plant.CalcJacobianTranslationalVelocity(
                    plant_context, JacobianWrtVariable.kV, frame, p_FS[k], world, world)
                J_WN = self._witness_jacobian(plant_context, body_G, X_BG @ result.p_GN)
                gradient = np.asarray(result.grad_W).ravel() @ self.commanded_columns(J_WS - J_WN)
                pairs.append(MonitoredPair(name, name_G, float(result.distance), gradient))
        return pairs

    def _nearest_to_lattice(self, query: QueryObject, inspector, p_WS: np.ndarray, skipped) -> dict:
        """Per obstacle geometry G within d0 of some lattice point S (p_WS, m × 3): (k, result)
        of the first nearest point, `QueryObject.ComputeSignedDistanceToPoint`'s result at p_WS[k].

        The same answer as querying every point (`_nearest_to_lattice_exhaustive`), with a
        broad phase that queries only the points some obstacle may be within d0 of. One query at
        the lattice's centre c (radius r) with threshold d0 + r finds every obstacle G that can
        be (the signed distance φ_G is 1-Lipschitz: φ_G(c) ≤ φ_G(p) + |p − c|), and bounds φ_G
        at each point from below by φ_G(c) − |p − c| and, for a convex G (a box, sphere,
        cylinder, capsule or half-space; φ_G is then convex), by the supporting plane
        φ_G(c) + ∇φ_G(c)·(p − c) — exact for a face parallel to the table. A point whose bound is
        ≥ d0 (+ 1 µm for rounding) against every obstacle would report none of them.
        """
        c = p_WS.mean(axis=0)
        p_CS = p_WS - c
        distance_CS = np.sqrt(np.einsum("ij,ij->i", p_CS, p_CS))
        r = float(distance_CS.max())
        lower = np.full(len(p_WS), np.inf)
        for result in query.ComputeSignedDistanceToPoint(c, self.d0 + r + BROAD_PHASE_MARGIN):
            body_index, convex = self._lattice_geometry(inspector, result.id_G)
            if body_index in skipped or body_index in self.ignored_bodies:
                continue
            bound = result.distance - distance_CS
            if convex:
                bound = np.maximum(bound, result.distance + p_CS @ np.asarray(result.grad_W).ravel())
            np.minimum(lower, bound, out=lower)
        near = np.flatnonzero(lower < self.d0 + BROAD_PHASE_MARGIN)
        return self._nearest_to_points(query, inspector, p_WS, near, skipped)

    def _nearest_to_lattice_exhaustive(self, query: QueryObject, inspector, p_WS: np.ndarray,
                                       skipped) -> dict:
        """`_nearest_to_lattice` by querying every point (the reference; benchmarks, tests)."""
        return self._nearest_to_points(query, inspector, p_WS, range(len(p_WS)), skipped)

    def _nearest_to_points(self, query: QueryObject, inspector, p_WS: np.ndarray, points,
                           skipped) -> dict:
        nearest: dict = {}
        for k in points:
            for result in query.ComputeSignedDistanceToPoint(p_WS[k], self.d0):
                id_G, distance = result.id_G, result.distance  # each a pybind call: once
                best = nearest.get(id_G)
                if best is None or distance < best[0]:
                    nearest[id_G] = (distance, k, result)
        found = {}
        for id_G, (_, k, result) in nearest.items():
            body_index = self._lattice_geometry(inspector, id_G)[0]
            if body_index not in skipped and body_index not in self.ignored_bodies:
                found[id_G] = (k, result)
        return found

    def _lattice_geometry(self, inspector, geometry_id) -> tuple:
        """(body index, convex) of a geometry: convex when its shape is one whose signed
        distance Drake computes exactly and that is convex (so is its signed-distance function)."""
        found = self._lattice_geometries.get(geometry_id)
        if found is None:
            found = self._lattice_geometries[geometry_id] = (
                self._geometry(inspector, geometry_id)[0].index(),
                isinstance(inspector.GetShape(geometry_id), (Box, Sphere, Cylinder, Capsule, HalfSpace)))
        return found

    def _skip(self, body_A: RigidBody, body_B: RigidBody) -> bool:
        a, b = body_A.index(), body_B.index()
        if a in self._believed or b in self._believed:
            return True  # the robot knows only its belief of a held box (`_believed_pairs`)
        for obj, other in ((a, b), (b, a)):
            if obj in self._held:
                return other in self._held[obj][1]
        if self.ignored_pairs and frozenset((a, b)) in self.ignored_pairs:
            return True
        return a in self.ignored_bodies or b in self.ignored_bodies

    def _witness_jacobian(self, plant_context: Context, body: RigidBody, p_BC: np.ndarray) -> np.ndarray:
        """J_WC (3 × nv) of the witness point C fixed in `body` — or in its holder's frame."""
        world = self.plant.world_frame()
        frame = body.body_frame()
        if body.index() in self._held:
            holder = self._held[body.index()][0]
            p_WC = self.plant.CalcPointsPositions(plant_context, frame, p_BC[:, None], world)
            p_BC = self.plant.CalcPointsPositions(plant_context, world, p_WC, holder)[:, 0]
            frame = holder
        return self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, frame, p_BC, world, world)

    # Signed distances --------------------------------------------------------------------------
    def monitored_pairs(self, plant_context: Context, query: QueryObject,
                        gradient_within: float | None = None) -> list[MonitoredPair]:
        """Non-ignored pairs with d < d0, with ∂d/∂q over the commanded joints.

        A pair neither of whose bodies moves with the commanded joints is never reported (its gradient
        is zero).

        Args:
            plant_context: A plant context at the configuration whose geometry poses `query`
                reports.
            query: The scene graph's query object.
            gradient_within: Pairs at d ≥ gradient_within are reported with gradient None (the task
                needs their distances only, for ΣU), m; None: every gradient.

        Returns:
            The pairs, the believed held boxes' last.
        """
        inspector = query.inspector()
        pairs = []
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=self.d0):
            ids = (pair.id_A, pair.id_B)
            found = self._pairs.get(ids)
            if found is None:
                found = self._pairs[ids] = self._pair(inspector, *ids)
            if not found:
                continue
            body_A, X_BG_A, name_A, body_B, X_BG_B, name_B = found
            if gradient_within is not None and pair.distance >= gradient_within:
                pairs.append(MonitoredPair(name_A, name_B, float(pair.distance), None))
                continue
            # Witness points in their bodies' frames (p_ACa is in geometry A's frame G).
            J_WCa = self._witness_jacobian(plant_context, body_A, X_BG_A @ pair.p_ACa)
            J_WCb = self._witness_jacobian(plant_context, body_B, X_BG_B @ pair.p_BCb)
            gradient = pair.nhat_BA_W @ self.commanded_columns(J_WCa - J_WCb)
            if not gradient.any():  # neither body moves with the commanded joints
                continue
            pairs.append(MonitoredPair(name_A, name_B, float(pair.distance), gradient))
        if self._believed:
            pairs.extend(self._believed_pairs(plant_context, query, gradient_within))
        return pairs

    def _pair(self, inspector, id_A, id_B) -> tuple:
        """(body_A, X_BG_A, name_A, body_B, X_BG_B, name_B) of a monitored geometry pair, or ()
        for one that is ignored or that no commanded joint moves (see `monitored_pairs`)."""
        body_A, X_BG_A, name_A = self._geometry(inspector, id_A)
        body_B, X_BG_B, name_B = self._geometry(inspector, id_B)
        if self._skip(body_A, body_B):
            return ()
        if body_A.index() not in self._moved_bodies and body_B.index() not in self._moved_bodies:
            return ()
        return body_A, X_BG_A, name_A, body_B, X_BG_B, name_B

    def _geometry(self, inspector, geometry_id) -> tuple[RigidBody, RigidTransform, str]:
        """(body, X_BG, "body/geometry" name) of a geometry; fixed for the plant's lifetime."""
        found = self._geometries.get(geometry_id)
        if found is None:
            body = self.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
            name = f"{body.scoped_name()}/{inspector.GetName(geometry_id).split('::')[-1]}"
            found = self._geometries[geometry_id] = (body, inspector.GetPoseInFrame(geometry_id), name)
        return found

    def distances(self, context: Context) -> list[tuple[str, str, float]]:
        """Diagnostic: (name_A, name_B, d) of every monitored pair within d0 at `context`.

        Args:
            context: This system's context.

        Returns:
            The pairs' names and distances (m).
        """
        query = self._query_port.Eval(context)
        plant_context = self.scratch.set_state(self._state_port.Eval(context))
        return [(p.name_A, p.name_B, p.distance) for p in self.monitored_pairs(plant_context, query)]

    # The field ---------------------------------------------------------------------------------
    def potential(self, plant_context: Context, query: QueryObject) -> float:
        """ΣU over the monitored pairs (Latombe's repulsive potential, see the module docstring).

        Args:
            plant_context: A plant context at the configuration whose geometry poses `query`
                reports.
            query: The scene graph's query object.

        Returns:
            ΣU.
        """
        pairs = self.monitored_pairs(plant_context, query)
        U, _ = repulsive_potential([p.distance for p in pairs], self.d0, self.eta)
        return float(np.sum(U))

    def potential_gradient(self, plant_context: Context, query: QueryObject) -> np.ndarray:
        """∇(ΣU) w.r.t. the commanded joints: Σ_k (dU/dd)(d_k) ∂d_k/∂q.

        Args:
            plant_context: A plant context at the configuration whose geometry poses `query`
                reports.
            query: The scene graph's query object.

        Returns:
            The gradient (n,).
        """
        return self._field(self.monitored_pairs(plant_context, query))[1]

    def _field(self, pairs: list[MonitoredPair]) -> tuple[float, np.ndarray]:
        if not pairs:
            return 0.0, np.zeros(self.num_joints)
        U, dU = repulsive_potential([p.distance for p in pairs], self.d0, self.eta)
        return float(np.sum(U)), dU @ np.array([p.gradient for p in pairs])

    def _potential_value(self, distances: list[float]) -> float:
        """ΣU of `repulsive_potential`, element by element in Python floats: the same operations
        in the same order (so the same bits), without numpy's per-call cost on a few pairs."""
        if not distances:
            return 0.0
        d0, eta, d_floor = self.d0, self.eta, D_FLOOR
        U = []
        for d in distances:
            dc = d if d > d_floor else d_floor  # np.maximum (d is never NaN: a query's distance)
            s = 1.0 / dc - 1.0 / d0 if dc < d0 else 0.0
            u = 0.5 * eta * s * s
            if d < d_floor:
                u = u + (-eta * s / (dc * dc)) * (d - d_floor)
            U.append(u)
        return float(np.sum(U))  # numpy's pairwise sum, as np.sum(U) of the array

    # The task ----------------------------------------------------------------------------------
    def prepare(self, context: Context) -> None:
        """Read the ``query_object`` input for `compute_task`.

        Args:
            context: This system's context.
        """
        self._query = self._query_port.Eval(context)

    def compute_task(self, plant_context: Context) -> Task:
        """The task at `plant_context`: one row ∂d_k/∂q, e_k = gain·(clearance + release − d_k), per pair
        inside the shell; one zero row if none.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is ΣU.
        """
        pairs = self.monitored_pairs(plant_context, self._query, gradient_within=self.clearance)
        self._query = None
        value = self._potential_value([p.distance for p in pairs])
        inside = [p for p in pairs if p.distance < self.clearance]
        if not inside:
            return Task(np.zeros((1, self.num_joints)), np.zeros(1), value)
        J = np.array([p.gradient for p in inside])
        e = self.gain * (self.clearance + self.release - np.array([p.distance for p in inside]))
        return Task(J, e, value)
