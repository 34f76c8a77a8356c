"""φ_obs (Sec. V-B, ref. [19]): the potential's gradient, and collision avoidance in closed loop."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Sphere
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from dexter_drake.control.composers.prioritized import prioritized_velocity
from dexter_drake.control.primitives.collision import CollisionAvoidance, repulsive_potential
from dexter_drake.control.primitives.primitive import Primitive, Task
from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.robot import commanded_velocity_limits
from dexter_drake.dexter.scenario import READY, TABLE_TOP_Z, Scenario
from dexter_drake.dexter.station import build_station

THRESHOLD = 0.01  # m: no monitored pair may come closer than this with φ_obs superior


# The potential and its gradient ---------------------------------------------------------------
def test_repulsive_potential_is_c1_and_vanishes_beyond_d0():
    d = np.array([-0.01, 0.0, 0.001, 0.02, 0.0999, 0.1, 0.2])
    U, dU = repulsive_potential(d, d0=0.1, eta=1.0)
    assert U[-1] == U[-2] == 0.0 and dU[-1] == dU[-2] == 0.0
    assert np.all(np.diff(U[:5]) < 0)  # decreasing up to d0, through the floor too
    h = 1e-7
    for x in (0.02, 0.05, 0.0005):  # across the tangent-line floor too
        Up, _ = repulsive_potential(x + h, 0.1, 1.0)
        Um, _ = repulsive_potential(x - h, 0.1, 1.0)
        assert (Up - Um) / (2 * h) == pytest.approx(repulsive_potential(x, 0.1, 1.0)[1], rel=1e-6)


def _closed_form(shape_A, shape_B) -> bool:
    """Pairs Drake computes in closed form (box–box, sphere–anything); the others (capsule or
    cylinder against a box or another capsule) go through FCL's GJK/EPA, whose witness points
    carry a solver tolerance."""
    return isinstance(shape_A, Sphere) or isinstance(shape_B, Sphere) or (
        isinstance(shape_A, Box) and isinstance(shape_B, Box)
    )


def test_potential_gradient_matches_central_differences(station):
    """∇ΣU against central differences of ΣU re-evaluated by the scene graph at q ± h e_j.

    Configurations: random postures of both arms and the head (uniform in the joint limits),
    kept when some monitored pair is within d0 and none closer than 5 mm (the potential's floor is
    1 mm); h = 1e-6 rad. Honest split, measured here (Drake 1.51.1):

    - every monitored pair closed-form (box–box, sphere–anything): the gradient matches to
      relative ~1e-10 (median); asserted < 1e-6 on ≥ 95% (a change of closest features within ±h
      would break it);
    - some pair with a capsule or cylinder (the arm links, the hand's housing, the arm bases):
      Drake computes these through FCL's GJK/EPA, and its witness points/normal are not exactly
      the ones of its own distance function d(q) (the error is in the analytic side: it does not
      change between h = 1e-6 and 1e-7). Typical relative error 1e-4 .. 1e-3, occasionally O(1)
      for cylinder–box pairs. Asserted: median < 1e-3, ≥ 90% < 1e-2.

    Sample: 120 closed-form and 100 GJK configurations (the first drawn; ~8 s).
    """
    plant, scene_graph, idx = station.plant, station.scene_graph, station.indices
    obs = DexterControl(plant).obs()
    context = station.create_context()
    plant_context = plant.GetMyContextFromRoot(context)
    sg_context = scene_graph.GetMyContextFromRoot(context)
    port = scene_graph.get_query_output_port()
    q0 = plant.GetPositions(plant_context).copy()
    ci = idx.commanded_q
    lo, hi = plant.GetPositionLowerLimits()[ci], plant.GetPositionUpperLimits()[ci]
    rng = np.random.default_rng(7)

    def potential(q):
        plant.SetPositions(plant_context, q)
        return obs.potential(plant_context, port.Eval(sg_context))

    exact, approximate, h = [], [], 1e-6
    start = time.perf_counter()
    # A fixed sample, not a time budget: the same configurations on a loaded or an idle machine.
    for _ in range(20000):
        if len(exact) >= 120 and len(approximate) >= 100:
            break
        q = q0.copy()
        q[ci] = rng.uniform(lo, hi)
        plant.SetPositions(plant_context, q)
        query = port.Eval(sg_context)
        pairs = obs.monitored_pairs(plant_context, query)
        if not pairs or min(p.distance for p in pairs) < 0.005:
            continue
        gradient = obs.potential_gradient(plant_context, query)
        inspector = query.inspector()
        closed = all(
            _closed_form(inspector.GetShape(r.id_A), inspector.GetShape(r.id_B))
            for r in query.ComputeSignedDistancePairwiseClosestPoints(obs.d0)
            if obs._geometry(inspector, r.id_A)[0].index() not in obs.ignored_bodies
            and obs._geometry(inspector, r.id_B)[0].index() not in obs.ignored_bodies
        )
        if not closed and len(approximate) >= 100:
            continue
        fd = np.empty(16)
        for j in range(16):
            step = np.zeros_like(q)
            step[ci[j]] = h
            fd[j] = (potential(q + step) - potential(q - step)) / (2 * h)
        error = np.linalg.norm(fd - gradient) / np.linalg.norm(gradient)
        (exact if closed else approximate).append(error)
    exact, approximate = np.array(exact), np.array(approximate)
    print(f"gradient check: {len(exact)} closed-form configurations (median rel. error "
          f"{np.median(exact):.1e}, {np.mean(exact < 1e-6):.1%} < 1e-6), {len(approximate)} with "
          f"GJK pairs (median {np.median(approximate):.1e}, {np.mean(approximate < 1e-2):.0%} < 1e-2)"
          f" in {time.perf_counter() - start:.1f} s")
    assert len(exact) >= 100 and len(approximate) >= 50
    assert np.mean(exact < 1e-6) >= 0.95
    assert np.median(approximate) < 1e-3 and np.mean(approximate < 1e-2) >= 0.90


# Closed loop in the station -------------------------------------------------------------------
class PalmPosition(Primitive):
    """φ_pos, inline: J = ∂p_WP/∂q (3 × 16) of the left palm's origin P, e = k (p_target − p_WP),
    its norm capped at v_max (m/s)."""

    def __init__(self, plant, p_target, gain=3.0, v_max=0.3):
        dexter = DexterControl(plant)
        super().__init__(plant, dexter.joints, name="pos")
        self.frame = plant.GetFrameByName("palm", dexter.indices.left_hand)
        self.p_target, self.gain, self.v_max = np.asarray(p_target), gain, v_max

    def compute_task(self, plant_context) -> Task:
        world = self.plant.world_frame()
        p_WP = self.frame.CalcPoseInWorld(plant_context).translation()
        J_WP = self.plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, self.frame, np.zeros(3), world, world
        )
        e = self.gain * (self.p_target - p_WP)
        e *= min(1.0, self.v_max / max(np.linalg.norm(e), 1e-12))
        return Task(self.commanded_columns(J_WP), e, float(np.linalg.norm(self.p_target - p_WP)))


class Composer(LeafSystem):
    """pos ◁ obs at 200 Hz (a zero-order hold on the command); logs the closest monitored pair."""

    def __init__(self, obs: CollisionAvoidance, use_obs: bool, period=0.005):
        super().__init__()
        self.obs, self.use_obs = obs, use_obs
        self.v_max = commanded_velocity_limits(obs.plant)
        self.plant_context = obs.plant.CreateDefaultContext()
        make = {"jacobian": lambda: AbstractValue.Make(np.zeros((0, 16))),
                "error": lambda: AbstractValue.Make(np.zeros(0))}
        self.ports = {f"{level}_{kind}": self.DeclareAbstractInputPort(f"{level}_{kind}", make[kind]())
                      for level in ("obs", "pos") for kind in ("jacobian", "error")}
        self.state = self.DeclareVectorInputPort("state", obs.plant.num_multibody_states())
        self.query = self.DeclareAbstractInputPort("query_object", obs._query_port.Allocate())
        self.command = self.DeclareDiscreteState(16)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("joint_velocity_command", self.command)
        self.log: list[tuple[float, float, str]] = []

    def _update(self, context, discrete_state):
        pos = (self.ports["pos_jacobian"].Eval(context), self.ports["pos_error"].Eval(context))
        tasks = [pos]
        if self.use_obs:
            tasks.insert(0, (self.ports["obs_jacobian"].Eval(context),
                             self.ports["obs_error"].Eval(context)))
        discrete_state.set_value(self.command, prioritized_velocity(tasks, v_max=self.v_max))
        self.obs.plant.SetPositionsAndVelocities(self.plant_context, self.state.Eval(context))
        pairs = self.obs.monitored_pairs(self.plant_context, self.query.Eval(context))
        if pairs:
            p = min(pairs, key=lambda p: p.distance)
            self.log.append((context.get_time(), p.distance, f"{p.name_A} – {p.name_B}"))


def _run(scenario: Scenario, target, use_obs: bool, duration: float):
    station = build_station(scenario)
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    plant = station.plant
    obs = builder.AddSystem(DexterControl(plant).obs())
    pos = builder.AddSystem(PalmPosition(plant, target(station)))
    composer = builder.AddSystem(Composer(obs, use_obs))
    for system in (obs, pos, composer):
        builder.Connect(station.diagram.GetOutputPort("state"), system.GetInputPort("state"))
    for system in (obs, composer):
        builder.Connect(station.diagram.GetOutputPort("query_object"),
                        system.GetInputPort("query_object"))
    for level, system in (("obs", obs), ("pos", pos)):
        for kind in ("jacobian", "error"):
            builder.Connect(system.GetOutputPort(kind), composer.GetInputPort(f"{level}_{kind}"))
    builder.Connect(composer.get_output_port(), station.diagram.GetInputPort("joint_velocity_command"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.reset_integrator(context)
    station.diagram.GetInputPort("hand_position_command").FixValue(
        station.diagram.GetMyMutableContextFromRoot(context), BasicVector(np.zeros(8)))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(duration)
    log = composer.log
    closest = min(log, key=lambda r: r[1]) if log else (duration, np.inf, "none")
    p_WP = plant.GetFrameByName("palm", station.indices.left_hand).CalcPoseInWorld(
        plant.GetMyContextFromRoot(context)).translation()
    return closest, p_WP


def _left_palm_into_table(station):
    p = station.plant.GetFrameByName("palm", station.indices.left_hand).CalcPoseInWorld(
        station.plant.GetMyContextFromRoot(station.create_context())).translation()
    return [p[0], p[1], TABLE_TOP_Z - 0.10]


def _left_palm_into_right_forearm(station):
    return station.plant.GetFrameByName("link5", station.indices.right_arm).CalcPoseInWorld(
        station.plant.GetMyContextFromRoot(station.create_context())).translation()


LOW = [READY[0] - 0.3, *READY[1:]]  # hands ~0.2 m above the table
INWARD = [READY[0], READY[1] + 0.5, *READY[2:]]  # hands ~0.55 m apart


@pytest.mark.slow
@pytest.mark.parametrize("case", [
    ("table", Scenario(left_arm_q=LOW, right_arm_q=LOW), _left_palm_into_table, 2.0),
    ("right arm", Scenario(left_arm_q=INWARD, right_arm_q=INWARD), _left_palm_into_right_forearm, 2.5),
], ids=["table", "right_arm"])
def test_obs_superior_keeps_clear_and_without_it_the_pull_collides(case):
    name, scenario, target, duration = case
    start = time.perf_counter()
    (t, d, pair), _ = _run(scenario, target, use_obs=True, duration=duration)
    (t_free, d_free, pair_free), _ = _run(scenario, target, use_obs=False, duration=duration)
    print(f"{name}: with φ_obs the closest pair is {pair} at {d * 1e3:.1f} mm (t = {t:.2f} s); "
          f"without it {pair_free} at {d_free * 1e3:.1f} mm (t = {t_free:.2f} s); "
          f"{time.perf_counter() - start:.1f} s wall")
    assert d > THRESHOLD
    assert d_free < THRESHOLD


def test_a_held_box_is_the_believed_one_fixed_in_the_palm(station):
    """hold(..., X_FB, size): φ_obs sees the box where the robot believes it is (fixed in the palm),
    not the true box body; its distance to the table and that distance's gradient follow the palm."""
    import itertools

    from pydrake.math import RigidTransform, RollPitchYaw

    from dexter_drake.dexter.scenario import BOX_SIZE

    plant, idx = station.plant, station.indices
    context = station.create_context()
    plant_context = plant.GetMyContextFromRoot(context)
    sg_context = station.scene_graph.GetMyContextFromRoot(context)
    port = station.scene_graph.get_query_output_port()
    palm = plant.GetFrameByName("palm_surface", idx.left_hand)
    X_WP = plant.CalcRelativeTransform(plant_context, plant.world_frame(), palm)
    # Tilted (one corner lowest), 0.25 m beside the true box, its centre 0.16 m above the table top.
    X_WB_believed = RigidTransform(RollPitchYaw(0.2, 0.3, 0.1), [0.65, 0.25, TABLE_TOP_Z + 0.16])
    corners = [X_WB_believed.multiply(0.5 * np.array(BOX_SIZE) * np.array(s))
               for s in itertools.product((-1, 1), repeat=3)]
    gap = min(c[2] for c in corners) - TABLE_TOP_Z
    hands = [plant.get_body(b) for h in (idx.left_hand, idx.right_hand) for b in plant.GetBodyIndices(h)]
    obs = DexterControl(plant).obs()
    obs.hold(station.box, palm, hands, X_FB=X_WP.inverse() @ X_WB_believed, size=BOX_SIZE)

    def table_pair(q):
        plant.SetPositions(plant_context, q)
        pairs = obs.monitored_pairs(plant_context, port.Eval(sg_context))
        assert not any(p.name_A.startswith("box") or p.name_B.startswith("box") for p in pairs)
        return min((p for p in pairs if p.name_A.startswith("believed") and "table" in p.name_B),
                   key=lambda p: p.distance)

    q0 = plant.GetPositions(plant_context).copy()
    pair = table_pair(q0)
    assert 0.0 < gap < obs.d0 and pair.distance == pytest.approx(gap, abs=1e-6)
    h, ci = 1e-6, idx.commanded_q
    for j in range(7):  # the left arm's joints move the palm, hence the believed box
        step = np.zeros_like(q0)
        step[ci[j]] = h
        fd = (table_pair(q0 + step).distance - table_pair(q0 - step).distance) / (2 * h)
        assert pair.gradient[j] == pytest.approx(fd, abs=1e-6)
    obs.let_go(station.box)
    plant.SetPositions(plant_context, q0)
    pairs = obs.monitored_pairs(plant_context, port.Eval(sg_context))
    assert not any(p.name_A.startswith("believed") for p in pairs)


def test_the_believed_box_broad_phase_finds_what_querying_every_point_finds(station):
    """`_nearest_to_lattice` (a broad phase, then only the lattice points near an obstacle) gives
    the per-point query's answer exactly — same geometries in the same order, same nearest point,
    same distance — at random believed poses near the table, the arms and the head."""
    from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

    from dexter_drake.dexter.scenario import BOX_SIZE

    plant, idx = station.plant, station.indices
    context = station.create_context()
    plant_context = plant.GetMyContextFromRoot(context)
    query = station.scene_graph.get_query_output_port().Eval(
        station.scene_graph.GetMyContextFromRoot(context))
    palm = plant.GetFrameByName("palm_surface", idx.left_hand)
    hands = [plant.get_body(b) for h in (idx.left_hand, idx.right_hand) for b in plant.GetBodyIndices(h)]
    X_PW = plant.CalcRelativeTransform(plant_context, palm, plant.world_frame())
    rng = np.random.default_rng(7)
    queried = 0
    for _ in range(40):
        p_WB = rng.uniform([0.3, -0.4, TABLE_TOP_Z], [0.8, 0.4, TABLE_TOP_Z + 0.7])
        R = RotationMatrix(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)))
        obs = DexterControl(plant).obs()
        obs.hold(station.box, palm, hands, X_FB=X_PW @ RigidTransform(R, p_WB), size=BOX_SIZE)
        frame, p_FS, skipped = next(iter(obs._believed.values()))
        p_WS = plant.CalcPointsPositions(plant_context, frame, p_FS.T, plant.world_frame()).T
        inspector = query.inspector()
        fast = obs._nearest_to_lattice(query, inspector, p_WS, skipped)
        full = obs._nearest_to_lattice_exhaustive(query, inspector, p_WS, skipped)
        assert list(fast) == list(full)
        assert all(fast[g][0] == full[g][0] and fast[g][1].distance == full[g][1].distance for g in full)
        queried += bool(full)
    assert queried >= 10  # most poses have some obstacle within d0
