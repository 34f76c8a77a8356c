"""The stated workspace, measured: a grid of grasp trials (reach R1, φ_wc, φ_cg) over box poses.

Each trial is given the box's true pose, isolating control from perception (the sweep measures
the whole task with the stereo estimate); its verdict is `phases.grasp.run_grasp_trial`'s (held:
lifted, both hands pressing, slip < 5 mm).
"""

from __future__ import annotations

import math
import time

import numpy as np

from dexter_drake.batch import make_executor, run_batch
from dexter_drake.control.primitives.wrench_closure import WrenchClosureParameters
from dexter_drake.dexter.workspace import WORKSPACE
from dexter_drake.estimation.binomial import clopper_pearson
from dexter_drake.phases.grasp import SLIP_MAX, failed_stage, run_grasp_trial, scenario_for

SQUEEZE_KEPT = 0.7  # a held grasp keeps at least this fraction of the squeeze target under φ_cg


def _grasp_job(args) -> dict:
    x, y, yaw, cg_duration, *scenario_path = args
    wall, cpu = time.perf_counter(), time.process_time()
    nan = float("nan")
    try:
        trial = run_grasp_trial(scenario_for(x, y, yaw, *scenario_path), cg_duration=cg_duration)
        held, reason, slip, lift = trial.held, trial.reason, trial.max_slip_m, trial.lift_m
        squeeze, closure = trial.min_squeeze_N, trial.closure_time
    except Exception as e:  # a crashed trial is a failed trial with its reason
        held, reason, slip, lift, squeeze, closure = False, f"crashed: {e}", nan, nan, nan, nan
    return {"x": x, "y": y, "yaw": yaw, "held": held, "reason": reason, "stage": failed_stage(reason),
            "max_slip_m": slip, "lift_m": lift, "min_squeeze_N": squeeze, "closure_time_s": closure,
            "wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}


def measure_workspace(poses: list[tuple[float, float, float]], cg_duration: float = 2.0,
                      jobs: int = 2, scheduler: str | None = None, progress: bool | str = True,
                      on_pose=None, scenario_path: str | None = None) -> dict:
    """One grasp trial per pose (`grasp.run_grasp_trial`, `cg_duration` s of φ_cg) in the scenario
    read from `scenario_path` (None: the built-in one; `grasp.scenario_for`): plain data
    {"poses": [{x, y, yaw, held, reason, max_slip_m, lift_m}], "workspace": WORKSPACE bounds};
    `on_pose(result)` as each one finishes."""
    work = [(*pose, cg_duration, *([scenario_path] if scenario_path else [])) for pose in poses]
    each = (lambda i, result: on_pose(result)) if on_pose else None
    if jobs <= 1 and scheduler is None:
        results = run_batch(_grasp_job, work, None, label="workspace", progress=progress, on_result=each)
    else:
        with make_executor(jobs, scheduler) as executor:
            results = run_batch(_grasp_job, work, executor, label="workspace", progress=progress,
                                on_result=each)
    return {"cg_duration_s": cg_duration, "workspace": WORKSPACE.to_dict(), "poses": results}


def grasp_map_summary(results: list[dict], confidence: float = 0.95) -> dict:
    """Plain data over `measure_workspace`'s pose results: trials, held, the held rate and its
    Clopper–Pearson interval ("ci95"), the failures counted by stage, the median CPU and wall time
    a trial, the largest slip of a held trial (m), and the least squeeze under φ_cg of a held trial
    (N) with how many held trials fell below `SQUEEZE_KEPT` of φ_wc's squeeze target."""
    n, held = len(results), sum(bool(r["held"]) for r in results)
    stages: dict[str, int] = {}
    for r in results:
        if not r["held"]:
            stage = r.get("stage") or failed_stage(r["reason"])
            stages[stage] = stages.get(stage, 0) + 1
    slips = [r["max_slip_m"] for r in results if r["held"]]
    squeezes = [r["min_squeeze_N"] for r in results
                if r["held"] and r.get("min_squeeze_N") is not None and math.isfinite(r["min_squeeze_N"])]
    floor = SQUEEZE_KEPT * WrenchClosureParameters().squeeze_target

    def median(key: str) -> float:
        values = [r[key] for r in results if r.get(key) is not None]
        return float(np.median(values)) if values else math.nan
    return {"trials": n, "held": held, "rate": held / n if n else math.nan,
            "ci95": list(clopper_pearson(held, n, confidence)) if n else [math.nan, math.nan],
            "failures_by_stage": stages, "median_cpu_s": median("cpu_s"),
            "median_wall_s": median("wall_s"), "max_held_slip_m": max(slips) if slips else math.nan,
            "slip_max_m": SLIP_MAX, "least_held_squeeze_N": min(squeezes) if squeezes else math.nan,
            "squeeze_floor_N": floor, "held_below_squeeze_floor": sum(q < floor for q in squeezes)}
