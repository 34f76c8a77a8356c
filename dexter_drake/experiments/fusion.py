"""`dexter-drake fusion`: eyes, hands and their Kalman fusion over seeded inspections (Sec. VII).

Trial k runs one inspection (label "ROBOT", every stage read, ``stop_when_reliable=False``) with
seed ``seed + k`` and the fusion observer on (phases.fusion_observer); the trials run through
batch (a process pool or a dask cluster). Same seed, same report.

Summary, over the trials whose inspection held the box:
- ``median_error_m`` / ``p95_error_m``: the position error of M for each estimator, over the
  stage samples of φ_cg's end ("manipulable") and φ_R3's end ("acute"), and per stage;
- ``stages.every_sample``: the same over every 10 Hz sample of the held phases (the eyes only at
  their 2 Hz fixes): between fixes the fused estimate leans on the hands;
- ``nees_mean``: the mean NEES of each estimator against its own covariance over the same samples,
  with ``nees_bounds_95`` the two-sided 95 % region of the mean of that many independent χ²(3)
  values (one per trial and stage: trials are independent, two stages of one trial are not quite);
- ``size_error_m``: |estimate − true| of the box's width along the squeeze axis (fused), and each
  sensor's;
- ``visual_sigma_vs_mol``: how σ_v = sqrt(trace Σ_v) and the ellipsoid's volume sqrt(det Σ_v)
  change from "manipulable" to "acute" as φ_R3 raises the MoL (for an isotropic Σ_γ = σ²I the
  volume is σ³/MoL exactly), and ``kinematic_sigma_vs_mom``: how the encoder part of Σ_k changes
  from the grasp to the end of φ_cg as φ_kc raises κ_m (medians of per-trial ratios).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from dexter_drake.batch import make_executor, run_batch
from dexter_drake.cache import code_fingerprint
from dexter_drake.errors import DexterDrakeError
from dexter_drake.estimation.kalman import nees_bounds
from dexter_drake.phases.inspection import Inspection
from dexter_drake.plain_data import json_safe

ESTIMATORS = ("visual", "kinematic", "fused")
FUSED_STAGES = ("manipulable", "acute")
HELD_PHASES = ("cg", "acute", "wc", "manipulable")  # the samples' phases while the box is held
PATTERN = "ROBOT"


def fusion_trial(job: tuple[int, bool]) -> dict:
    """One inspection with the fusion observer; `job` = (seed, keep the left camera's images)."""
    seed, keep_images = job
    inspection = Inspection(PATTERN, seed=seed, stop_when_reliable=False, fusion=True)
    report = inspection.run()
    trial = {"seed": seed, "failure": report.failure, "held": report.grasp.get("held"),
             "max_slip_m": report.grasp.get("max_slip_m"), "wall_s": report.wall_s, **report.fusion}
    if keep_images:
        trial["_images"] = dict(inspection.images)
    return trial


def _percentiles(values) -> dict:
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return {"median": None, "p95": None, "n": 0}
    return {"median": float(np.median(values)), "p95": float(np.percentile(values, 95)), "n": len(values)}


def _ratio(a, b):
    return a / b if a is not None and b not in (None, 0.0) else None


def summarize(trials: list[dict]) -> dict:
    ok = [t for t in trials if not t["failure"] and t.get("started")]
    stage_rows = [s for t in ok for s in t["stages"] if s["name"] in FUSED_STAGES]
    per_estimator = {e: _percentiles([s[f"error_{e}_m"] for s in stage_rows]) for e in ESTIMATORS}
    per_stage = {}
    for name in ("table", *FUSED_STAGES):
        rows = [s for t in trials for s in t["stages"] if s["name"] == name]
        per_stage[name] = {e: _percentiles([s[f"error_{e}_m"] for s in rows]) for e in ESTIMATORS}
        per_stage[name]["sigma_fused_m"] = _percentiles([s["sigma_fused_m"] for s in rows])
        per_stage[name]["fused_no_worse_than_best"] = _fraction(
            [s["error_fused_m"] <= min(s["error_visual_m"], s["error_kinematic_m"]) for s in rows
             if None not in (s["error_fused_m"], s["error_visual_m"], s["error_kinematic_m"])])
    held = [s for t in ok for s in t.get("samples", ()) if s["phase"] in HELD_PHASES]
    every = per_stage["every_sample"] = {
        e: _percentiles([s[e]["error_m"] for s in held if e in s]) for e in ESTIMATORS}
    every["sigma_fused_m"] = _percentiles([s["fused"]["sigma_m"] for s in held if "fused" in s])
    every["fused_no_worse_than_best"] = _fraction(
        [s["fused"]["error_m"] <= min(s["visual"]["error_m"], s["kinematic"]["error_m"]) for s in held
         if "visual" in s and "kinematic" in s])
    nees_values = {e: [s[f"nees_{e}"] for s in stage_rows if s[f"nees_{e}"] is not None] for e in ESTIMATORS}
    counts = {e: len(v) for e, v in nees_values.items()}
    n = min(counts.values()) if counts else 0
    sizes = [t["size"] for t in ok]

    def size_errors(key):
        if key is None:
            return [abs(s["estimate_m"] - s["true_m"]) for s in sizes if s["estimate_m"] is not None]
        return [abs(s[key]["estimate_m"] - s["true_m"]) for s in sizes if s.get(key)]

    mol_rows = [(_stage(t, "manipulable"), _stage(t, "acute")) for t in ok]
    grasp_rows = [(t.get("grasp"), _stage(t, "manipulable")) for t in ok]
    volumes = [(_volume(t, "manipulable", "visual", "R"), _volume(t, "acute", "visual", "R")) for t in ok]
    k_volumes = [tuple(_volume(t, read, "kinematic", "R_encoder") for read in ("grasp", "manipulable"))
                 for t in ok]
    return {
        "trials_ok": len(ok),
        "median_error_m": {e: per_estimator[e]["median"] for e in ESTIMATORS},
        "p95_error_m": {e: per_estimator[e]["p95"] for e in ESTIMATORS},
        "stages": per_stage,
        "nees_mean": {e: float(np.mean(v)) if v else None for e, v in nees_values.items()},
        "nees_median": {e: float(np.median(v)) if v else None for e, v in nees_values.items()},
        "nees_count": counts,
        "nees_bounds_95": list(nees_bounds(3, n)) if n else None,
        "size_error_m": _percentiles(size_errors(None)),
        "size_error_eyes_m": _percentiles(size_errors("eyes")),
        "size_error_hands_m": _percentiles(size_errors("hands")),
        "size_sigma_m": _percentiles([s["sigma_m"] for s in sizes]),
        "visual_sigma_vs_mol": {
            "sigma_ratio_acute_over_manipulable": _median(
                [_ratio(a["sigma_visual_m"], m["sigma_visual_m"]) for m, a in mol_rows if m and a]),
            "mol_ratio_acute_over_manipulable": _median(
                [_ratio(a["mol"], m["mol"]) for m, a in mol_rows if m and a]),
            "volume_ratio_acute_over_manipulable": _median([_ratio(a, m) for m, a in volumes]),
        },
        "kinematic_sigma_vs_mom": {
            "sigma_ratio_manipulable_over_grasp": _median(
                [_ratio(m["sigma_kinematic_encoder_m"], g["sigma_kinematic_encoder_m"])
                 for g, m in grasp_rows if g and m]),
            "mom_ratio_manipulable_over_grasp": _median(
                [_ratio(m["mom_mean"], g["mom_mean"]) for g, m in grasp_rows if g and m]),
            "volume_ratio_manipulable_over_grasp": _median([_ratio(m, g) for g, m in k_volumes]),
        },
    }


def _volume(trial: dict, read: str, estimator: str, key: str) -> float | None:
    """sqrt(det R) of `estimator`'s covariance at the sample of `read` (a stage, or "grasp"): the
    error ellipsoid's volume up to 4π/3 — what 1/MoL (Eq. 3) and 1/κ_m-like measures scale."""
    sample = next((s for s in trial.get("samples", ()) if s.get("read") == read or
                   (read == "grasp" and s["phase"] == "grasp")), None)
    if sample is None or estimator not in sample:
        return None
    return float(np.sqrt(max(np.linalg.det(np.array(sample[estimator][key])), 0.0)))


def _stage(trial: dict, name: str) -> dict | None:
    return next((s for s in trial["stages"] if s["name"] == name), None)


def _median(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.median(values)) if values else None


def _fraction(flags):
    return sum(flags) / len(flags) if flags else None


class CheckpointError(DexterDrakeError, OSError):
    """A finished trial cannot be saved in the checkpoint folder (a full disk, a folder made
    read-only): the batch stops, the trials saved before it kept."""


def checkpoint_key(seed: int) -> dict:
    """What a saved trial must have been measured with to be read back: the trial's arguments
    (seed, pattern, the inspection's options) and the code's fingerprint (`cache.code_fingerprint`:
    the package, the models and the libraries that render and read)."""
    return {"format": 1, "seed": seed, "pattern": PATTERN, "stop_when_reliable": False, "fusion": True,
            "code": code_fingerprint()}


def read_checkpoint(path: Path, seed: int) -> dict | None:
    """The trial of `seed` saved at `path`, or None where there is none to trust: no file, a file
    cut short (a run killed while writing it, a full disk), another format, or a trial measured
    by other code or with other arguments. Such a trial is run again."""
    from dexter_drake.files import MAX_TEXT_BYTES, read_text

    try:
        record = json.loads(read_text(path, limit=MAX_TEXT_BYTES, what="saved trial"))
    except (OSError, ValueError):  # a FIFO, a link to /dev/zero or a huge file too
        return None
    if not isinstance(record, dict) or record.get("key") != checkpoint_key(seed):
        return None
    trial = record.get("trial")
    if (not isinstance(trial, dict) or trial.get("seed") != seed
            or not isinstance(trial.get("stages"), list) or "failure" not in trial):
        return None
    return trial


def write_checkpoint(path: Path, trial: dict) -> None:
    """`trial` (its images left out) with its `checkpoint_key` at `path`, atomically."""
    from dexter_drake.files import write_atomically

    record = {"key": checkpoint_key(trial["seed"]),
              "trial": json_safe({k: v for k, v in trial.items() if k != "_images"})}
    write_atomically(path, json.dumps(record).encode())


def fusion(trials: int = 20, seed: int = 0, jobs: int = 2, scheduler: str | None = None,
           progress=True, checkpoint: Path | None = None) -> tuple[dict, dict]:
    """The batch (module doc): (report, the first trial's left-camera images per stage).

    `checkpoint`: a folder where each finished trial is saved (``trial_<seed>.json``, with its
    `checkpoint_key`) as it arrives; a trial saved there by this code with these arguments is read
    back instead of run again (`read_checkpoint`), so an interrupted batch resumes where it
    stopped (the first trial's images are then not redrawn); any other file there is run again
    and replaced.
    """
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    seeds = [seed + k for k in range(trials)]
    results: list[dict | None] = [None] * trials
    if checkpoint is not None:
        try:
            checkpoint.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise CheckpointError(f"cannot create {checkpoint}: {e.strerror or e}") from None
        stale = []
        for k, s in enumerate(seeds):
            saved = checkpoint / f"trial_{s}.json"
            results[k] = read_checkpoint(saved, s)
            if results[k] is None and saved.exists():
                stale.append(saved.name)
        if stale and progress:
            print(f"fusion: running again {len(stale)} saved trials in {checkpoint} that are cut "
                  f"short or from other code ({', '.join(stale[:3])}{', ...' if len(stale) > 3 else ''})",
                  file=sys.stderr, flush=True)
    todo = [k for k in range(trials) if results[k] is None]

    def save(i: int, trial: dict) -> None:
        if checkpoint is not None:
            try:
                write_checkpoint(checkpoint / f"trial_{trial['seed']}.json", trial)
            except OSError as e:  # a full disk: the trials saved so far stay, whole
                raise CheckpointError(f"cannot save trial {trial['seed']} in {checkpoint}: "
                                      f"{e.strerror or e}") from None

    jobs_in = [(seeds[k], k == 0) for k in todo]
    with make_executor(jobs, scheduler, tasks_per_worker=1) as executor:
        ran = run_batch(fusion_trial, jobs_in, executor if len(todo) > 1 else None, "inspections", progress,
                        on_result=save)
    for k, trial in zip(todo, ran, strict=True):
        results[k] = trial
    images = results[0].pop("_images", {}) if results and "_images" in results[0] else {}
    report = {"pattern": PATTERN, "seed": seed, "trials": results, "summary": summarize(results)}
    return json_safe(report), images
