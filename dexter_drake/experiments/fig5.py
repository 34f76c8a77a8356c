"""Fig. 5: κ_m of each arm and their mean under φ_cg = φ_R2 ◁ φ_wc (Eq. 12), over six trials.

"The plot shows the measure of manipulability (MoM) for each arm individually, and averaged over
6 trials ... The average MoM was the metric optimized, as can be seen by the signal's monotonic
increase" (Sec. VI-B). Each trial starts from a seeded box pose (`grasp.fig5_poses`); a trial that
fails (never reached, no closure, dropped) keeps its reason and is left out of the average and of
the claims — never counted as a result.

The claims, checked per held trial on the logged series (one sample per control period, 10 ms by default):

- monotonic: after `SETTLE_S` of contact settling, no sample of the mean κ_m is lower than the one
  before by more than `MOM_TOLERANCE` (numerical noise of the contact solve; κ_m ≈ 0.1–0.2 here);
- higher: the mean κ_m ends higher than it started.
"""

from __future__ import annotations

import math

import numpy as np

from dexter_drake.phases.grasp import SETTLE_S, run_fig5

MOM_TOLERANCE = 1e-5  # per control sample: the largest decrease of mean κ_m counted as noise


def manipulability_claims(trial: dict, tolerance: float = MOM_TOLERANCE, settle_s: float = SETTLE_S) -> dict:
    """The paper's two claims on one trial's mean κ_m series (plain data)."""
    t, mom = np.array(trial["t"], dtype=float), np.array(trial["mom_mean"], dtype=float)
    if not trial.get("held") or mom.size < 2:
        return {"seed": trial["seed"], "checked": False, "monotonic": None, "higher": None,
                "largest_decrease": None, "start": None, "end": None}
    settled = mom[t >= settle_s]
    steps = np.diff(settled)
    largest_decrease = float(max(0.0, -steps.min())) if steps.size else 0.0
    return {"seed": trial["seed"], "checked": True, "monotonic": largest_decrease <= tolerance,
            "higher": bool(mom[-1] > mom[0]), "largest_decrease": largest_decrease,
            "start": float(mom[0]), "end": float(mom[-1])}


def average_over_trials(trials: list[dict]) -> dict:
    """κ_m per arm and mean, averaged sample by sample over the held trials (common length)."""
    held = [r for r in trials if r.get("held") and r["t"]]
    if not held:
        return {"trials": 0, "t": [], "mom_left": [], "mom_right": [], "mom_mean": []}
    n = min(len(r["t"]) for r in held)
    out = {"trials": len(held), "t": held[0]["t"][:n]}
    for key in ("mom_left", "mom_right", "mom_mean"):
        out[key] = np.mean([r[key][:n] for r in held], axis=0).tolist()
    return out


def fig5(trials: int = 6, seed: int = 0, jobs: int = 2, cg_duration: float = 6.0,
         scheduler: str | None = None, progress: bool | str = True) -> dict:
    """Plain data of Fig. 5: {"trials" (GraspTrial dicts), "average", "claims", "tolerance", …}."""
    results = run_fig5(trials, seed, jobs, cg_duration, scheduler, progress)
    claims = [manipulability_claims(r) for r in results]
    checked = [c for c in claims if c["checked"]]
    return {
        "seed": seed, "cg_duration_s": cg_duration, "tolerance": MOM_TOLERANCE, "settle_s": SETTLE_S,
        "trials": results, "average": average_over_trials(results), "claims": claims,
        "all_held": all(r["held"] for r in results),
        "all_monotonic": bool(checked) and all(c["monotonic"] for c in checked),
        "all_higher": bool(checked) and all(c["higher"] for c in checked),
    }


def without_nan(value):
    """`value` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: without_nan(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [without_nan(v) for v in value]
    return value
