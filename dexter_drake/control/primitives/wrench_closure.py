"""φ_wc, the wrench-closure grasp controller (Coelho 2001, Platt 2006; paper Sec. VI-A).

Coelho's and Platt's φ_wc moves the contacts so that the net wrench residual of the contact
forces on the object goes to zero while a squeeze is applied. Here it reads the plant's contact
results (hydroelastic contact surfaces and fallback point pairs), sums per hand the force the hand
applies on the object, and publishes a (J, e) task over the commanded joints so that it
composes like every other primitive  and can be superior in φ_cg = φ_R2 ◁ φ_wc
(Eq. 12) and φ_R3 ◁ φ_wc.

Bimanual (``hands="both"``): a palm-opposition ("paddle") grasp. With the palms on two opposite
faces of the object, open fingers would meet it first, so the fingers take the hand's paddle
preshape (`HandPreshapes.paddle`: curled out of the way) and each hand presses with its palm and
knuckles. This is our choice, not the paper's (which does not say which contacts Dexter used;
Dexter's BarrettHand preshapes are `dexter.robot.BARRETT_HAND`). Let L, R be the left and right
hands' ``palm_surface`` frames, z_L, z_R their palm normals (the approach axes, pointing at the
object) and n = (z_L − z_R)/‖z_L − z_R‖ the squeeze axis (from the left palm toward the right).
The task has 7 rows:

- rows 0–2, ω_LR (right palm relative to left, in W): e = k_a·(z_R × (−z_L)) turns the palms
  anti-parallel (zero about n) — holds the hands' relative orientation;
- rows 3–4, t_kᵀ v_LR for the two axes t_1, t_2 ⊥ n: e = −k_a·t_kᵀ p_LR drives the lateral offset
  of the palms to zero — holds their relative position across the squeeze axis;
- row 5, nᵀ v_LR (the rate of the gap between the palms): e = −k_f·(F_target − F_squeeze),
  velocity-based force control (the joint PD's stiffness turns the commanded closing into force;
  the desired-position integrator makes it an integral force loop);
- row 6, nᵀ (v_WL + v_WR)/2 (the pair's common motion along n): e = −k_c·f_net, f_net = nᵀ(f_L + f_R)
  the imbalance of the hands' normal forces on the object, so the pair complies to where the
  object is instead of pushing it.

While φ_wc is superior, subordinates move only in the nullspace of these rows: the relative pose
of the hands is held (to first order) and they cannot pull the hands apart.

One hand (``hands`` one side, e.g. ``"left"``): the three fingers close around the object (spread 0,
F1/F2 opposing F3) under the hand's position PD saturated at its joint effort; the arm is left
free, so the task is one zero row (it constrains nothing; φ_pos or a conditioning law moves the
arm).

Net wrench residual (the diagnostic Coelho's controller drives to zero): with f_i^n the component
of hand i's force on the object along its contact normal (the palm normal; for fingers the
distal link's closing direction) applied at the force-weighted contact centroid c_i,

    ρ_f = ‖Σ_i f_i^n‖ (N),   ρ_m = ‖Σ_i (c_i − p_WO) × f_i^n‖ (N·m),  p_WO the object's origin.

The tangential (friction) forces that carry the object's weight are not part of the residual.

The moment bound. A residual moment of the normal forces is balanced, once the object is off its
support, by the friction forces at the hands: a couple of opposite tangential forces ±ρ_m/d at the
two hands, d = nᵀ(c_R − c_L) the distance between the hands' contact centroids along the squeeze
axis, along t = (ρ_m × n)/‖ρ_m × n‖, on top of half the object's weight m·g each. Hand i's
friction is at most μ·F_i (μ the contact pair's Coulomb coefficient, read from the object's and
the hands' proximity properties, Drake's combination of the two; F_i its squeeze). With a
safety factor s (`friction_safety`) on the friction, the couple's force a = ρ_m/d may grow until
the more loaded hand's friction ‖(m·g/2)·up ± a·t‖ reaches μ·F_min/s; with c = |upᵀt|,

    ρ_m ≤ ρ_max = d·a_max,   a_max = −(m·g/2)·c + √((m·g/2)²(c² − 1) + (μ·F_min/s)²),

which is d·(μ·F_min/s − m·g/2) for a couple along the weight (c = 1, the worst case). A full
squeeze on a wide object admits a larger residual than a light squeeze does, and a squeeze that
cannot carry the weight admits none (ρ_max = 0: no closure). One hand: ρ_m ≤ `residual_bound_Nm`.

``closed`` is wrench closure reached: every hand in contact, ρ_f ≤ `residual_bound_N`,
ρ_m ≤ the moment bound, and (bimanual) the mean squeeze within `squeeze_tolerance` of
F_target (the gains and bounds: `WrenchClosureParameters`). The hands are named by side, in the
order of the ``palms`` mapping (Dexter's: "left", then "right"; L is the first, R the second).
Outputs besides (jacobian, error, value = ρ_f): ``hand_command`` (the hands' actuated joints'
position commands from `HandPreshapes`, one hand after the other in the sides' order) and
``grasp`` (6: squeeze of the first and second hand (N), ρ_f, ρ_m, closed ∈ {0, 1}, the moment
bound (N·m)).

The numeric parameter ``closing`` (0/1, default 1) switches the one-hand fingers between the open
preshape and closing; set it with `set_closing`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import SceneGraphInspector
from pydrake.multibody.plant import (
    CalcContactFrictionFromSurfaceProperties,
    ContactResults,
    MultibodyPlant,
)
from pydrake.multibody.tree import Frame, JacobianWrtVariable, RigidBody
from pydrake.systems.framework import BasicVector, Context, NumericParameterIndex

from dexter_drake.control.primitives.primitive import Primitive, Task


@dataclass(frozen=True)
class HandPreshapes:
    """What φ_wc needs to know of a hand model.

    The position commands of its actuated joints (rad, in the order of the hand's command input)
    for each phase, and the links that press along the palm's normal.

    Attributes:
        open: The fingers open.
        paddle: The bimanual palm-opposition preshape (fingers out of the way of the palm).
        closed: One hand's fingers commanded past contact (the finger PD saturating at its effort is
            the squeeze).
        palm_normal_links: The hand's links whose contact normal is the palm's (the palm and the
            knuckles), where the other links press along their own +y.

    Raises:
        ValueError: `open`, `paddle` and `closed` are not of one, non-zero length.
    """

    open: tuple[float, ...]
    paddle: tuple[float, ...]
    closed: tuple[float, ...]
    palm_normal_links: tuple[str, ...]

    def __post_init__(self):
        if not len(self.open) == len(self.paddle) == len(self.closed) > 0:
            raise ValueError("a hand's open, paddle and closed commands need the same, non-zero length")


@dataclass(frozen=True)
class WrenchClosureParameters:
    """φ_wc's gains and closure bounds (SI units), as `DifferentialInverseKinematicsParameters`
    gathers DiffIK's.

    Attributes:
        squeeze_target: F_target, the squeeze each palm applies (N).
        k_f: The force loop's gain on the gap between the palms (m/s per N).
        k_c: The compliance gain on the imbalance of the hands' normal forces (m/s per N).
        k_a: The gain that aligns the palms and centres them across the squeeze axis (1/s).
        max_speed: The force and compliance rows' rate at most (m/s).
        approach_speed: The closing rate before any contact (m/s).
        residual_bound_N: ρ_f at most for ``closed`` (N).
        residual_bound_Nm: ρ_m at most for ``closed`` with one hand (N·m).
        friction_safety: s, the factor by which the friction the weight and the residual moment
            need stays below μ·F_min (bimanual: the moment bound, module doc).
        squeeze_tolerance: The mean squeeze's relative distance from F_target at most (bimanual).

    Raises:
        ValueError: A field not positive and finite.
    """

    squeeze_target: float = 15.0
    k_f: float = 0.001
    k_c: float = 0.0005
    k_a: float = 1.0
    max_speed: float = 0.05
    approach_speed: float = 0.03
    residual_bound_N: float = 1.5
    residual_bound_Nm: float = 0.6
    friction_safety: float = 1.5
    squeeze_tolerance: float = 0.2

    def __post_init__(self):
        bad = [f.name for f in dataclasses.fields(self)
               if not (math.isfinite(getattr(self, f.name)) and getattr(self, f.name) > 0)]
        if bad:
            raise ValueError(f"φ_wc parameters must be positive and finite: {', '.join(bad)}")


def contact_friction(plant: MultibodyPlant, inspector, object_body: RigidBody, hand_bodies) -> float:
    """μ of the grasp: the least dynamic Coulomb coefficient, Drake's combination of the two
    surfaces', between the object's collision geometries and the hands' that have one.

    Args:
        plant: The plant that holds the object and the hands.
        inspector: The scene graph's inspector (the geometries' proximity properties).
        object_body: The grasped body.
        hand_bodies: The hands' body indices.

    Returns:
        μ, the least dynamic friction coefficient over the object–hand geometry pairs.

    Raises:
        ValueError: no pair of the object's and the hands' geometries has friction properties.
    """
    def frictions(body):
        for g in plant.GetCollisionGeometriesForBody(body):
            props = inspector.GetProximityProperties(g)
            if props is not None and props.HasProperty("material", "coulomb_friction"):
                yield props.GetProperty("material", "coulomb_friction")
    hands = [f for b in hand_bodies for f in frictions(plant.get_body(b))]
    mu = [CalcContactFrictionFromSurfaceProperties(a, b).dynamic_friction()
          for a in frictions(object_body) for b in hands]
    if not mu:
        raise ValueError(f"no friction coefficient between {object_body.name()} and the hands' geometries")
    return min(mu)


def cross(a, b) -> np.ndarray:
    """a × b of two 3-vectors: np.cross's arithmetic (bit for bit) without its per-call overhead
    (17 µs against 1 µs here; φ_wc takes one per contact per tick).

    Args:
        a: A 3-vector.
        b: A 3-vector.

    Returns:
        a × b (3,).
    """
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm(a) -> float:
    """‖a‖ of a vector: np.linalg.norm's value (the square root of a·a) for a tenth of its cost.

    Args:
        a: A 1-D ndarray.

    Returns:
        ‖a‖.
    """
    return math.sqrt(a.dot(a))  # x.dot(x), as np.linalg.norm computes it


@dataclass(frozen=True)
class GraspState:
    """What φ_wc measures: per-hand squeeze, net wrench residual, closure.

    Attributes:
        squeeze_N: Side → the hand's squeeze Σ f·n, N (positive when pressing).
        residual_N: ρ_f, N.
        residual_Nm: ρ_m, N·m.
        closed: Wrench closure reached (module docstring).
        in_contact: Side → whether the hand presses on the object.
        moment_bound_Nm: ρ_m at most for closure, N·m (`WrenchClosure.moment_bound`).
    """

    squeeze_N: dict[str, float]
    residual_N: float
    residual_Nm: float
    closed: bool
    in_contact: dict[str, bool]
    moment_bound_Nm: float = math.nan  # ρ_m at most for closure (module doc)


@dataclass(frozen=True)
class _HandForces:
    f_W: np.ndarray  # total force of the hand on the object, in W (N)
    f_normal_W: np.ndarray  # its normal part, Σ (f·n) n over the contacts (N)
    moment_W: np.ndarray  # Σ (c − p_WO) × f^n (N·m)
    squeeze: float  # Σ f·n (N), positive when pressing
    centroid_W: np.ndarray  # Σ (f·n) c / Σ f·n, the normal forces' centroid (m; NaN: none)


class WrenchClosure(Primitive):
    """φ_wc over both hands (palm opposition) or one hand (three fingers), see the module doc.

    .. pydrake_system::

        name: WrenchClosure
        input_ports:
        - state
        - contact_results
        output_ports:
        - jacobian
        - error
        - value
        - hand_command
        - grasp

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``contact_results`` (input): abstract, the plant's `ContactResults`.
        - ``jacobian`` (output): abstract, a 7 × n ndarray bimanually (module docstring), one zero row for
          one hand (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of 7 (or 1).
        - ``value`` (output): vector of 1, ρ_f, N.
        - ``hand_command`` (output): vector, the hands' actuated joints' position commands (rad) from
          `HandPreshapes`, one hand after the other in the sides' order (sides × len(open)); it
          depends on the ``closing`` parameter only.
        - ``grasp`` (output): vector of 5: the squeeze of the first and second hand (N), ρ_f (N),
          ρ_m (N·m), closed ∈ {0, 1}.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        scene_graph_inspector: The scene graph's inspector (contact geometry → body).
        object_body: The grasped body.
        palms: Side → the hand's palm-surface frame (z: the palm normal), two sides in order
            (L first, R second; Dexter's "left", "right").
        hand_bodies: Side → the hand's body indices (their contacts with `object_body` are the
            grasp).
        hand: The hand model's preshapes and palm-normal links (both hands are the same model).
        hands: "both" (palm opposition with the two sides) or one side (a key of `palms`).
        parameters: Gains and closure bounds (default `WrenchClosureParameters()`).
        name: The system's name (default: unique, "wc" first).
        **overrides: Keyword overrides of `parameters`' fields (``residual_bound_N=...``).

    Raises:
        ValueError: `hands` is not "both" or a side; "both" with other than two sides; a side
            without bodies; a parameter not positive and finite; "both" where no geometry of the
            object and the hands has a friction coefficient.
        ControlError: A bad joint (`CommandedJoints.of`).
        TypeError: An override that is not a field of `WrenchClosureParameters`.
    """

    default_name = "wc"

    def __init__(self, plant: MultibodyPlant, joints, scene_graph_inspector: SceneGraphInspector,
                 object_body: RigidBody,
                 *, palms: Mapping[str, Frame], hand_bodies: Mapping[str, Sequence],
                 hand: HandPreshapes, hands: str = "both",
                 parameters: WrenchClosureParameters | None = None, name: str | None = None,
                 **overrides: float):
        super().__init__(plant, joints, name=name)
        all_sides = tuple(palms)
        if hands == "both":
            if len(all_sides) != 2:
                raise ValueError(f"hands='both' needs two palms, got {list(all_sides)}")
            self.sides = all_sides
        elif hands in all_sides:
            self.sides = (hands,)
        else:
            raise ValueError(f"hands must be 'both' or one of {list(all_sides)}, got {hands!r}")
        missing = [s for s in all_sides if s not in hand_bodies]
        if missing:
            raise ValueError(f"no hand bodies for side(s) {missing}")
        self.all_sides = all_sides
        self.bimanual = hands == "both"
        self.object_body = object_body
        self.hand = hand
        self.parameters = dataclasses.replace(parameters or WrenchClosureParameters(), **overrides)
        p = self.parameters
        self.squeeze_target, self.k_f, self.k_c, self.k_a = p.squeeze_target, p.k_f, p.k_c, p.k_a
        self.max_speed, self.approach_speed = p.max_speed, p.approach_speed
        self.residual_bound_N, self.residual_bound_Nm = p.residual_bound_N, p.residual_bound_Nm
        self.squeeze_tolerance = p.squeeze_tolerance
        self.friction_safety = p.friction_safety
        self._inspector = scene_graph_inspector
        self._hand_of_body = {}
        self.palms = {}
        for side in self.sides:
            self.palms[side] = palms[side]
            for b in hand_bodies[side]:
                self._hand_of_body[b] = side
        self._body_of_geometry: dict = {}
        # μ bounds the bimanual residual moment only (one hand: the fixed bound).
        self.friction = contact_friction(plant, scene_graph_inspector, object_body, [
            b for s in self.sides for b in hand_bodies[s]]) if self.bimanual else math.nan
        g_W = np.asarray(plant.gravity_field().gravity_vector(), float)
        self.object_weight_N = object_body.default_mass() * float(np.linalg.norm(g_W))
        self._up_W = -g_W / np.linalg.norm(g_W) if np.linalg.norm(g_W) > 0 else np.array([0.0, 0.0, 1.0])
        self._contacts_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._closing_index = self.DeclareNumericParameter(BasicVector([1.0]))
        # Depends on the parameter only: no feedthrough from contact_results, whose plant output
        # in turn depends on the hand command (the discrete plant's contact solve).
        self.DeclareVectorOutputPort(
            "hand_command", len(all_sides) * len(hand.open), self._calc_hand_command,
            prerequisites_of_calc={self.numeric_parameter_ticket(NumericParameterIndex(self._closing_index))})
        self.DeclareVectorOutputPort("grasp", 6, self._calc_grasp)
        self._contacts: ContactResults | None = None
        self._grasp_key: bytes | None = None  # the input `_grasp_memo` was computed at
        self._grasp_memo: tuple[dict, GraspState] | None = None

    # Parameters and extra inputs ----------------------------------------------------------------
    def set_closing(self, root_context: Context, closing: bool) -> None:
        """One hand: open preshape (False) or close the fingers (True). No effect bimanually.

        Args:
            root_context: The diagram's root context (or this system's).
            closing: Close the fingers.
        """
        context = self.GetMyMutableContextFromRoot(root_context)
        context.get_mutable_numeric_parameter(self._closing_index).SetAtIndex(0, float(closing))

    def prepare(self, context) -> None:
        """Read the ``contact_results`` input for `compute_task`.

        Args:
            context: This system's context.
        """
        self._contacts = self._contacts_port.Eval(context)

    # Contact forces -----------------------------------------------------------------------------
    def _body(self, geometry_id):
        body = self._body_of_geometry.get(geometry_id)
        if body is None:
            body = self.plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry_id)).index()
            self._body_of_geometry[geometry_id] = body
        return body

    def _contact_list(self, contacts: ContactResults):
        """(hand side, hand body, force on the object f_Oc_W, contact point p_WC) per contact."""
        out = []
        target = self.object_body.index()
        for i in range(contacts.num_hydroelastic_contacts()):
            info = contacts.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            body_A, body_B = self._body(surface.id_M()), self._body(surface.id_N())
            # The force on body A (geometry M's body), read only for a hand–object contact.
            if body_A == target and body_B in self._hand_of_body:
                out.append((self._hand_of_body[body_B], body_B, info.F_Ac_W().translational(),
                            surface.centroid()))
            elif body_B == target and body_A in self._hand_of_body:
                out.append((self._hand_of_body[body_A], body_A, -info.F_Ac_W().translational(),
                            surface.centroid()))
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            body_A, body_B = info.bodyA_index(), info.bodyB_index()
            # The force on body B, read only for a hand–object contact.
            if body_B == target and body_A in self._hand_of_body:
                out.append((self._hand_of_body[body_A], body_A, info.contact_force(),
                            info.contact_point()))
            elif body_A == target and body_B in self._hand_of_body:
                out.append((self._hand_of_body[body_B], body_B, -info.contact_force(),
                            info.contact_point()))
        return out

    def _normal_W(self, plant_context, side: str, body_index) -> np.ndarray:
        """The contact normal of a hand body, pointing at the object: the palm normal for the palm
        and knuckles, the closing side (+y) of a finger link."""
        body = self.plant.get_body(body_index)
        if self.bimanual or body.name() in self.hand.palm_normal_links:
            R_WP = self.plant.CalcRelativeRotationMatrix(
                plant_context, self.plant.world_frame(), self.palms[side])
            return R_WP.matrix()[:, 2].copy()
        return self.plant.EvalBodyPoseInWorld(plant_context, body).rotation().matrix()[:, 1].copy()

    def hand_forces(self, plant_context, contacts: ContactResults) -> dict[str, _HandForces]:
        """Per hand, the forces it applies on the object, summed over its contacts.

        Args:
            plant_context: A plant context at the configuration of `contacts`.
            contacts: The plant's contact results.

        Returns:
            Side → the hand's total force f_W and its normal part (N, in W), the moment Σ (c − p_WO) ×
            f^n (N·m) and the squeeze Σ f·n (N).
        """
        p_WO = self.plant.EvalBodyPoseInWorld(plant_context, self.object_body).translation()
        acc = {s: [np.zeros(3), np.zeros(3), np.zeros(3), 0.0, np.zeros(3)] for s in self.sides}
        normals = {}  # one per hand body: its several contact patches share it
        for side, body, f, p_WC in self._contact_list(contacts):
            n = normals.get(body)
            if n is None:
                n = normals[body] = self._normal_W(plant_context, side, body)
            f_dot_n = float(f @ n)
            f_n = f_dot_n * n
            a = acc[side]
            a[0] += f
            a[1] += f_n
            a[2] += cross(p_WC - p_WO, f_n)
            a[3] += f_dot_n
            a[4] += f_dot_n * p_WC
        return {s: _HandForces(*a[:4], a[4] / a[3] if a[3] > 0 else np.full(3, math.nan))
                for s, a in acc.items()}

    def moment_bound(self, forces: dict[str, _HandForces]) -> float:
        """The residual moment the grasp resists (N·m, module doc).

        Args:
            forces: Side → the hand's forces on the object (`hand_forces`).

        Returns:
            Bimanually d·a from the contacts, a the couple's force at which a hand's friction
            reaches μ·F_min/s (0 where a hand does not press or the squeeze cannot carry the
            weight); one hand the fixed `residual_bound_Nm`.
        """
        if not self.bimanual:
            return self.residual_bound_Nm
        left, right = (forces[s] for s in self.sides)
        if not (left.squeeze > 0 and right.squeeze > 0):
            return 0.0
        n = left.f_normal_W / left.squeeze  # the first hand's normal force, unit, toward R
        d = float(n @ (right.centroid_W - left.centroid_W))
        friction = self.friction * min(left.squeeze, right.squeeze) / self.friction_safety
        half_weight = 0.5 * self.object_weight_N
        if not (d > 0 and friction > half_weight):
            return 0.0
        moment = left.moment_W + right.moment_W
        size = norm(moment)
        # c: how far the couple's forces, along (ρ_m × n)/d, lie along the weight (1: the worst).
        c = abs(float(self._up_W @ cross(moment / size, n))) if size > 0 else 1.0
        a = -half_weight * c + math.sqrt(half_weight ** 2 * (c * c - 1.0) + friction ** 2)
        return d * a

    def grasp_state_from(self, forces: dict[str, _HandForces]) -> GraspState:
        """The grasp diagnostics from the hands' forces.

        Args:
            forces: `hand_forces`' result.

        Returns:
            The squeeze per hand, ρ_f, ρ_m, contact per hand and closure.
        """
        residual_N = norm(sum(f.f_normal_W for f in forces.values()))
        residual_Nm = norm(sum(f.moment_W for f in forces.values()))
        squeeze = {s: f.squeeze for s, f in forces.items()}
        in_contact = {s: f.squeeze > 0.25 * self.squeeze_target if self.bimanual else f.squeeze > 0.5
                      for s, f in forces.items()}
        bound = self.moment_bound(forces)
        closed = all(in_contact.values()) and residual_N <= self.residual_bound_N \
            and residual_Nm <= bound
        if self.bimanual:
            mean = sum(squeeze.values()) / len(squeeze)
            closed = closed and abs(mean - self.squeeze_target) <= \
                self.squeeze_tolerance * self.squeeze_target
        return GraspState(squeeze, residual_N, residual_Nm, bool(closed), in_contact, bound)

    def grasp_state(self, context: Context) -> GraspState:
        """The grasp diagnostics at `context`.

        Args:
            context: This system's context or the root one.

        Returns:
            The grasp state, as the ``grasp`` port reports it.
        """
        return self._grasp_at(self._own_context(context))[1]

    def _grasp_at(self, context: Context) -> tuple[dict, GraspState]:
        x, key = self._input_key(context)
        if key != self._grasp_key:
            self._grasp(self._prepared(context, x, key))
            self._input_in_progress = None
        return self._grasp_memo

    def _grasp(self, plant_context) -> tuple[dict, GraspState]:
        """(hand forces, grasp state) at the input being computed, once per input: the task,
        the ``value`` and ``grasp`` ports and `grasp_state` share them."""
        key = self._input_in_progress
        if key is None or key != self._grasp_key:
            forces = self.hand_forces(plant_context, self._contacts)
            self._grasp_memo = (forces, self.grasp_state_from(forces))
            self._grasp_key = key
        return self._grasp_memo

    def compute_value(self, plant_context) -> float:
        """ρ_f, the task's value, from the contact forces alone (no Jacobians).

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            ρ_f, N.
        """
        return self._grasp(plant_context)[1].residual_N

    def _own_context(self, context: Context) -> Context:
        try:
            return self.GetMyContextFromRoot(context)
        except RuntimeError:
            return context

    # The task -----------------------------------------------------------------------------------
    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: bimanually the seven rows of the module docstring, one zero row for
        one hand.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is ρ_f, N.
        """
        forces, state = self._grasp(plant_context)
        if not self.bimanual:
            return Task(np.zeros((1, self.num_joints)), np.zeros(1), state.residual_N)
        W = self.plant.world_frame()
        L, R = (self.palms[s] for s in self.sides)
        X_WL = self.plant.CalcRelativeTransform(plant_context, W, L)
        X_WR = self.plant.CalcRelativeTransform(plant_context, W, R)
        z_L, z_R = X_WL.rotation().matrix()[:, 2], X_WR.rotation().matrix()[:, 2]
        n = (z_L - z_R) / norm(z_L - z_R)
        t1 = cross(n, (0.0, 0.0, 1.0))
        if norm(t1) < 0.1:
            t1 = cross(n, (1.0, 0.0, 0.0))
        t1 /= norm(t1)
        t2 = cross(n, t1)
        # J_LR: spatial velocity of R's origin measured in L, expressed in W.
        J_LR = self.commanded_columns(self.plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, R, np.zeros(3), L, W))
        Jv_WL, Jv_WR = (self.commanded_columns(self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, F, np.zeros(3), W, W)) for F in (L, R))
        p_LR_W = X_WR.translation() - X_WL.translation()
        f_sq = 0.5 * sum(f.squeeze for f in forces.values())
        f_net = float(n @ sum(f.f_normal_W for f in forces.values()))
        m = self.max_speed
        clip = lambda v: float(min(max(v, -m), m))  # noqa: E731  np.clip's value (NaN kept)
        # Before any contact, close at the approach speed; after, the force loop. Its gains are
        # bounded by stability of the sampled loop: k·K_contact·T < 2 at T = 5 ms, and the
        # palm-box stiffness K in series with the arms' PD is ~1e5 N/m (k_c = 4e-3 chattered).
        closing = -self.approach_speed if f_sq <= 0.0 else -self.k_f * (self.squeeze_target - f_sq)
        J = np.empty((7, J_LR.shape[1]))  # np.vstack's rows, without its per-call cost
        J[:3] = J_LR[:3]
        J[3], J[4], J[5] = t1 @ J_LR[3:], t2 @ J_LR[3:], n @ J_LR[3:]
        J[6] = n @ (Jv_WL + Jv_WR) / 2
        e = np.array([*(self.k_a * cross(z_R, -z_L)),
                      -self.k_a * (t1 @ p_LR_W), -self.k_a * (t2 @ p_LR_W),
                      clip(closing),
                      clip(-self.k_c * f_net)])
        return Task(J, e, state.residual_N)

    # Outputs ------------------------------------------------------------------------------------
    def _calc_hand_command(self, context, output) -> None:
        closing = context.get_numeric_parameter(self._closing_index).GetAtIndex(0) > 0.5
        hand = self.hand
        grasping = hand.paddle if self.bimanual else (hand.closed if closing else hand.open)
        output.SetFromVector(np.concatenate([grasping if side in self.sides else hand.open
                                             for side in self.all_sides]))

    def _calc_grasp(self, context, output) -> None:
        s = self._grasp_at(context)[1]
        first, second = (self.all_sides + (None,))[:2]
        output.SetFromVector([s.squeeze_N.get(first, 0.0), s.squeeze_N.get(second, 0.0),
                              s.residual_N, s.residual_Nm, float(s.closed), s.moment_bound_Nm])
