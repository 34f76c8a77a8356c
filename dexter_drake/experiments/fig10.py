"""Fig. 10: the classification error of each frequency class at the three stages (Sec. VI-C).

"Figure 10 shows the accuracy in classification for each pattern set at each of the three
locations (on the table, at the most bimanual manipulable position, and where there is the most
visual acuity, subject to self-collisions). Each classification bar is the average result from
ten trials."

**Design (ours, for speed; the physics is the same).** The motion of the inspection does not
depend on the pattern printed on the box — no controller looks at the label's bars — so each trial
runs ONE inspection (`phases.inspection`, label "ROBOT", ``stop_when_reliable=False``, every
stage read) with the trial's seed, which draws the box's pose on the table. The plant's positions q
at the three reads (the box's pose is in q) are then replayed in one camera station per Fig. 9
pattern (one batch job per pattern, reading every trial), and read as the inspection reads: both cameras
rendered through the camera model (`capture_stereo`, the sensor noise seeded per trial, pattern and
stage), the left view read by the pixels-only reader (`perception.reader`) among the candidates of
its class, searching first where the robot believed the label was at that stage (the recorded
belief: the stereo fix, then the grasp-time estimate carried by the palm). Every trial reads **all
nine** patterns, so a bar of ``trials`` = N trials averages 3·N reads (the paper: ten trials per
pattern set, i.e. per bar). A read is wrong when ``classified_as`` is not the true name;
"unreadable" counts as wrong, as in the paper's bars. A trial whose inspection fails (no grasp, the
box slipped) contributes no reads and is listed under ``failures``.

Trial k uses inspection seed ``seed + k``; same seed, same report.

``px_per_period`` is measured on the image: the width of the bars' quadrilateral the reader found
(first bar to last bar) over the printed pattern's number of periods (which pattern is printed is
scoring knowledge; the reader's own gate uses each candidate's periods). ``found`` is the share of
reads in which the reader found the barcode, ``corner_error_px_max`` the largest distance of a found
corner to the true projection. ``px_per_period_pinhole`` is f·T/Z with Z the label centre's depth
along the optical axis.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform

from dexter_drake.batch import make_executor, run_batch
from dexter_drake.dexter.cameras import FOCAL_PX
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import Station, build_station
from dexter_drake.dexter.vision import (
    barcode_corners_px,
    barcode_scanline,
    camera_pose,
    capture_stereo,
    predicted_region,
)
from dexter_drake.perception.barcodes import FREQUENCY_CLASSES, candidates, pattern_names
from dexter_drake.perception.classifier import UNREADABLE
from dexter_drake.perception.reader import read_barcode
from dexter_drake.phases.inspection import STAGES, recorded_inspection
from dexter_drake.plain_data import json_safe

MOTION_PATTERN = "ROBOT"  # the label on the box during the recorded motion (it does not steer it)


def read_pattern(station: Station, context, q: np.ndarray, X_WB_believed: RigidTransform,
                 noise_seed: tuple[int, ...]) -> dict:
    """Read the station's label with the plant at positions `q` as the inspection reads it: the
    pixels-only reader (`perception.reader`) on the left image, searching first where the robot
    believed the label was (`X_WB_believed`); the true projection only scores it."""
    plant = station.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, q)
    rgb_L, _ = capture_stereo(station, context, rng=np.random.default_rng(noise_seed))
    label = station.label
    X_WC = camera_pose(station, context, "left_camera")
    reading = read_barcode(rgb_L, candidates(label.frequency_class),
                           prior=predicted_region(X_WC, X_WB_believed, label))
    truth = barcode_corners_px(X_WC, plant.EvalBodyPoseInWorld(plant_context, station.box), label)
    found = reading.found and truth is not None
    view = barcode_scanline(station, context)
    return {
        "pattern": label.name,
        "frequency_class": label.frequency_class,
        "classified_as": reading.classified_as,
        "correct": reading.classified_as == label.name,
        "reason": reading.reason,
        "decoded": reading.decoded,
        "found": reading.found,
        "corner_error_px": float(np.max(np.linalg.norm(reading.corners_px - truth, axis=1)))
        if found else math.nan,
        # Scoring: the found bars' width over the printed pattern's number of periods.
        "px_per_period": reading.printed_width_px * label.period_mm / label.printed_width_mm,
        "px_per_period_pinhole": FOCAL_PX * label.period_mm / 1000.0 / view.depth_m,
    }


def record_motion(seed: int) -> dict:
    """Phase 1 of a trial: one recorded inspection (label `MOTION_PATTERN`, every stage read) with
    inspection seed `seed`; its stage distances and MoL, and the plant's q at each read."""
    report, positions = recorded_inspection(MOTION_PATTERN, seed)
    failure = report["failure"] or ("" if set(positions) == set(STAGES) else "not every stage was read")
    return {"seed": seed, "failure": failure,
            "stages": {s["name"]: {"distance_m": s["distance_m"], "mol": s["mol"]} for s in report["stages"]},
            "positions": {} if failure else {stage: positions[stage] for stage in STAGES},
            "beliefs": {} if failure else {stage: report["believed_box_poses"][stage] for stage in STAGES}}


def read_pattern_at_stages(args: tuple[str, list[tuple[int, dict, dict]]]) -> list[dict]:
    """Phase 2: one station with the label `name` (built once) reads it at every stage of every
    recorded motion (seed, stage → q, stage → believed X_WB); the sensor noise is seeded by
    (seed, pattern, stage)."""
    name, motions = args
    station = build_station(Scenario(cameras=True, barcode=name))
    context = station.create_context()
    i = pattern_names().index(name)
    return [{"seed": seed, "stage": stage,
             **read_pattern(station, context, q, RigidTransform(np.asarray(beliefs[stage])), (seed, i, j))}
            for seed, positions, beliefs in motions for j, (stage, q) in enumerate(positions.items())]


def _mean(values) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(values)) if values else math.nan


def summarize(trials: list[dict], reads: list[dict]) -> dict:
    """The Fig. 10 report from the motions' and the reads' plain records (module docstring)."""
    good = [t for t in trials if not t["failure"]]

    def of(cls=None, stage=None, name=None):
        return [r for r in reads if (cls is None or r["frequency_class"] == cls)
                and (stage is None or r["stage"] == stage) and (name is None or r["pattern"] == name)]

    def rate(rs, key):
        return float(np.mean([bool(key(r)) for r in rs])) if rs else math.nan

    error = {c: {s: rate(of(c, s), lambda r: not r["correct"]) for s in STAGES} for c in FREQUENCY_CLASSES}
    unreadable = {c: {s: rate(of(c, s), lambda r: r["classified_as"] == UNREADABLE) for s in STAGES}
                  for c in FREQUENCY_CLASSES}
    px = {c: {s: _mean(r["px_per_period"] for r in of(c, s)) for s in STAGES} for c in FREQUENCY_CLASSES}
    pinhole = {c: {s: _mean(r["px_per_period_pinhole"] for r in of(c, s)) for s in STAGES}
               for c in FREQUENCY_CLASSES}
    per_pattern = {}
    for name in pattern_names():
        per_pattern[name] = {}
        for s in STAGES:
            rs = of(stage=s, name=name)
            outcomes: dict[str, int] = {}
            for r in rs:
                outcomes[r["classified_as"]] = outcomes.get(r["classified_as"], 0) + 1
            per_pattern[name][s] = {"reads": len(rs), "correct": sum(r["correct"] for r in rs),
                                    "classified_as": outcomes,
                                    "reasons": sorted({r["reason"] for r in rs if r["reason"]})}
    found = {c: {s: rate(of(c, s), lambda r: r["found"]) for s in STAGES} for c in FREQUENCY_CLASSES}
    corner_error = {c: {s: max((r["corner_error_px"] for r in of(c, s)
                                if math.isfinite(r["corner_error_px"])), default=math.nan)
                        for s in STAGES} for c in FREQUENCY_CLASSES}
    decoded = {name: {s: rate(of(stage=s, name=name), lambda r, n=name: r["decoded"] == n)
                      for s in STAGES} for name in pattern_names()}
    return json_safe({
        "trials": len(trials),
        "error": error,
        "distance_m": {s: _mean(t["stages"][s]["distance_m"] for t in good) for s in STAGES},
        "px_per_period": px,
        "px_per_period_source": "the reader's found bar width in the left image / the printed "
                                "pattern's periods",
        "found": found,
        "corner_error_px_max": corner_error,
        "px_per_period_pinhole": pinhole,
        "unreadable": unreadable,
        "mol": {s: _mean(t["stages"][s]["mol"] for t in good) for s in STAGES},
        "decoded": decoded,
        "per_pattern": per_pattern,
        "reads_per_bar": {c: len(of(c, STAGES[0])) for c in FREQUENCY_CLASSES},
        "design": "every trial reads all nine Fig. 9 patterns at the stages of one recorded inspection",
        "seeds": [t["seed"] for t in trials],
        "failures": [{"seed": t["seed"], "failure": t["failure"]} for t in trials if t["failure"]],
    })


def fig10(trials: int = 10, seed: int = 0, jobs: int = 2, scheduler: str | None = None,
          progress: bool = True) -> dict:
    """Fig. 10 over `trials` seeded trials (inspection seeds seed … seed + trials − 1) in `jobs`
    processes or on the dask cluster at `scheduler`; ``jobs <= 1`` without a scheduler runs here.

    Two batches: the trials' motions, then one job per pattern reading all of them (one camera
    station per pattern alive at a time in a worker, not nine)."""
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    seeds = [seed + k for k in range(trials)]

    def batches(executor) -> tuple[list[dict], list[dict]]:
        motions = run_batch(record_motion, seeds, executor, label="fig10 motions", progress=progress)
        recorded = [(m["seed"], m["positions"], m["beliefs"]) for m in motions if not m["failure"]]
        reads = run_batch(read_pattern_at_stages, [(name, recorded) for name in pattern_names()],
                          executor, label="fig10 reads", progress=progress)
        return [{k: v for k, v in m.items() if k not in ("positions", "beliefs")} for m in motions], \
            [r for per_pattern in reads for r in per_pattern]

    if jobs <= 1 and scheduler is None:
        return summarize(*batches(None))
    with make_executor(jobs, scheduler) as executor:
        return summarize(*batches(executor))


# The paper's qualitative pattern (Sec. VI-C, Fig. 10) ------------------------------------------
MAX_ERROR = 0.10


def paper_claims(report: dict) -> list[dict]:
    """Each claim of Fig. 10 that our report can be checked against: text, ours, passed.
    (A stage without reads — every trial failed — has error None and fails every claim on it.)"""
    nan = math.nan
    e = {c: {s: nan if v is None else v for s, v in by.items()} for c, by in report["error"].items()}
    px = {c: {s: nan if v is None else v for s, v in by.items()} for c, by in report["px_per_period"].items()}
    decoded = {n: {s: nan if v is None else v for s, v in by.items()} for n, by in report["decoded"].items()}
    claims = [
        {"claim": "low classified at every stage (error <= 10 %)",
         "ours": ", ".join(f"{s} {100 * e['low'][s]:.0f} %" for s in STAGES),
         "passed": all(e["low"][s] <= MAX_ERROR for s in STAGES)},
        {"claim": "high unresolvable on the table (< 2 px/period)",
         "ours": f"{px['high']['table']:.2f} px/period, error {100 * e['high']['table']:.0f} %",
         "passed": px["high"]["table"] < 2.0 and e["high"]["table"] > MAX_ERROR},
        {"claim": "high classified after R3 (error <= 10 %)",
         "ours": f"{100 * e['high']['acute']:.0f} %", "passed": e["high"]["acute"] <= MAX_ERROR},
        {"claim": "no class's error rises from one stage to the next",
         "ours": "; ".join(f"{c} " + " -> ".join(f"{100 * e[c][s]:.0f}" for s in STAGES)
                           for c in FREQUENCY_CLASSES),
         "passed": all(e[c][b] <= e[c][a] for c in FREQUENCY_CLASSES
                       for a, b in zip(STAGES, STAGES[1:], strict=False))},
        {"claim": "zxing-cpp decodes ROBOT, DEXTER, AMHERST at the R3 stage",
         "ours": ", ".join(f"{n} {100 * decoded[n]['acute']:.0f} %" for n in ("ROBOT", "DEXTER", "AMHERST")),
         "passed": all(decoded[n]["acute"] == 1.0 for n in ("ROBOT", "DEXTER", "AMHERST"))},
    ]
    return claims
