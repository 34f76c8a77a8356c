"""The plant and loop settings of a grasp trial, measured side by side: one trial per pose and setting.

A setting is plain data (`PlantSetting`): the plant's time step, its discrete contact
approximation, the control period and, optionally, the hands' hydroelastic mesh resolution. Each
trial is `phases.grasp.run_grasp_trial` at the box's true pose (reach R1, φ_wc, `cg_duration` s of
φ_cg), as the grasp map runs it, and returns one plain row: the verdict, the slip, the closure
time, κ_m over φ_cg and the process's CPU time for the trial.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from dexter_drake.estimation.binomial import clopper_pearson
from dexter_drake.phases.grasp import failed_stage, run_grasp_trial, scenario_for


@dataclass(frozen=True)
class PlantSetting:
    """One combination of the settings a grasp trial's speed depends on.

    Attributes:
        name: the setting's label in data files and tables.
        time_step: the plant's (and the joint-velocity integrator's) period, s.
        discrete_contact_approximation: Drake's SAP-family model: "sap", "similar" or "lagged".
        control_period: the controllers' sample period, s.
    """

    name: str
    time_step: float = 0.002
    discrete_contact_approximation: str = "sap"
    control_period: float = 0.005

    def scenario(self, x: float, y: float, yaw: float):
        """The grasp map's scenario for the box at (x, y, yaw) under this setting's plant."""
        s = scenario_for(x, y, yaw).with_time_step(self.time_step)
        s.plant_config.discrete_contact_approximation = self.discrete_contact_approximation
        s.control_period = self.control_period
        return s

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


# The baseline (3b932fa's plant and loop: 2 ms, SAP, 5 ms control) first; each other setting
# changes what its name says.
SETTINGS = {s.name: s for s in (
    PlantSetting(name="2ms-sap"),
    PlantSetting(name="4ms-sap", time_step=0.004),
    PlantSetting(name="5ms-sap", time_step=0.005),
    PlantSetting(name="4ms-lagged", time_step=0.004, discrete_contact_approximation="lagged"),
    PlantSetting(name="4ms-similar", time_step=0.004, discrete_contact_approximation="similar"),
    PlantSetting(name="5ms-lagged", time_step=0.005, discrete_contact_approximation="lagged"),
    PlantSetting(name="4ms-sap-10ms", time_step=0.004, control_period=0.010),
    PlantSetting(name="5ms-sap-10ms", time_step=0.005, control_period=0.010),
    PlantSetting(name="5ms-lagged-10ms", time_step=0.005, discrete_contact_approximation="lagged",
                 control_period=0.010),
    PlantSetting(name="5ms-similar-10ms", time_step=0.005, discrete_contact_approximation="similar",
                 control_period=0.010),
    PlantSetting(name="10ms-sap-10ms", time_step=0.010, control_period=0.010),
)}
BASELINE = "2ms-sap"


def measure_setting(setting: PlantSetting, x: float, y: float, yaw: float,
                    cg_duration: float = 2.0) -> dict:
    """One grasp trial of the box at (x, y, yaw) under `setting`: a plain row.

    Returns:
        {"setting", x, y, yaw, held, reason, stage, max_slip_m, lift_m, closure_time_s,
        kappa_start, kappa_end (the mean κ_m of both arms at φ_cg's first and last control tick),
        kappa_series (the mean κ_m every 0.1 s of φ_cg), cpu_s, wall_s (the whole trial, the
        diagram's build included), sim_s}.
    """
    wall, cpu = time.perf_counter(), time.process_time()
    nan = math.nan
    row = {"setting": setting.name, "x": x, "y": y, "yaw": yaw}
    try:
        trial = run_grasp_trial(setting.scenario(x, y, yaw), cg_duration=cg_duration,
                                control_period=setting.control_period)
        t = np.asarray(trial.t)
        kappa = np.asarray(trial.mom_mean)
        series = [float(np.interp(s, t, kappa)) for s in np.arange(0.0, cg_duration + 1e-9, 0.1)] \
            if kappa.size else []
        row.update(held=trial.held, reason=trial.reason, max_slip_m=trial.max_slip_m,
                   lift_m=trial.lift_m, closure_time_s=trial.closure_time,
                   kappa_start=float(kappa[0]) if kappa.size else nan,
                   kappa_end=float(kappa[-1]) if kappa.size else nan, kappa_series=series,
                   sim_s=trial.sim_s)
    except Exception as e:  # a crashed trial is a failed trial with its reason
        row.update(held=False, reason=f"crashed: {e}", max_slip_m=nan, lift_m=nan,
                   closure_time_s=nan, kappa_start=nan, kappa_end=nan, kappa_series=[], sim_s=nan)
    row["stage"] = failed_stage(row["reason"])
    row.update(cpu_s=time.process_time() - cpu, wall_s=time.perf_counter() - wall)
    return row


def summarize_setting(rows: list[dict], baseline: dict[tuple, dict] | None = None) -> dict:
    """Plain data over one setting's rows; `baseline` maps (x, y, yaw) to the baseline's row of the
    same pose, for the κ_m ascent and closure time beside it.

    Returns:
        {trials, held, rate, ci95 (Clopper–Pearson, 95 %), median_slip_mm, max_held_slip_mm,
        median_closure_s, ascent_ratio (median over poses held in both of this setting's κ_m
        ascent over φ_cg divided by the baseline's), max_kappa_diff (the largest |Δκ_m| of the
        0.1 s series beside the baseline's), closure_shift_s (median |Δ closure time|),
        median_cpu_s, total_cpu_s}.
    """
    n, held = len(rows), sum(bool(r["held"]) for r in rows)
    slips = [1e3 * r["max_slip_m"] for r in rows if r["held"]]
    closures = [r["closure_time_s"] for r in rows if math.isfinite(r["closure_time_s"])]
    ratios, diffs, shifts = [], [], []
    for r in rows:
        b = (baseline or {}).get((r["x"], r["y"], r["yaw"]))
        if b is None or not (r["held"] and b["held"]):
            continue
        ascent, ascent_b = r["kappa_end"] - r["kappa_start"], b["kappa_end"] - b["kappa_start"]
        if ascent_b != 0:
            ratios.append(ascent / ascent_b)
        k = min(len(r["kappa_series"]), len(b["kappa_series"]))
        if k:
            diffs.append(float(np.abs(np.subtract(r["kappa_series"][:k], b["kappa_series"][:k])).max()))
        shifts.append(abs(r["closure_time_s"] - b["closure_time_s"]))

    def median(values):
        return float(np.median(values)) if values else math.nan
    return {"trials": n, "held": held, "rate": held / n if n else math.nan,
            "ci95": list(clopper_pearson(held, n)) if n else [math.nan, math.nan],
            "median_slip_mm": median(slips), "max_held_slip_mm": max(slips) if slips else math.nan,
            "median_closure_s": median(closures), "ascent_ratio": median(ratios),
            "max_kappa_diff": max(diffs) if diffs else math.nan, "closure_shift_s": median(shifts),
            "median_cpu_s": median([r["cpu_s"] for r in rows]),
            "total_cpu_s": float(sum(r["cpu_s"] for r in rows))}
