"""A one-handed grasp of the small object (the set-up of the paper's Fig. 6a), in simulation.

Fig. 6(a) shows the MoL rising under φ_R3 "while grasping a small object" with one hand; the paper
does not say how that object was grasped. Our reading, as plain data out:

1. the scenario: the 7 cm cube (`small_object`) alone on the table (``box: false``) at the
   scenario's default pose, (0.41, 0.25) m, 6 cm behind the table's front edge in front of the LEFT
   hand, yawed −0.52 rad (−30°) so that the hand meets it along the left forearm's natural
   direction (pointing straight forward, yaw 0, drives the wrist's j6 into its limit);
2. the robot localizes the cube from rendered stereo images (`small_object_fix`: position and yaw,
   the head looking around until the cube is whole in both views); the reach aims at that
   estimate, never at the plant's pose of the cube (which only scores it: ``localization_error_m``);
3. the reach (R1 = φ_rom ◁ φ_kc ◁ φ_pos ◁ φ_obs, Eq. 9, on the left arm only: φ_pos on the left
   hand's grasp frame G, φ_kc on the left arm's κ_m, φ_rom on the left arm's joints, so the right
   arm's command is zero and it holds still) to a pre-grasp `PREGRASP_HEIGHT` above the grasp
   pose, then straight down onto it. The hand's approach axis is the cube's +x axis (horizontal),
   its x axis up, so F1 (above) and F2 (below) oppose F3 across the cube's ±y faces and all
   three close in horizontal planes;
4. φ_wc with ``hands="left"`` (`WrenchClosure`): the fingers close (spread 0) under the hand's
   position PD saturated at its joint effort (≈ 14 N per fingertip); its task is one zero row, so
   while it alone is active the arm holds still; wrench closure is its ``closed`` for
   `CLOSED_HOLD_S`, with ρ_f ≤ `RESIDUAL_BOUND_N` (10% of the grip, as bimanually);
5. the arm moves for `move_duration` s carrying the object: `LIFT` up under R1 ◁ φ_wc (φ_pos on a
   lifted target), then φ_rom ◁ φ_kc ◁ φ_obs ◁ φ_wc (as φ_cg, Eq. 12, one-handed) reconditions the
   arm. Held: the cube moved less than `SLIP_BOUND` relative to the palm and is off the table.

Why from the side near the edge: the BarrettHand's fingers reach 11.5 cm beyond the palm face, so a
top-down grasp of a 7 cm cube on the table would drive the fingertips into the table. Grasped from
behind, the fingers pass 1 cm above the table top while the hand's housing (radius 4.5 cm) stays
beyond the table's front edge (x = 0.35 m). For the same reason this experiment's φ_obs keeps a
`OBS_CLEARANCE` = 5 mm shell instead of the standard 3 cm (which would not let a finger pass 1 cm
above the table); its other settings are the standard ones.

Continuing from the grasped state: `grasp_small_object(extra_laws=...)` builds the diagram with
further laws (e.g. ``{"R3wc": "rom <| kc <| vc <| obs <| wc"}``, φ_R3 ◁ φ_wc for Fig. 6a; φ_vc's
feature is what the robot believes of the cube once it holds it: the grasp-time stereo estimate
of its centre, fixed in the left palm when wrench closure is reached, as the two-handed
inspection fixes the box's), reaches
and closes, and returns a `GraspedSmallObject` (station, context, simulator) to select a law on and
advance; `run_one_handed_grasp(..., extra_laws=..., keep_simulation=True)` returns it too, in
`.grasped`, after the move phase.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context

from dexter_drake.control.law.language import parse_law
from dexter_drake.control.law.registry import PrimitiveRegistry
from dexter_drake.control.primitives.position import PointTarget
from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.controlled_station import ControlledStation, build_controlled_station
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.phases.grasp import KC_GAIN, advance_until, advance_until_closed
from dexter_drake.phases.small_object_fix import localize_small_object

GRASP_DEPTH = 0.155  # m from the hand's mount along its approach axis to the cube's centre
AXIS_ABOVE_CENTRE = 0.010  # m: the hand's axis above the cube's centre (F2 1 cm above the table)
PREGRASP_HEIGHT = 0.08  # m above the grasp pose
LIFT = 0.10  # m
LIFT_S = 2.0  # s of the move phase spent lifting under R1 ◁ φ_wc; the rest under the φ_cg form
OBS_CLEARANCE = 0.005  # m (standard φ_obs: 0.03)
REACH_TOLERANCE = 0.003  # m
REACH_TIMEOUT = 8.0  # s per reach target
CLOSE_TIMEOUT = 3.0  # s
CLOSED_HOLD_S = 0.3  # s
SLIP_BOUND = 0.005  # m
# ρ_f bound: 10% of the fingers' ≈ 50 N total normal force (the bimanual bound is 10% of 15 N).
RESIDUAL_BOUND_N = 5.0
LIFT_MIN = 0.02  # m off the table at the end of the move phase

LAWS = {
    "reach": "rom <| kc <| pos <| obs",  # R1, Eq. 9 (left arm)
    "close": "wc",  # fingers close, the arm holds still
    "lift": "rom <| kc <| pos <| obs <| wc",  # R1 ◁ φ_wc
    "hold": "rom <| kc <| obs <| wc",  # φ_R2 ◁ φ_wc, one-handed
}


def one_handed_scenario() -> Scenario:
    """The default scenario (small object at its default pose) with the box removed."""
    s = Scenario()
    s.box, s.small_object = False, True
    return s


def grasp_pose(X_WO: RigidTransform, height: float = 0.0) -> RigidTransform:
    """X_WG of the left hand's grasp frame G (the mount, offset GRASP_DEPTH along +z_hand) on the
    cube O (only its yaw is used): the approach axis z_G = +x_O, x_G = +z_W (F1 above F2),
    y_G = −y_O (F3 on the cube's −y face, F1/F2 on its +y face)."""
    R = X_WO.rotation().matrix()
    x_O = np.array([R[0, 0], R[1, 0], 0.0]) / np.hypot(R[0, 0], R[1, 0])
    z_W = np.array([0.0, 0.0, 1.0])
    R_WG = RotationMatrix(np.column_stack([z_W, np.cross(x_O, z_W), x_O]))
    return RigidTransform(R_WG, X_WO.translation() + [0.0, 0.0, AXIS_ABOVE_CENTRE + height])


def _cube_pos(station):
    dexter = DexterControl(station.plant)
    return dexter.pos([PointTarget(dexter.hand_frame("left", "mount"), (0.0, 0.0, GRASP_DEPTH),
                                   orientation=True)])


def _cube_wc(station):
    return DexterControl(station.plant).wc(station.scene_graph.model_inspector(), station.small_object,
                                           hands="left", residual_bound_N=RESIDUAL_BOUND_N)


def _cube_vc(station):
    dexter = DexterControl(station.plant)
    return dexter.vc(dexter.hand_frame("left", "mount"), [0.0, 0.0, GRASP_DEPTH])


ONE_HANDED_PRIMITIVES = PrimitiveRegistry({
    "kc": lambda station: DexterControl(station.plant).kc("left", gain=KC_GAIN),
    "rom": lambda station: DexterControl(station.plant).rom("left"),
    "pos": _cube_pos,
    "wc": _cube_wc,
    "obs": lambda station: DexterControl(station.plant).obs(clearance=OBS_CLEARANCE),
    "vc": _cube_vc,
})
"""The primitives of this experiment by law name: the left arm's (module docstring)."""


@dataclass
class GraspedSmallObject:
    """The live simulation after the fingers closed: continue with `cs.select(context, law)` and
    `simulator.AdvanceTo(t)`. `t_closed` is the time wrench closure was reached."""

    cs: ControlledStation
    context: Context
    simulator: Simulator
    t_closed: float


@dataclass
class OneHandedTrial:
    """One one-handed grasp: times in s, lengths in m; series from the start of the move phase."""

    held: bool = False
    reason: str = ""
    object_position: list[float] = field(default_factory=list)  # true, at the start (scoring)
    object_position_estimate: list[float] = field(default_factory=list)  # stereo, what it reached for
    object_yaw_estimate: float = math.nan  # rad
    localization_error_m: float = math.nan  # |estimate − true| (scoring)
    yaw_error_rad: float = math.nan  # modulo a quarter turn (scoring)
    p_PO_believed: list[float] = field(default_factory=list)  # the estimate in the palm at closure
    reach_time: float = math.nan
    closure_time: float = math.nan
    residual_N: float = math.nan
    residual_Nm: float = math.nan
    max_slip_m: float = math.nan  # the cube's displacement in the palm frame since closure
    lift_m: float = math.nan  # the cube's height above its resting height at the end
    t: list[float] = field(default_factory=list)
    object_z: list[float] = field(default_factory=list)
    slip_m: list[float] = field(default_factory=list)
    mom_left: list[float] = field(default_factory=list)
    wall_s: float = 0.0
    sim_s: float = 0.0
    # The live simulation for later laws (not plain data: left out of to_dict()).
    grasped: GraspedSmallObject | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return {f.name: copy.deepcopy(getattr(self, f.name)) for f in fields(self) if f.name != "grasped"}


def build_one_handed_station(scenario: Scenario | None = None,
                             extra_laws: Mapping[str, str] | None = None, **kwargs) -> ControlledStation:
    """The controlled station with LAWS and `extra_laws` (name → law string); `kwargs` go to
    `build_controlled_station` (control_period, meshcat, …)."""
    laws = {n: parse_law(text) for n, text in {**LAWS, **(extra_laws or {})}.items()}
    return build_controlled_station(laws, ONE_HANDED_PRIMITIVES, scenario or one_handed_scenario(),
                                    **kwargs)


class GraspFailed(RuntimeError):
    """The reach or the closure did not complete; the message is the trial's reason."""


def grasp_small_object(scenario: Scenario | None = None, extra_laws: Mapping[str, str] | None = None,
                       trial: OneHandedTrial | None = None, **kwargs) -> GraspedSmallObject:
    """Steps 2–4: localize the cube, reach to the estimate and close the left hand on it; raise
    GraspFailed otherwise. Then φ_vc's feature is the estimate fixed in the palm."""
    trial = trial if trial is not None else OneHandedTrial()
    scenario = scenario or one_handed_scenario()
    try:
        fix = localize_small_object(scenario)
    except ValueError as e:
        raise GraspFailed(str(e)) from e
    trial.object_position_estimate = fix.p_WO_estimate.tolist()
    trial.object_yaw_estimate = fix.yaw_estimate
    trial.localization_error_m, trial.yaw_error_rad = fix.error_m, fix.yaw_error_rad
    cs = build_one_handed_station(scenario, extra_laws, **kwargs)
    context = cs.create_context()
    plant, station = cs.plant, cs.station
    plant_context = cs.plant_context(context)
    pos, wc = cs.primitives["pos"], cs.primitives["wc"]
    pos_context = pos.GetMyMutableContextFromRoot(context)
    wc.set_closing(context, False)
    # Scoring only: the plant's pose of the cube.
    X_WO_true = plant.EvalBodyPoseInWorld(plant_context, station.small_object)
    trial.object_position = X_WO_true.translation().tolist()
    X_WO = fix.X_WO_estimate  # what the robot reaches for
    simulator = Simulator(cs.diagram, context)
    cs.select(context, "reach")
    for height in (PREGRASP_HEIGHT, 0.0):
        target = grasp_pose(X_WO, height)
        pos.GetInputPort("reference").FixValue(pos_context, [target])

        def reached(target=target):
            return np.linalg.norm(pos.point_positions(plant_context)[0] - target.translation()) \
                < REACH_TOLERANCE
        if not advance_until(simulator, reached, REACH_TIMEOUT):
            d = np.linalg.norm(pos.point_positions(plant_context)[0] - target.translation())
            raise GraspFailed(f"reach not completed: the grasp frame is {1e3 * d:.0f} mm from its "
                              f"{'pre-grasp' if height else 'grasp'} target after {REACH_TIMEOUT:.0f} s")
    trial.reach_time = context.get_time()
    cs.select(context, "close")
    wc.set_closing(context, True)
    if not advance_until_closed(simulator, wc, CLOSE_TIMEOUT, CLOSED_HOLD_S):
        g = wc.grasp_state(context)
        raise GraspFailed(f"no wrench closure in {CLOSE_TIMEOUT:.0f} s: squeeze {g.squeeze_N['left']:.1f} N, "
                          f"residual {g.residual_N:.2f} N, {g.residual_Nm:.3f} N·m")
    g = wc.grasp_state(context)
    trial.closure_time = context.get_time()
    trial.residual_N, trial.residual_Nm = g.residual_N, g.residual_Nm
    # From now on the robot believes the cube moves with the left palm P, where the stereo estimate
    # was when the grasp closed.
    palm = plant.GetFrameByName("palm_surface", station.indices.hand("left"))
    p_PO = plant.CalcRelativeTransform(plant_context, plant.world_frame(), palm).inverse() @ fix.p_WO_estimate
    trial.p_PO_believed = p_PO.tolist()
    if "vc" in cs.primitives:
        cs.primitives["vc"].set_feature(palm, p_PO)
    return GraspedSmallObject(cs, context, simulator, context.get_time())


def object_in_palm(cs: ControlledStation, plant_context) -> np.ndarray:
    """p_PO: the cube's centre in the left palm_surface frame P (m)."""
    plant = cs.plant
    palm = plant.GetFrameByName("palm_surface", cs.station.indices.hand("left"))
    X_WP = plant.CalcRelativeTransform(plant_context, plant.world_frame(), palm)
    return X_WP.inverse() @ plant.EvalBodyPoseInWorld(plant_context, cs.station.small_object).translation()


def run_one_handed_grasp(scenario: Scenario | None = None, move_duration: float = 5.0,
                         extra_laws: Mapping[str, str] | None = None, keep_simulation: bool = False,
                         **kwargs) -> OneHandedTrial:
    """Reach, close the left hand on the cube, lift and recondition the arm for `move_duration` s;
    the record (plain data, `to_dict()`), with the live simulation in `.grasped` if
    `keep_simulation` (e.g. to run an `extra_laws` law next)."""
    wall0 = time.perf_counter()
    trial = OneHandedTrial()
    try:
        grasped = grasp_small_object(scenario, extra_laws, trial, **kwargs)
    except GraspFailed as e:
        trial.reason, trial.wall_s = str(e), time.perf_counter() - wall0
        return trial
    cs, context, simulator = grasped.cs, grasped.context, grasped.simulator
    plant_context = cs.plant_context(context)
    rest_z = trial.object_position[2]
    pos = cs.primitives["pos"]
    X_WG = cs.plant.CalcRelativeTransform(plant_context, cs.plant.world_frame(), pos.frames[0])
    lifted = RigidTransform(X_WG.rotation(), X_WG @ np.array([0.0, 0.0, GRASP_DEPTH]) + [0, 0, LIFT])
    pos.GetInputPort("reference").FixValue(pos.GetMyMutableContextFromRoot(context), [lifted])
    p0 = object_in_palm(cs, plant_context)
    t0 = context.get_time()
    kc = cs.primitives["kc"]
    for law, until in (("lift", t0 + min(LIFT_S, move_duration)), ("hold", t0 + move_duration)):
        cs.select(context, law)
        while context.get_time() < until - 1e-9:
            simulator.AdvanceTo(min(context.get_time() + 0.05, until))
            trial.t.append(context.get_time() - t0)
            trial.object_z.append(float(cs.plant.EvalBodyPoseInWorld(
                plant_context, cs.station.small_object).translation()[2]))
            trial.slip_m.append(float(np.linalg.norm(object_in_palm(cs, plant_context) - p0)))
            trial.mom_left.append(float(kc.arm_manipulability(plant_context)[0]))
    trial.max_slip_m = max(trial.slip_m)
    trial.lift_m = trial.object_z[-1] - rest_z
    trial.sim_s, trial.wall_s = context.get_time(), time.perf_counter() - wall0
    in_contact = cs.primitives["wc"].grasp_state(context).in_contact["left"]
    if not in_contact:
        trial.reason = "dropped: the hand lost contact with the cube"
    elif trial.max_slip_m >= SLIP_BOUND:
        trial.reason = f"slipped {1e3 * trial.max_slip_m:.1f} mm in the hand"
    elif trial.lift_m < LIFT_MIN:
        trial.reason = f"not lifted: the cube is {1e3 * trial.lift_m:.0f} mm above its resting height"
    else:
        trial.held = True
    if keep_simulation:
        trial.grasped = grasped
    return trial
