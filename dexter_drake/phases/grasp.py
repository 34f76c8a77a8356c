"""Grasping the box and conditioning the grasp (paper Sec. VI-A/B, Figs. 3-5), in simulation.

The sequence of one trial, as plain data out:

1. start posture: the scenario's (READY: φ_rom's range centre with the shoulders pitched, because
   the centre itself is singular, κ_m = 0);
2. the box pose from `box_position_source(station, plant_context) -> RigidTransform` (default: the
   true pose from the plant; the stereo estimate plugs in here);
3. the reach (R1, Eq. 9) brings both ``palm_surface`` frames to `STANDOFF` outside the box's ±y
   faces (in the box's frame, so a yawed box is met square), palms facing the box, each hand's x
   axis down/up so the curled fingers stay clear of the table, and the hand's contact bars
   centred on the face (`palm_targets`, below) — or up to 50 mm above its centre where a wrist
   would otherwise lie beyond the arm's reach; a box no height brings within reach is not
   reached for (`arm_reach`, `grasp_targets`);
4. φ_wc alone until wrench closure (`WrenchClosure.closed` for `CLOSED_HOLD_S`);
5. φ_cg = φ_R2 ◁ φ_wc (Eq. 12) for `cg_duration` s, logging κ_m of each arm and their mean.

**Where the box rests on the palm.** With the fingers curled (`wrench_closure` paddle preshape)
the surfaces that touch the box are the tops of F1's and F2's proximal links and of F3's knuckle,
5.4 mm proud of the palm pad, which never touches: two 20 × 60 mm bars at ±25 mm across the palm
whose centre is 25 mm from the palm's origin toward F1/F2's side, and F3's 24 × 28 mm knuckle
40 mm to the other side; their area centroid is 11 mm from the palm's origin. The reach puts that
centroid (`grasp_geometry.contact_centre_P`, from the hand's collision geometry), not the palm's
origin, on the face's centre: F3's knuckle then bears on the box, and gravity's moment about the
bars (the box hanging behind them would swing about them when the squeeze dips) stays small.

The laws are the paper's: the reach is R1 = φ_rom ◁ φ_kc ◁ φ_pos ◁ φ_obs and the conditioning
φ_cg = φ_rom ◁ φ_kc ◁ φ_obs ◁ φ_wc. No upward bias is added: the box leaves the table because
the conditioning levels (κ_m, the joints' range of motion) improve as the hands rise — a finding,
not a tuning. The reach brings the palms into place and φ_wc alone closes the grasp before φ_cg.

**Keeping the squeeze under φ_cg.** φ_wc holds the palms' gap and relative pose to first order in
the commanded velocity: a command from φ_cg moves the arms only in the nullspace of φ_wc's rows at
the state it was computed for. A first-order lag on the command (the station's default smoothing,
τ = 50 ms) breaks that while the arms move: it applies a mixture of the commands of the last ~τ,
each in the nullspace of an earlier Jacobian, and the difference opened the gap faster than φ_wc's
force loop closed it — the squeeze fell to about half its target during the lift, one bar per hand
was left, and the box slid (docs/grasp_map.md). So the grasp station passes the command through
unfiltered (`COMMAND_TIME_CONSTANT`) and the switch to φ_cg ramps φ_cg's command in over
`CG_RAMP_S` from φ_wc's (`LawSwitch`): both meet φ_wc's rows at the current state, so each blend
does, and the arms' start is smooth (the step of the old switch unloaded a bar within 4 ms).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from dexter_drake.control.law.language import CG, R1, parse_law
from dexter_drake.control.law.registry import PrimitiveRegistry
from dexter_drake.control.primitives.manipulability import ManipulabilityController
from dexter_drake.control.primitives.wrench_closure import WrenchClosure
from dexter_drake.dexter.control import STANDARD_PRIMITIVES, DexterControl
from dexter_drake.dexter.controlled_station import ControlledStation, build_controlled_station
from dexter_drake.dexter.grasp_geometry import box_half_extents, grasp_targets
from dexter_drake.dexter.scenario import TABLE_TOP_Z, Scenario

REACH_LAW = str(R1)  # Eq. 9: rom <| kc <| pos <| obs
CG_LAW = str(CG)  # Eq. 12: rom <| kc <| obs <| wc
REACH_TOLERANCE = 0.005  # m, both palms within this of their targets ends the reach
REACH_TIMEOUT = 8.0  # s
CLOSE_TIMEOUT = 4.0  # s
CLOSED_HOLD_S = 0.3  # s of continuous closure that count as wrench closure
KC_GAIN = 5.0  # φ_kc's α (its level is the projected gradient α·N∇κ_m)
LIFT_MIN = 0.02  # m above the resting height that counts as lifted
SLIP_MAX = 0.005  # m: a held box moved less than this in the palms since the grasp closed
SETTLE_S = 0.5  # s after φ_cg starts before κ_m's monotonicity is checked (contact settling)
# The switch to φ_cg ramps its command in over CG_RAMP_S (`LawSwitch`) instead of a first-order lag
# on every command (COMMAND_TIME_CONSTANT = 0): the lag applies commands made for the Jacobians of
# 50 ms before, which opens the palms' gap while the arms move (module doc, "Keeping the squeeze").
CG_RAMP_S = 0.3  # s
COMMAND_TIME_CONSTANT = 0.0  # s




def true_box_pose(station, plant_context) -> RigidTransform:
    """The default box_position_source: the plant's own pose of the box."""
    return station.plant.EvalBodyPoseInWorld(plant_context, station.box)










def grasp_primitives(kc_gain: float = KC_GAIN) -> PrimitiveRegistry:
    """Dexter's standard primitives (`dexter.control.STANDARD_PRIMITIVES`) with φ_kc's gain α."""
    return STANDARD_PRIMITIVES.extended(
        kc=lambda station: DexterControl(station.plant).kc("both", gain=kc_gain))


@dataclass
class GraspTrial:
    """One trial of Sec. VI-A/B. Times in s, forces in N, lengths in m."""

    seed: int
    box_xy_yaw: list[float]
    reach_law: str
    cg_law: str
    held: bool = False
    reason: str = ""
    reach_time: float = math.nan
    closure_time: float = math.nan
    residual_N: float = math.nan  # net wrench residual ρ_f at closure
    residual_Nm: float = math.nan
    squeeze_N: list[float] = field(default_factory=list)  # left, right at closure
    max_slip_m: float = math.nan
    lift_m: float = math.nan  # final box height above its resting height
    min_squeeze_N: float = math.nan  # during φ_cg
    max_residual_cg_N: float = math.nan
    t: list[float] = field(default_factory=list)  # φ_cg time series, from its start
    mom_left: list[float] = field(default_factory=list)
    mom_right: list[float] = field(default_factory=list)
    mom_mean: list[float] = field(default_factory=list)
    box_xyz: list[list[float]] = field(default_factory=list)  # φ_cg, every 10th sample
    box_yaw: list[float] = field(default_factory=list)  # rad, the same samples
    elbows: dict[str, list[list[float]]] = field(default_factory=dict)  # arm link positions
    sim_s: float = 0.0
    wall_s: float = 0.0
    cg_sim_s: float = 0.0
    cg_wall_s: float = 0.0
    grasp_sim_s: float = 0.0  # reach + closure, from the start to wrench closure
    grasp_wall_s: float = 0.0  # the same, wall clock (the diagram's build excluded)
    grasp_cpu_s: float = 0.0  # the same, this process's CPU time
    cg_cpu_s: float = 0.0
    grasp_raise_m: float = 0.0  # the palms' height above the faces' centres (`arm_reach`)

    def to_dict(self) -> dict:
        return asdict(self)


def build_grasp_station(scenario: Scenario, reach_law: str = REACH_LAW, cg_law: str = CG_LAW,
                        kc_gain: float = KC_GAIN, control_period: float | None = None) -> ControlledStation:
    laws = {"reach": parse_law(reach_law), "wc": parse_law("wc"), "cg": parse_law(cg_law)}
    return build_controlled_station(laws, grasp_primitives(kc_gain), scenario,
                                    control_period=control_period,
                                    command_time_constant=COMMAND_TIME_CONSTANT)


def palm_error(pos, plant_context, targets: list[RigidTransform]) -> float:
    """The larger of the two palms' distances (m) from their reach targets (`pos`: φ_pos)."""
    return max(float(np.linalg.norm(p - X.translation()))
               for p, X in zip(pos.point_positions(plant_context), targets, strict=True))


def reach_failure(distance_m: float, timeout: float) -> str:
    """The `reason` of a reach that timed out."""
    return f"reach not completed: a palm is {1e3 * distance_m:.0f} mm from its target after {timeout:.1f} s"


def closure_failure(g, timeout: float = CLOSE_TIMEOUT) -> str:
    """The `reason` of a grasp that did not reach wrench closure (`g`: φ_wc's GraspState), with
    the residual moment the grasp resists (`WrenchClosure.moment_bound`) where known."""
    bound = f" (the grasp resists {g.moment_bound_Nm:.3f})" if math.isfinite(g.moment_bound_Nm) else ""
    return (f"no wrench closure in {timeout:.0f} s: squeeze {g.squeeze_N['left']:.1f}/"
            f"{g.squeeze_N['right']:.1f} N, residual {g.residual_N:.2f} N, {g.residual_Nm:.3f} N·m{bound}")


def hold_failure(in_contact: bool, lift_m: float, max_slip_m: float, phase: str = "φ_cg") -> str:
    """"" when the box is held — both hands pressing, lifted at least LIFT_MIN, moved less than
    SLIP_MAX in the palms since the grasp closed — else the `reason` naming `phase`."""
    if not in_contact:
        return f"dropped: a hand lost contact with the box under {phase}"
    if not lift_m >= LIFT_MIN:
        return f"not lifted: the box is {1e3 * lift_m:.0f} mm above the table at the end of {phase}"
    if not max_slip_m < SLIP_MAX:
        return f"slipped {1e3 * max_slip_m:.0f} mm during {phase} (the box moved in the palms)"
    return ""


def failed_stage(reason: str) -> str:
    """The stage a trial's `reason` (`grasp.run_grasp_trial`) names: "" (held), "reach" (R1 out of
    reach, or not completed), "wc" (no wrench closure), "cg" (dropped, not lifted or slipped under
    φ_cg) or "crashed"."""
    if not reason:
        return ""
    for prefix, stage in (("out of reach", "reach"), ("reach not completed", "reach"),
                          ("no wrench closure", "wc"), ("crashed", "crashed")):
        if reason.startswith(prefix):
            return stage
    return "cg"


def advance_until(simulator, until, timeout, step=0.05) -> bool:
    """Advance in `step`s until until() holds (True) or `timeout` s have passed (False)."""
    end = simulator.get_context().get_time() + timeout
    while simulator.get_context().get_time() < end - 1e-9:
        simulator.AdvanceTo(simulator.get_context().get_time() + step)
        if until():
            return True
    return False


def advance_until_closed(simulator, wc: WrenchClosure, timeout: float, hold_s: float = CLOSED_HOLD_S) -> bool:
    """Advance until φ_wc has reported wrench closure continuously for `hold_s` (True), or
    `timeout` s have passed (False)."""
    context = simulator.get_context()
    since = [None]

    def closed():
        if not wc.grasp_state(context).closed:
            since[0] = None
            return False
        since[0] = since[0] if since[0] is not None else context.get_time()
        return context.get_time() - since[0] >= hold_s
    return advance_until(simulator, closed, timeout, step=0.02)


def run_grasp_trial(scenario: Scenario | None = None, seed: int = 0, cg_duration: float = 6.0,
                    box_position_source=true_box_pose, reach_law: str = REACH_LAW,
                    cg_law: str = CG_LAW, kc_gain: float = KC_GAIN,
                    reach_timeout: float = REACH_TIMEOUT, control_period: float | None = None,
                    monitor=None) -> GraspTrial:
    """Reach, grasp and condition the grasp of the scenario's box; return the trial's record.
    `control_period` (s) defaults to the scenario's. `monitor(cs, context)`, where given, is called
    after every simulator step (it only reads)."""
    scenario = scenario or Scenario()
    wall0 = time.perf_counter()
    cs = build_grasp_station(scenario, reach_law, cg_law, kc_gain, control_period)
    context = cs.create_context()
    station = cs.station
    plant_context = cs.plant_context(context)
    trial = GraspTrial(seed, [*scenario.box_position[:2], scenario.box_yaw],
                       *(" <| ".join(cs.composers[n].level_names[::-1]) for n in ("reach", "cg")))
    pos, wc = cs.primitives["pos"], cs.primitives["wc"]
    half = box_half_extents(station)
    X_WB0 = box_position_source(station, plant_context)
    height = grasp_targets(X_WB0, station)
    targets = height.targets
    trial.grasp_raise_m = height.raise_m
    pos.GetInputPort("reference").FixValue(pos.GetMyMutableContextFromRoot(context), targets)
    simulator = Simulator(cs.diagram, context)
    if monitor is not None:
        simulator.set_monitor(lambda root: monitor(cs, root) or EventStatus.Succeeded())
    rest_z = TABLE_TOP_Z + half[2]
    grasp_wall, grasp_cpu = time.perf_counter(), time.process_time()

    def finish(reason: str = "") -> GraspTrial:
        trial.reason = reason
        trial.sim_s = context.get_time()
        trial.wall_s = time.perf_counter() - wall0
        return trial

    # 3. The reach (none where a wrist target lies beyond the arm).
    if not height.reachable:
        return finish(height.failure())
    cs.select(context, "reach")

    if not advance_until(simulator, lambda: palm_error(pos, plant_context, targets) < REACH_TOLERANCE,
                         reach_timeout):
        return finish(reach_failure(palm_error(pos, plant_context, targets), reach_timeout))
    trial.reach_time = context.get_time()

    # 4. φ_wc until wrench closure, held for CLOSED_HOLD_S.
    cs.select(context, "wc")
    if not advance_until_closed(simulator, wc, CLOSE_TIMEOUT):
        return finish(closure_failure(wc.grasp_state(context)))
    g = wc.grasp_state(context)
    trial.closure_time = context.get_time()
    trial.residual_N, trial.residual_Nm = g.residual_N, g.residual_Nm
    trial.squeeze_N = [g.squeeze_N["left"], g.squeeze_N["right"]]
    trial.grasp_sim_s, trial.grasp_wall_s = context.get_time(), time.perf_counter() - grasp_wall
    trial.grasp_cpu_s = time.process_time() - grasp_cpu

    # 5. φ_cg.
    t0 = context.get_time()
    cs.select(context, "cg", ramp_s=CG_RAMP_S)
    cg_wall, cg_cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(t0 + cg_duration)
    trial.cg_wall_s = time.perf_counter() - cg_wall
    trial.cg_cpu_s = time.process_time() - cg_cpu
    trial.cg_sim_s = cg_duration
    _record_cg(cs, context, trial, t0, rest_z)
    return finish(_verdict(trial, context, cs, rest_z, half))


def _record_cg(cs: ControlledStation, context, trial: GraspTrial, t0: float, rest_z: float) -> None:
    plant, station = cs.plant, cs.station
    times, states = cs.log_matrix(context, "state")
    grasp_times, grasp = cs.log_matrix(context, "wc.grasp")
    keep = times >= t0 - 1e-9
    times, states, grasp = times[keep], states[:, keep], grasp[:, grasp_times >= t0 - 1e-9]
    kc: ManipulabilityController = cs.primitives["kc"]
    scratch = plant.CreateDefaultContext()
    W = plant.world_frame()
    palms = [plant.GetFrameByName("palm_surface", station.indices.hand(s)) for s in ("left", "right")]
    slip0, max_slip = None, 0.0
    links = {s: [plant.GetBodyByName(f"link{k}", station.indices.arm(s)) for k in (3, 4, 6)]
             for s in ("left", "right")}
    elbows = {s: [] for s in links}
    box_xyz, box_yaw, left, right = [], [], [], []
    nq = plant.num_positions()
    for k in range(times.size):
        plant.SetPositions(scratch, states[:nq, k])
        kl, kr = kc.arm_manipulability(scratch)
        left.append(kl)
        right.append(kr)
        X_WO = plant.EvalBodyPoseInWorld(scratch, station.box)
        p_PO = np.concatenate([(plant.CalcRelativeTransform(scratch, W, P).inverse() @ X_WO).translation()
                               for P in palms])
        slip0 = p_PO if slip0 is None else slip0
        # Slip: the box's displacement in each palm's frame since the grasp closed (= φ_cg's start),
        # the worse hand.
        max_slip = max(max_slip, float(np.linalg.norm((p_PO - slip0).reshape(2, 3), axis=1).max()))
        if k % 10 == 0:
            box_xyz.append(X_WO.translation().tolist())
            R = X_WO.rotation().matrix()
            box_yaw.append(math.atan2(R[1, 0], R[0, 0]))
            for s, bodies in links.items():
                elbows[s].append([plant.EvalBodyPoseInWorld(scratch, b).translation().tolist()
                                  for b in bodies])
    trial.t = (times - t0).tolist()
    trial.mom_left, trial.mom_right = left, right
    trial.mom_mean = ((np.array(left) + np.array(right)) / 2).tolist()
    trial.box_xyz, trial.box_yaw, trial.elbows = box_xyz, box_yaw, elbows
    trial.max_slip_m = max_slip
    trial.lift_m = box_xyz[-1][2] - rest_z if box_xyz else math.nan
    trial.min_squeeze_N = float(grasp[:2].min()) if grasp.size else math.nan
    trial.max_residual_cg_N = float(grasp[2].max()) if grasp.size else math.nan


def _verdict(trial: GraspTrial, context, cs: ControlledStation, rest_z: float, half) -> str:
    """`hold_failure` at the end of φ_cg (sets trial.held)."""
    plant, station = cs.plant, cs.station
    p_WO = plant.EvalBodyPoseInWorld(cs.plant_context(context), station.box).translation()
    g = cs.primitives["wc"].grasp_state(context)
    reason = hold_failure(all(g.in_contact.values()), p_WO[2] - rest_z, trial.max_slip_m)
    trial.held = reason == ""
    return reason


def fig5_poses(trials: int, seed: int) -> list[tuple[int, float, float, float]]:
    """Seeded box poses (seed_i, x, y, yaw) for Fig. 5, drawn in turn from one generator seeded with
    `seed` in x ∈ [0.60, 0.70], y ∈ [−0.05, 0.05], yaw ∈ [−0.2, 0.2] rad, the part
    of the stated workspace (`experiments.workspace`) that both arms reach at every yaw. Fig. 5 is
    about conditioning a grasp that closed; `sweep` measures the whole workspace, where the far,
    strongly yawed corner is out of one arm's reach (docs/sweep.md)."""
    from dexter_drake.dexter.workspace import Workspace

    region = Workspace(x=(0.60, 0.70), y=(-0.05, 0.05), yaw=(-0.2, 0.2))
    rng = np.random.default_rng(seed)
    return [(seed * 1000 + i, *region.draw(rng)) for i in range(trials)]


def scenario_for(x: float, y: float, yaw: float, scenario_path: str | None = None) -> Scenario:
    """The box at (x, y, yaw) in the scenario read from `scenario_path` (None: `Scenario()`), its
    plant settings and everything else kept."""
    from dexter_drake.dexter.scenario import load_scenario

    s = Scenario() if scenario_path is None else load_scenario(scenario_path)
    s.box_position = [x, y, s.box_position[2]]
    s.box_yaw = yaw
    return s


def _trial_job(args) -> dict:
    seed_i, x, y, yaw, cg_duration = args
    try:
        return run_grasp_trial(scenario_for(x, y, yaw), seed=seed_i, cg_duration=cg_duration).to_dict()
    except Exception as e:  # a crashed trial is a failed trial, never a silent result
        return GraspTrial(seed_i, [x, y, yaw], REACH_LAW, CG_LAW, reason=f"crashed: {e}").to_dict()


def run_fig5(trials: int = 6, seed: int = 0, jobs: int = 2, cg_duration: float = 6.0,
             scheduler: str | None = None, progress: bool | str = True) -> list[dict]:
    """Fig. 5's trials (plain dicts, in seed order), through a process pool of `jobs` workers or
    the dask cluster at `scheduler` (`batch`)."""
    from dexter_drake.batch import make_executor, run_batch

    work = [(*pose, cg_duration) for pose in fig5_poses(trials, seed)]
    if jobs <= 1 and scheduler is None:
        return run_batch(_trial_job, work, None, label="fig5 trials", progress=progress)
    with make_executor(jobs, scheduler) as executor:
        return run_batch(_trial_job, work, executor, label="fig5 trials", progress=progress)
