"""The inspection task end to end (paper Sec. VI): localize, reach, grasp, condition, read.

One run, as plain data out:

1. the box with the barcode on the table at a seeded pose; stereo localization of its centre
   (background subtraction and triangulation, Sec. VI-A) feeds the reach;
2. R1 (Eq. 9) brings the palms to the box's sides; φ_wc closes the grasp;
3. read the barcode from the table ("table" stage, before the reach);
4. φ_cg = φ_R2 ◁ φ_wc (Eq. 12) reconditions both arms, lifting the box — read ("manipulable");
5. φ_R3 ◁ φ_wc (Eq. 11 subject to the grasp) ascends the localizability of the label's centre —
   read ("acute"). The decision of Sec. VI-C (`perception.decision`) may stop earlier: when a
   stage's read already has the pixels per period the pattern's class needs (and, for Code 39, a
   real decoder confirms it), the robot goes no closer.

Each read renders both cameras (the camera model applied) and reads the left view with the
pixels-only reader (`perception.reader`: it finds the bars' quadrilateral, rectifies it, classifies
it among the candidates by the interval MSE of Sec. VI-C and decodes it with zxing-cpp). The
reader searches first in the region where the robot believes the label is — projected from its
own estimate of the box, never from the plant's pose — and the plant's truth only scores the read
(``corner_error_px``, ``label_position_true_W``).

**What the robot knows (truth vs belief, docs/design.md).** Before the grasp, the box is where stereo
localization put it (upright, as `localize_box` assumes): the reach, φ_track and the table read's
prior use it. When the grasp closes the robot records that estimate in the left palm's frame,
X_PB = X_WP⁻¹·X_WB_estimate, and from then on believes the box is at X_WP(q)·X_PB — carried by the
arms' forward kinematics, so a slip is unknown to it except through what the cameras see. φ_vc and
φ_track condition and centre the believed label centre, φ_obs keeps the believed box off the robot
and the table (`CollisionAvoidance.hold(..., X_FB=X_PB)`), φ_orient turns the palm (hence the
believed box) about the vertical until the believed label faces the cameras, and φ_R3 stops on
the believed distance. Each stage reports the true and the believed label position.

Two additions to the paper's laws, both ours: throughout, φ_track (head joints only,
controllers/gaze.py) keeps the label in view — the paper's head follows the object without
saying how; and while the box is held, φ_orient (controllers/orientation.py), just below φ_obs,
keeps the box's tilt as it was grasped and turns it about the vertical until its label looks at
the cameras (a box grasped yawed on the table otherwise shows its label obliquely: at yaw
0.2–0.3 rad zxing-cpp could not decode it at the acute stage, 2.8 px per period) — φ_vc
conditions a point, which has no orientation.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from dexter_drake.cache import announcing_measurements
from dexter_drake.control.fields.localizability import localizability_3d
from dexter_drake.control.law.language import R1, parse_law
from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.controlled_station import ControlledStation, build_controlled_station
from dexter_drake.dexter.grasp_geometry import grasp_targets
from dexter_drake.dexter.labelled_box import X_BQ
from dexter_drake.dexter.read_reliability import rendered_reliable_px_per_period
from dexter_drake.dexter.scenario import BOX_SIZE, Scenario, ScenarioError
from dexter_drake.dexter.vision import (
    barcode_corners_px,
    barcode_scanline,
    camera_pose,
    capture_stereo,
    localize_box,
    predicted_region,
)
from dexter_drake.dexter.workspace import seeded_pose
from dexter_drake.perception.barcodes import Pattern, candidates
from dexter_drake.perception.reader import read_barcode
from dexter_drake.phases.grasp import (
    CLOSE_TIMEOUT,
    REACH_TIMEOUT,
    REACH_TOLERANCE,
    advance_until,
    advance_until_closed,
    closure_failure,
    grasp_primitives,
    hold_failure,
    palm_error,
    reach_failure,
)
from dexter_drake.plain_data import json_safe

TRACK = parse_law("track")
# φ_cg and φ_R3 ◁ φ_wc with φ_orient (keep the label facing the robot) just below φ_obs.
LAWS = {
    "reach": R1 << TRACK,
    "wc": parse_law("wc") << TRACK,
    "cg": parse_law("rom <| kc <| orient <| obs <| wc <| track"),
    "acute": parse_law("rom <| kc <| vc <| orient <| obs <| wc <| track"),
}
STAGES = ("table", "manipulable", "acute")
# The run's steps in order; a report's stage_reached is the last one completed ("read": a reliable
# read, or the acute stage's read).
RUN_STAGES = ("localize", "reach", "grasp", "cg", "acute", "read")
CG_DURATION = 5.0  # s of φ_cg before the "manipulable" read
FACING_RATE = 0.1  # rad/s: φ_orient turns the held box toward the cameras no faster (a faster turn slipped)
ACUTE_TIMEOUT = 8.0  # s of φ_R3 ◁ φ_wc at most before the "acute" read
# The field of view ends the ascent: MoL of a point grows without bound as it nears a camera, but
# the label must stay whole in the image. φ_R3 stops once the box's 0.20 m face would span half
# the image width, Z = f·0.20/(0.5·640) = 0.52 m — the paper's Dexter stopped near 0.50 m.
FACE_WIDTH_M = 0.20
MAX_IMAGE_FRACTION = 0.5
ACUTE_DISTANCE_M = 837.0 * FACE_WIDTH_M / (MAX_IMAGE_FRACTION * 640)


@dataclass
class StageRead:
    name: str
    distance_m: float  # left camera to the label's centre
    mom_left: float
    mom_right: float
    mom_mean: float
    mol: float  # 3-D MoL of the label's centre (what φ_vc ascends)
    px_per_period: float  # the reader's: the found bars' width over the classified pattern's periods
    px_per_period_pinhole: float  # f·T/Z at the label's true depth (scoring)
    classified_as: str
    correct: bool
    decoded: str | None
    readable: bool
    reason: str
    reliable: bool  # the decision: enough pixels per period for this class
    found: bool = False  # the reader found a barcode in the left image
    corners_px: list | None = None  # the found bars' quadrilateral TL, TR, BR, BL (px)
    corner_error_px: float = float("nan")  # max distance to the true projected corners (scoring)
    searched: str = ""  # where the reader found it: "prior" (the predicted region) or "image"
    label_position_true_W: list = field(default_factory=list)  # the label's centre, plant (scoring)
    label_position_believed_W: list = field(default_factory=list)  # where the robot believes it is
    label_position_error_m: float = float("nan")  # |believed − true|


@dataclass
class InspectionReport:
    pattern: str
    candidates: list[str]
    frequency_class: str
    seed: int
    box_position: list[float]
    localization_error_m: float
    grasp: dict
    box_yaw: float = 0.0  # rad, the true yaw (scoring only)
    yaw_error_rad: float = math.nan  # |stereo yaw estimate − true yaw|
    stages: list[StageRead] = field(default_factory=list)
    stopped_after: str = ""
    series: dict = field(default_factory=dict)  # t, mom_left, mom_right, mom_mean, mol, phase
    failure: str = ""  # the failed stage and why ("" when the run went through)
    stage_reached: str = ""  # the last of RUN_STAGES that completed
    wall_s: float = 0.0
    # Wall seconds by part: setup, calibration, localization, simulation, reads, fusion, series.
    timing_s: dict = field(default_factory=dict)
    fusion: dict = field(default_factory=dict)  # eyes, hands and their Kalman fusion (when run)

    def to_dict(self) -> dict:
        return json_safe(asdict(self))




def inspection_scenario(pattern: str, seed: int, base: Scenario | None = None,
                        fixed: frozenset[str] = frozenset(), candidates: tuple[str, ...] = (),
                        workspace: bool = False) -> Scenario:
    """The box with the label `pattern` (fitting `candidates` too), cameras on, at a seeded pose:
    with `workspace`, the one `seed` draws from the stated workspace (`experiments.workspace`;
    ``inspect --seed``, ``sweep``), else near the middle of the table, unyawed (x 0.62–0.68 m,
    y ±0.03 m: the demonstration's and the recorded inspection's) — unless `base` (a scenario
    file's, `fixed` naming the fields it sets) fixes box_position or box_yaw."""
    if seed < 0:
        raise ScenarioError(f"seed must be a non-negative integer, got {seed}")
    scenario = dataclasses.replace(base) if base is not None else Scenario()
    scenario.seed, scenario.barcode, scenario.cameras = seed, pattern, True
    scenario.barcode_candidates = list(candidates)
    if workspace:
        x, y, yaw = seeded_pose(seed)
    else:
        x, y = np.random.default_rng(seed).uniform([0.62, -0.03], [0.68, 0.03])
        yaw = base.box_yaw if base is not None else 0.0
    if "box_position" not in fixed:
        scenario.box_position = [float(x), float(y), scenario.box_position[2]]
    if "box_yaw" not in fixed:
        scenario.box_yaw = float(yaw)
    scenario.validate()
    return scenario


def stereo_estimate(fix) -> RigidTransform:
    """X_WB as stereo localization estimates it (`vision.BoxFix`): what the reach aims at, and
    what the robot believes of the box until the grasp closes (then fixed in the palm): upright,
    at the estimated centre, turned by the estimated yaw."""
    return fix.X_WB_estimate


def _label_vc(station):
    return DexterControl(station.plant).vc(station.plant.world_frame(), np.zeros(3), arms="both")


def _label_track(station):
    return DexterControl(station.plant).track(station.plant.world_frame(), np.zeros(3),
                                              cameras=("left_camera",))


def _facing_orient(station):
    dexter = DexterControl(station.plant)
    return dexter.orient(dexter.hand_frame("left", "palm_surface"), max_rate=FACING_RATE)


INSPECTION_PRIMITIVES = grasp_primitives().extended(vc=_label_vc, track=_label_track, orient=_facing_orient)
"""The grasp's primitives plus φ_vc, φ_track and φ_orient on the label.

φ_vc and φ_track start on a placeholder point in the world: `Inspection.run` attaches them to the
robot's estimate of the label (the stereo fix, then the grasp-time estimate in the palm)."""


class Inspection:
    """One inspection run's diagram and state; `run()` goes through the stages.

    With `fusion`, a `FusionObserver` rides along; with `fusion_at_reads_only` too, its eyes fix
    M when the grasp closes and at each read only (what the report's fusion block is about; the
    fixes every 0.5 s in between are `experiments.fusion`'s, which studies the filter)."""

    def __init__(self, pattern: str = "ROBOT", pool: tuple[Pattern, ...] | None = None, seed: int = 0,
                 meshcat=None, on_progress: Callable[[str], None] | None = None,
                 stop_when_reliable: bool = True, scenario: Scenario | None = None,
                 fixed: frozenset[str] = frozenset(), workspace: bool = False, fusion: bool = False,
                 fusion_at_reads_only: bool = False):
        self.timing = _Timing()
        with self.timing.part("setup"):  # the diagram, ρ* and the eyes' calibration
            texts = tuple(p.text for p in pool if p.text) if pool else ()
            self.scenario = inspection_scenario(pattern, seed, scenario, fixed, texts, workspace)
            self.meshcat = meshcat
            self.on_progress = on_progress or (lambda message: None)
            self.stop_when_reliable = stop_when_reliable
            self.cs: ControlledStation = build_controlled_station(LAWS, INSPECTION_PRIMITIVES, self.scenario,
                                                                  meshcat=meshcat)
            self.station = self.cs.station
            label = self.station.label
            self.pool = pool if pool is not None else (
                candidates(label.frequency_class) if label.frequency_class in ("low", "medium", "high")
                else (label,))
            self.frequency_class = label.frequency_class
            # A custom label is judged like the paper's class of the same smallest period.
            rho_class = self.frequency_class if self.frequency_class in ("low", "medium", "high") else (
                "high" if label.period_mm <= 3 else "medium" if label.period_mm <= 10 else "low")
            with self.timing.part("calibration"), announcing_measurements(self._announce):
                self.rho_star = rendered_reliable_px_per_period(rho_class)
            self.context = self.cs.create_context()
            # φ_pos holds the palms where they are until the reach has its targets.
            pos = self.cs.primitives["pos"]
            plant_context = self.cs.plant_context(self.context)
            here = [self.cs.plant.CalcRelativeTransform(plant_context, self.cs.plant.world_frame(), frame)
                    for frame in pos.frames]
            pos.GetInputPort("reference").FixValue(pos.GetMyMutableContextFromRoot(self.context), here)
            self.simulator = Simulator(self.cs.diagram, self.context)
            self.images: dict[str, np.ndarray] = {}
            self.stage_positions: dict[str, np.ndarray] = {}  # the plant's q at each read
            self.stage_beliefs: dict[str, np.ndarray] = {}  # the believed X_WB (4 × 4) at each read
            self.phase_starts: list[tuple[str, float]] = []
            # What the robot knows of the box: the stereo fix (world-fixed) until the grasp closes,
            # then X_PB_estimate, fixed in the left palm P (`believed_box_pose`).
            self.palm = self.cs.plant.GetFrameByName("palm_surface", self.station.indices.left_hand)
            self.X_WB_estimate: RigidTransform | None = None
            self.X_PB_estimate: RigidTransform | None = None
            # Eyes-and-hands fusion rides along (estimation/, Sec. VII); it never acts on the plant.
            self.fusion = None
            self.fusion_unavailable = ""
            if fusion:
                from dexter_drake.dexter.calibration import CalibrationError
                from dexter_drake.phases.fusion_observer import FusionObserver

                try:
                    with self.timing.part("calibration"), announcing_measurements(self._announce):
                        options = {"visual_period": None} if fusion_at_reads_only else {}
                        self.fusion = FusionObserver(self, **options)
                except CalibrationError as e:  # fusion rides along: the inspection goes on without it
                    self.fusion_unavailable = str(e)

    def _announce(self, func, arguments: dict) -> None:
        """A progress line before a measurement made once per install (and code version)."""
        name = f"{func.__module__}.{func.__qualname__}"
        if name == "dexter_drake.dexter.read_reliability.rendered_reliable_px_per_period":
            what = f"measuring the read threshold ρ* of the {arguments['frequency_class']} class"
        elif name == "dexter_drake.dexter.calibration._measure":
            what = f"calibrating the eyes' label detector on {arguments['label_text']!r}"
        else:
            what = f"measuring {func.__qualname__}"
        self.on_progress(f"{what} (once per install, then cached)")

    # Reads ------------------------------------------------------------------------------------
    def _timed_read(self, stage: str) -> StageRead:
        with self.timing.part("reads"):
            return self.read(stage)

    def read(self, stage: str) -> StageRead:
        """Render the left camera and read it with the pixels-only reader, searching first where
        the robot believes the label is; the plant's truth only scores the read."""
        cs, station, context = self.cs, self.station, self.context
        plant_context = cs.plant_context(context)
        self.stage_positions[stage] = cs.plant.GetPositions(plant_context).copy()
        rgb_L, _ = capture_stereo(station, context, rng=self.scenario.seed * 100 + STAGES.index(stage))
        self.images[stage] = rgb_L
        if self.fusion is not None:
            with self.timing.part("fusion"):
                self.fusion.on_read(stage)
        X_WC = camera_pose(station, context, "left_camera")  # the head's forward kinematics
        X_WB_believed = self.believed_box_pose(plant_context)
        self.stage_beliefs[stage] = X_WB_believed.GetAsMatrix4()
        prior = predicted_region(X_WC, X_WB_believed, self.pool[0])
        reading = read_barcode(rgb_L, self.pool, prior=prior)
        # Scoring: the true projection of the printed bars and the true label centre.
        label = station.label
        X_WB_true = cs.plant.EvalBodyPoseInWorld(plant_context, station.box)
        truth = barcode_corners_px(X_WC, X_WB_true, label)
        corner_error = math.nan
        if reading.found and truth is not None:
            corner_error = float(np.max(np.linalg.norm(reading.corners_px - truth, axis=1)))
        p_true, p_believed = X_WB_true @ X_BQ.translation(), X_WB_believed @ X_BQ.translation()
        view = barcode_scanline(station, context)
        kc = cs.primitives["kc"]
        mom_left, mom_right = kc.arm_manipulability(plant_context)
        return StageRead(
            name=stage,
            distance_m=self.label_distance(),
            mom_left=mom_left, mom_right=mom_right, mom_mean=(mom_left + mom_right) / 2,
            mol=self.label_localizability(plant_context),
            px_per_period=reading.px_per_period,
            px_per_period_pinhole=837.0 * label.period_mm / 1000.0 / view.depth_m,
            classified_as=reading.classified_as,
            correct=reading.classified_as == label.name,
            decoded=reading.decoded,
            readable=reading.readable,
            reason=reading.reason,
            reliable=self._reliable(reading),
            found=reading.found,
            corners_px=None if reading.corners_px is None else reading.corners_px.tolist(),
            corner_error_px=corner_error,
            searched=reading.searched,
            label_position_true_W=p_true.tolist(),
            label_position_believed_W=p_believed.tolist(),
            label_position_error_m=float(np.linalg.norm(p_believed - p_true)),
        )

    def believed_box_pose(self, plant_context) -> RigidTransform:
        """X_WB as the robot knows it: the stereo estimate before the grasp; after it, the
        grasp-time estimate carried by the left arm's forward kinematics, X_WP(q)·X_PB_estimate."""
        if self.X_PB_estimate is None:
            return self.X_WB_estimate if self.X_WB_estimate is not None else RigidTransform()
        X_WP = self.cs.plant.CalcRelativeTransform(plant_context, self.cs.plant.world_frame(), self.palm)
        return X_WP @ self.X_PB_estimate

    def believed_label_distance(self) -> float:
        """Distance (m) from the left camera to where the robot believes the label's centre is."""
        plant_context = self.cs.plant_context(self.context)
        p_WF = self.believed_box_pose(plant_context) @ X_BQ.translation()
        p_WC = camera_pose(self.station, self.context, "left_camera").translation()
        return float(np.linalg.norm(p_WF - p_WC))

    def label_distance(self) -> float:
        """Distance (m) from the left camera to the label's true centre (scoring)."""
        plant = self.cs.plant
        plant_context = self.cs.plant_context(self.context)
        p_WF = plant.EvalBodyPoseInWorld(plant_context, self.station.box) @ X_BQ.translation()
        p_WC = plant.CalcRelativeTransform(
            plant_context, plant.world_frame(),
            plant.GetFrameByName("left_camera", self.station.indices.head)).translation()
        return float(np.linalg.norm(p_WF - p_WC))

    def _reliable(self, reading) -> bool:
        """The decision (Sec. VI-C): the read has the pixels per period its class needs, and — for
        a Code 39 label — an independent decoder (zxing-cpp) agrees with the classifier."""
        px = reading.px_per_period
        if not (reading.readable and math.isfinite(px) and px >= self.rho_star):
            return False
        return self.station.label.text is None or reading.decoded == reading.classified_as

    # Phases -----------------------------------------------------------------------------------
    def _advance_until(self, until, timeout, step=0.05) -> bool:
        with self.timing.part("simulation"):
            return advance_until(self.simulator, until, timeout, step)

    def _phase(self, law: str) -> None:
        self.cs.select(self.context, law)
        self.phase_starts.append((law, self.context.get_time()))

    def run(self) -> InspectionReport:
        wall0 = time.perf_counter()
        cs, station, context = self.cs, self.station, self.context
        plant_context = cs.plant_context(context)
        report = InspectionReport(self.scenario.barcode, [p.name for p in self.pool], self.frequency_class,
                                  self.scenario.seed, list(self.scenario.box_position), math.nan,
                                  {"attempted": False, "held": None, "max_slip_m": None,
                                   "residual_N": None})

        def finish(failure: str = "") -> InspectionReport:
            report.failure = failure
            with self.timing.part("series"):
                report.series = self._series()
            if self.fusion is not None:
                report.fusion = self.fusion.report()
            elif self.fusion_unavailable:
                report.fusion = {"started": False, "stages": [], "reason": self.fusion_unavailable}
            report.wall_s = time.perf_counter() - wall0
            report.timing_s = self.timing.totals()
            return report

        report.box_yaw = float(self.scenario.box_yaw)
        self.on_progress("localizing the box (stereo, background subtraction)")
        try:
            with self.timing.part("localization"):
                fix = localize_box(self.scenario)
        except ValueError as e:
            return finish(str(e) if str(e).startswith("localization") else f"localization: {e}")
        report.localization_error_m = float(fix.error_m)
        report.yaw_error_rad = float(fix.yaw_error_rad)
        report.stage_reached = "localize"
        self.simulator.Initialize()
        self.on_progress("reading on the table")
        self.X_WB_estimate = stereo_estimate(fix)  # what the robot believes from now on
        cs.primitives["track"].set_feature(cs.plant.world_frame(), self.X_WB_estimate @ X_BQ.translation())
        report.stages.append(self._timed_read("table"))
        if self.stop_when_reliable and report.stages[-1].reliable:
            report.stopped_after = "table"
            report.stage_reached = "read"
            return finish()

        # The reach to the stereo estimate of the box's pose (centre and yaw; never the plant's).
        height = grasp_targets(self.X_WB_estimate, station)
        targets = height.targets
        report.grasp.update(attempted=True, held=False, raise_m=height.raise_m)
        if not height.reachable:
            return finish(height.failure())
        pos = cs.primitives["pos"]
        pos.GetInputPort("reference").FixValue(pos.GetMyMutableContextFromRoot(context), targets)
        self.on_progress("reaching (R1)")
        self._phase("reach")
        if not self._advance_until(lambda: palm_error(pos, plant_context, targets) < REACH_TOLERANCE,
                                   REACH_TIMEOUT):
            return finish(reach_failure(palm_error(pos, plant_context, targets), REACH_TIMEOUT))
        report.stage_reached = "reach"

        self.on_progress("grasping (wrench closure)")
        self._phase("wc")
        wc = cs.primitives["wc"]
        with self.timing.part("simulation"):
            closed = advance_until_closed(self.simulator, wc, CLOSE_TIMEOUT)
        if not closed:
            return finish(closure_failure(wc.grasp_state(context), CLOSE_TIMEOUT))
        g = wc.grasp_state(context)
        report.grasp["residual_N"] = g.residual_N
        report.grasp["residual_Nm"] = g.residual_Nm
        report.stage_reached = "grasp"
        rest_z = cs.plant.EvalBodyPoseInWorld(plant_context, station.box).translation()[2]

        # From now on the robot believes the box moves with the left palm P, where the stereo
        # estimate was when the grasp closed: φ_vc's and φ_track's feature, φ_obs's held box.
        # (φ_orient holds the palm's tilt, so the believed box's too, and turns it to face the eyes.)
        palm = self.palm
        X_WP = cs.plant.CalcRelativeTransform(plant_context, cs.plant.world_frame(), palm)
        self.X_PB_estimate = X_WP.inverse() @ self.X_WB_estimate
        p_PF = self.X_PB_estimate @ X_BQ.translation()
        cs.primitives["vc"].set_feature(palm, p_PF)
        cs.primitives["track"].set_feature(palm, p_PF)
        hands = [cs.plant.get_body(b) for h in (station.indices.left_hand, station.indices.right_hand)
                 for b in cs.plant.GetBodyIndices(h)]
        cs.primitives["obs"].hold(station.box, palm, hands, X_FB=self.X_PB_estimate, size=BOX_SIZE)
        cs.primitives["orient"].hold_current(plant_context)
        # ... and turns it about the vertical until the label looks at the eyes (a box grasped
        # yawed shows its label square to the cameras, its tilt kept as grasped).
        cs.primitives["orient"].face(self.X_PB_estimate.rotation() @ X_BQ.rotation().col(2), p_PF,
                                     DexterControl(cs.plant).cameras())
        # Scoring only: the box's true pose in the palm, for the slip.
        X_PB = cs.plant.CalcRelativeTransform(plant_context, palm, station.box.body_frame())
        X_PB0 = X_PB
        slip = [0.0]
        if self.fusion is not None:
            with self.timing.part("fusion"):
                self.fusion.on_grasp()

        def track_slip():
            X = cs.plant.CalcRelativeTransform(plant_context, palm, station.box.body_frame())
            slip[0] = max(slip[0], float(np.linalg.norm(X.translation() - X_PB0.translation())))
            if self.fusion is not None:
                with self.timing.part("fusion"):
                    self.fusion.on_sample(self.phase_starts[-1][0])
            return False

        self.on_progress("conditioning the grasp (φ_cg = R2 ◁ φ_wc)")
        self._phase("cg")
        self._advance_until(track_slip, CG_DURATION, step=0.1)
        failure = self._hold_failure(rest_z, slip[0], "φ_cg")
        report.grasp.update(held=not failure, max_slip_m=slip[0])
        if failure:
            return finish(failure)
        report.stage_reached = "cg"
        report.stages.append(self._timed_read("manipulable"))
        if self.stop_when_reliable and report.stages[-1].reliable:
            report.stopped_after = "manipulable"
            report.stage_reached = "read"
            return finish()

        self.on_progress("bringing the label to the visual sweet spot (φ_R3 ◁ φ_wc)")
        self._phase("acute")

        def close_enough():
            track_slip()
            return self.believed_label_distance() <= ACUTE_DISTANCE_M
        self._advance_until(close_enough, ACUTE_TIMEOUT, step=0.05)
        self._phase("wc")  # hold the box where the ascent stopped
        self._advance_until(track_slip, 0.3, step=0.1)
        failure = self._hold_failure(rest_z, slip[0], "φ_R3 ◁ φ_wc")
        report.grasp.update(held=not failure, max_slip_m=slip[0])
        if failure:
            return finish(failure)
        report.stage_reached = "acute"
        report.stages.append(self._timed_read("acute"))
        report.stopped_after = "acute"
        report.stage_reached = "read"
        return finish()

    def _hold_failure(self, rest_z: float, max_slip_m: float, phase: str) -> str:
        """`grasp.hold_failure` now: both hands pressing, the box lifted, slip below SLIP_MAX."""
        plant_context = self.cs.plant_context(self.context)
        lift = self.cs.plant.EvalBodyPoseInWorld(plant_context, self.station.box).translation()[2] - rest_z
        in_contact = all(self.cs.primitives["wc"].grasp_state(self.context).in_contact.values())
        return hold_failure(in_contact, lift, max_slip_m, phase)

    def label_localizability(self, plant_context) -> float:
        """The 3-D MoL of the label's centre (fixed in the box) at `plant_context`'s configuration."""
        vc = self.cs.primitives["vc"]
        p_HF = self.cs.plant.CalcPointsPositions(plant_context, self.station.box.body_frame(),
                                                 X_BQ.translation()[:, None], vc.H)[:, 0]
        return localizability_3d(p_HF, vc.camera_poses)

    def _series(self) -> dict:
        """κ_m of each arm, their mean and the label's MoL over the whole run, from the logged state
        (the label's MoL from the box pose, whichever frame φ_vc's feature was attached to)."""
        cs = self.cs
        times, states = cs.log_matrix(self.context, "state")
        plant = cs.plant
        scratch = plant.CreateDefaultContext()
        nq = plant.num_positions()
        left, right, mol = [], [], []
        for k in range(times.size):
            plant.SetPositions(scratch, states[:nq, k])
            kl, kr = cs.primitives["kc"].arm_manipulability(scratch)
            left.append(kl)
            right.append(kr)
            mol.append(self.label_localizability(scratch))
        return {"t": times.tolist(), "mom_left": left, "mom_right": right,
                "mom_mean": ((np.array(left) + np.array(right)) / 2).tolist(), "mol": mol,
                "phases": [{"law": law, "t": start} for law, start in self.phase_starts]}




@functools.cache
def recorded_inspection(pattern: str = "ROBOT", seed: int = 0) -> tuple[dict, dict[str, np.ndarray]]:
    """One run with every stage read (``stop_when_reliable=False``), once per process: the report
    as plain data and the plant's positions q at each read (stage → q). Fig. 6 and Fig. 10 share it;
    callers must not modify what it returns."""
    inspection = Inspection(pattern, seed=seed, stop_when_reliable=False)
    report = inspection.run().to_dict()
    report["believed_box_poses"] = {stage: X.tolist() for stage, X in inspection.stage_beliefs.items()}
    return report, {stage: q.copy() for stage, q in inspection.stage_positions.items()}


class _Timing:
    """Wall seconds by part of a run. A part entered inside another is charged to the inner one
    only (the fusion's samples inside the simulation's loop, the fusion's fix inside a read)."""

    def __init__(self):
        self._totals: dict[str, float] = {}
        self._stack: list[list] = []  # [name, start, seconds charged to parts inside it]

    @contextlib.contextmanager
    def part(self, name: str):
        start = time.perf_counter()
        self._stack.append([name, start, 0.0])
        try:
            yield
        finally:
            _, _, inner = self._stack.pop()
            elapsed = time.perf_counter() - start
            self._totals[name] = self._totals.get(name, 0.0) + elapsed - inner
            if self._stack:
                self._stack[-1][2] += elapsed

    def totals(self) -> dict[str, float]:
        return dict(self._totals)
