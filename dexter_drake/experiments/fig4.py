"""Fig. 4(c, d): top-down trajectories of both arms and the box under φ_cg, for two trials.

"(c) and (d) show top-down representations of two sample trajectories the robot follows during
execution of the same control law. Note that the configurations of the robot's hands (joining the
arms to the object) are not shown ... Time progresses from light to dark." (Sec. VI-B.)

Each trial is one of Fig. 5's (`grasp.fig5_poses`, the first `trials` of the seed); the data are
the trial's own logs (`GraspTrial.elbows`, `box_xyz`, `box_yaw`: every 10th control sample of φ_cg),
projected on the table plane (x forward, y left). Each arm is the polyline shoulder (DH frame 0,
fixed) → elbow (link3's origin, DH frame 3) → wrist (link6's origin, the wrist centre).
"""

from __future__ import annotations

from dexter_drake.dexter.grasp_geometry import box_half_extents
from dexter_drake.dexter.station import build_station
from dexter_drake.phases.grasp import run_fig5, scenario_for


def shoulders_and_box_size() -> tuple[dict[str, list[float]], list[float]]:
    """p_W of each arm's base (DH frame 0) and the box's size (x, y, z), m."""
    station = build_station(scenario_for(0.65, 0.0, 0.0))
    plant = station.plant
    context = plant.CreateDefaultContext()
    shoulders = {s: plant.GetFrameByName("base", station.indices.arm(s)).CalcPoseInWorld(context)
                 .translation().tolist() for s in ("left", "right")}
    return shoulders, (2 * box_half_extents(station)).tolist()


def fig4(seed: int = 0, trials: int = 2, jobs: int = 2, cg_duration: float = 6.0,
         progress: bool | str = True) -> dict:
    """Plain data of Fig. 4(c, d): per trial the arms' x–y polylines and the box's x–y, yaw over time.

    {"shoulders": {side: [x, y, z]}, "box_size": [x, y, z] (m), "trials": [{"seed", "held",
    "reason", "t", "box": [[x, y, yaw], …], "arms": {side: [[[x, y] × 3 (shoulder, elbow, wrist)], …]}}]}
    """
    shoulders, box_size = shoulders_and_box_size()
    results = run_fig5(trials, seed, jobs, cg_duration, progress=progress)
    out = []
    for r in results:
        arms = {}
        for side, samples in r["elbows"].items():
            shoulder = shoulders[side][:2]
            # elbows holds link3, link4, link6 per sample; link4 sits 4.5 cm from link3 (the
            # elbow offset), so the drawn elbow is link3.
            arms[side] = [[shoulder, links[0][:2], links[2][:2]] for links in samples]
        yaw = r.get("box_yaw") or [r["box_xy_yaw"][2]] * len(r["box_xyz"])
        out.append({"seed": r["seed"], "held": r["held"], "reason": r["reason"],
                    "t": r["t"][::10][:len(r["box_xyz"])],
                    "box": [[p[0], p[1], a] for p, a in zip(r["box_xyz"], yaw, strict=False)],
                    "arms": arms})
    return {"shoulders": shoulders, "box_size": box_size, "trials": out}
