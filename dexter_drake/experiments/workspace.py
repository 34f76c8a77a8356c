"""The stated workspace, measured: a grid of grasp trials (reach R1, φ_wc, φ_cg) over box poses.

Each trial is given the box's true pose, isolating control from perception (the sweep measures
the whole task with the stereo estimate); its verdict is `phases.grasp.run_grasp_trial`'s (held:
lifted, both hands pressing, slip < 5 mm).
"""

from __future__ import annotations

from dexter_drake.batch import make_executor, run_batch
from dexter_drake.dexter.workspace import WORKSPACE
from dexter_drake.phases.grasp import run_grasp_trial, scenario_for


def _grasp_job(args) -> dict:
    x, y, yaw, cg_duration = args
    try:
        trial = run_grasp_trial(scenario_for(x, y, yaw), cg_duration=cg_duration)
        held, reason, slip, lift = trial.held, trial.reason, trial.max_slip_m, trial.lift_m
    except Exception as e:  # a crashed trial is a failed trial with its reason
        held, reason, slip, lift = False, f"crashed: {e}", float("nan"), float("nan")
    return {"x": x, "y": y, "yaw": yaw, "held": held, "reason": reason, "max_slip_m": slip,
            "lift_m": lift}


def measure_workspace(poses: list[tuple[float, float, float]], cg_duration: float = 2.0,
                      jobs: int = 2, scheduler: str | None = None, progress: bool | str = True,
                      on_pose=None) -> dict:
    """One grasp trial per pose (`grasp.run_grasp_trial`, `cg_duration` s of φ_cg): plain data
    {"poses": [{x, y, yaw, held, reason, max_slip_m, lift_m}], "workspace": WORKSPACE bounds};
    `on_pose(result)` as each one finishes."""
    work = [(*pose, cg_duration) for pose in poses]
    each = (lambda i, result: on_pose(result)) if on_pose else None
    if jobs <= 1 and scheduler is None:
        results = run_batch(_grasp_job, work, None, label="workspace", progress=progress, on_result=each)
    else:
        with make_executor(jobs, scheduler) as executor:
            results = run_batch(_grasp_job, work, executor, label="workspace", progress=progress,
                                on_result=each)
    return {"cg_duration_s": cg_duration, "workspace": WORKSPACE.to_dict(), "poses": results}
