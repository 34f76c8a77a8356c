"""Fig. 6: the measure of localizability rising under φ_R3 ◁ φ_wc, one- and two-handed (Sec. VI-C).

"Figure 6 shows how the measure of localizability metric κ_l increases according to control law
φ_R3 for both one- and two-handed grasps." (a) a small object held in one hand, (b) the box held
with two; "the increase is greater for the smaller object. This performance gain is a result of
being unconstrained by the wrench closure controller, which in the two handed case has to
maintain the relative positions and orientations of both hands."

MoL is the 3-D κ_l that φ_vc ascends (`VisualConditioningController.localizability`, docs/design.md:
sqrt(det(GᵀG)) of the Cartesian → oculomotor map), of the feature φ_vc conditions: the label's
centre on the box, the cube's centre in the hand. t starts when φ_R3 ◁ φ_wc is selected.

**Stopping rule, the same for both:** the inspection's — φ_R3 ◁ φ_wc runs until the left camera is
within `ACUTE_DISTANCE_M` of the feature (the field-of-view limit of phases.inspection) or for
`ACUTE_TIMEOUT` s at most; ``stopped_by`` says which ended each series.

- two-handed: the "acute" phase of a recorded inspection (`recorded_inspection`, seed 0), after
  φ_cg = φ_R2 ◁ φ_wc, with the inspection's law rom ◁ kc ◁ vc ◁ orient ◁ obs ◁ wc ◁ track
  (φ_vc on the arms' 14 joints, φ_track on the head);
- one-handed: the 7 cm cube grasped in the left hand, lifted and reconditioned by the one-handed
  grasp experiment (`phases.one_handed`), then φ_R3 ◁ φ_wc = rom ◁ kc ◁ vc ◁ obs ◁ wc of
  that experiment (left arm; its φ_vc may also move the head, and it has no φ_track). The grasp
  aims at the cube's stereo estimate and φ_vc's feature is that estimate fixed in the palm at
  closure (what the robot knows); ``localization_error_m`` and ``yaw_error_deg`` score the
  estimate, ``feature_error_m`` the believed feature against the cube's true centre at the end.
  If the grasp fails, the series is empty with ``available: false`` and the reason.
"""

from __future__ import annotations

import math

import numpy as np

from dexter_drake.phases.inspection import (
    ACUTE_DISTANCE_M,
    ACUTE_TIMEOUT,
    recorded_inspection,
)
from dexter_drake.phases.one_handed import run_one_handed_grasp
from dexter_drake.plain_data import json_safe

ONE_HANDED_R3 = "rom <| kc <| vc <| obs <| wc"  # φ_R3 ◁ φ_wc with the one-handed primitives
ONE_HANDED_MOVE_S = 5.0  # s of lift and one-handed φ_cg before φ_R3 ◁ φ_wc
SAMPLE_S = 0.05


def _summary(t: list[float], mol: list[float], stopped_by: str, **extra) -> dict:
    return {"t": t, "mol": mol, "mol_start": mol[0] if mol else math.nan,
            "mol_end": mol[-1] if mol else math.nan,
            "rise": (mol[-1] / mol[0]) if mol and mol[0] > 0 else math.nan,
            "duration_s": t[-1] if t else math.nan, "stopped_by": stopped_by, **extra}


def two_handed(seed: int = 0) -> dict:
    """Fig. 6(b): MoL of the label's centre over the inspection's φ_R3 ◁ φ_wc phase."""
    report, _ = recorded_inspection("ROBOT", seed)
    series = report["series"]
    phases = series["phases"]
    starts = [p["t"] for p in phases if p["law"] == "acute"]
    if not starts:
        return _summary([], [], "", available=False, note=f"the inspection failed: {report['failure']}")
    t0 = starts[0]
    later = [p["t"] for p in phases if p["t"] > t0]
    t1 = later[0] if later else math.inf
    t, mol = np.array(series["t"]), np.array(series["mol"])
    keep = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    acute = [s for s in report["stages"] if s["name"] == "acute"]
    distance = acute[0]["distance_m"] if acute else math.nan
    stopped_by = "distance" if t1 - t0 < ACUTE_TIMEOUT - SAMPLE_S / 2 else "timeout"
    return _summary((t[keep] - t0).tolist(), mol[keep].tolist(), stopped_by, available=True,
                    final_distance_m=distance)


def _one_handed_session():
    """The grasp's trial record and its live simulation (cs, context, simulator), or None and why
    it failed.

    The law "R3wc" is added to the one-handed grasp's diagram; "vc" is its φ_vc on the cube's
    believed centre.
    """
    trial = run_one_handed_grasp(move_duration=ONE_HANDED_MOVE_S, extra_laws={"R3wc": ONE_HANDED_R3},
                                 keep_simulation=True)
    if not trial.held or trial.grasped is None:
        return trial, None, f"the one-handed grasp failed: {trial.reason}"
    return trial, trial.grasped, ""


def one_handed() -> dict:
    """Fig. 6(a): MoL of the cube's centre under the one-handed φ_R3 ◁ φ_wc."""
    trial, grasped, note = _one_handed_session()
    scores = {"localization_error_m": trial.localization_error_m,
              "yaw_error_deg": math.degrees(trial.yaw_error_rad)}
    if grasped is None:
        return _summary([], [], "", available=False, note=note, **scores)
    cs, context, simulator = grasped.cs, grasped.context, grasped.simulator
    plant, station = cs.plant, cs.station
    plant_context = cs.plant_context(context)
    vc = cs.primitives["vc"]
    camera = plant.GetFrameByName("left_camera", station.indices.head)

    def distance() -> float:
        p_CF = plant.CalcPointsPositions(plant_context, vc.feature_frame, vc.p_BF[:, None], camera)
        return float(np.linalg.norm(p_CF))

    cs.select(context, "R3wc")
    t0 = context.get_time()
    t, mol = [0.0], [vc.localizability(plant_context)]
    stopped_by = "timeout"
    while context.get_time() - t0 < ACUTE_TIMEOUT - 1e-9:
        simulator.AdvanceTo(context.get_time() + SAMPLE_S)
        t.append(context.get_time() - t0)
        mol.append(vc.localizability(plant_context))
        if distance() <= ACUTE_DISTANCE_M:
            stopped_by = "distance"
            break
    held = bool(cs.primitives["wc"].grasp_state(context).in_contact["left"])
    p_WF = plant.CalcPointsPositions(plant_context, vc.feature_frame, vc.p_BF[:, None],
                                     plant.world_frame())[:, 0]
    p_WO = plant.EvalBodyPoseInWorld(plant_context, station.small_object).translation()  # scoring
    return _summary(t, mol, stopped_by, available=True, final_distance_m=distance(), held=held,
                    final_p_HF_m=vc.feature_in_head(plant_context).tolist(),
                    feature_error_m=float(np.linalg.norm(p_WF - p_WO)), **scores)


def fig6(seed: int = 0) -> dict:
    """Fig. 6: ``{"one_handed": {"t", "mol", …}, "two_handed": {"t", "mol", …}}`` (module docstring)."""
    return json_safe({"one_handed": one_handed(), "two_handed": two_handed(seed),
                      "stopping_rule": f"distance to the left camera <= {ACUTE_DISTANCE_M:.3f} m "
                                       f"or {ACUTE_TIMEOUT:g} s of phi_R3 <| phi_wc"})
