"""`dexter-drake sweep`: the whole inspection over seeded placements, measured like a grasping
benchmark (success rates, failure reasons, a success map).

Trial i of a sweep with seed S is the inspection (`phases.inspection`: localize → reach →
grasp → φ_cg → φ_R3 → read, every stage run, ``stop_when_reliable=False``) with seed
s_i = 1000·S + i — the box at `workspace.seeded_pose(s_i)` (the pose ``inspect --seed s_i``
draws; with ``region=REQUIRED`` the draw from the issue's whole box of ranges, reachable or not)
— and a pattern drawn from one generator seeded with S: half the trials one of Fig. 9's
nine patterns (classified among its class), half a random Code 39 text of 1–8 characters
classified among itself and two random distractor texts (the label's module fits the longest,
`barcodes.label_pattern`). The same seed gives the same report.

A trial's verdict (plain data, `SWEEP_KEYS`): ``held`` — lifted clear of the table, both hands
pressing, slip < 5 mm since the grasp closed (`grasp.hold_failure`) through φ_cg and φ_R3;
``read_correct`` — the last read classified the label as itself and, for a Code 39 label, zxing-cpp
decoded its text; ``stage_reached`` — the last of `inspection.RUN_STAGES` completed; ``reason`` —
the failed stage and why, or why the read was wrong ("" when both held and read).
"""

from __future__ import annotations

import math
import re
import time
from collections import Counter

import numpy as np

from dexter_drake.dexter.workspace import REQUIRED, WORKSPACE, Workspace, seeded_pose
from dexter_drake.perception.barcodes import pattern_names

SWEEP_KEYS = ("seed", "x", "y", "yaw", "pattern", "candidates", "localization_error_m", "yaw_error_rad",
              "held", "max_slip_m", "stage_reached", "read_correct", "decoded", "reason", "wall_s")
PLAN_KEYS = ("seed", "x", "y", "yaw", "pattern", "candidates")  # a row's part that its plan fixes
CODE39_ALPHABET = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-. $/+%"
MAX_RANDOM_LENGTH = 8


def random_text(rng: np.random.Generator) -> str:
    """A random Code 39 text of 1–MAX_RANDOM_LENGTH characters, not one of Fig. 9's names, no
    leading or trailing space."""
    while True:
        n = int(rng.integers(1, MAX_RANDOM_LENGTH + 1))
        text = "".join(rng.choice(list(CODE39_ALPHABET), n))
        if text.strip() == text and text.upper() not in pattern_names():
            return text


REGIONS = {"reachable": WORKSPACE, "required": REQUIRED}


def sweep_plan(trials: int, seed: int, region: Workspace = WORKSPACE) -> list[dict]:
    """The trials' seeds, poses and patterns (plain data), drawn as the module docstring says."""
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed}")
    rng = np.random.default_rng(seed)
    plan = []
    for i in range(trials):
        seed_i = 1000 * seed + i
        x, y, yaw = seeded_pose(seed_i, region)
        if rng.random() < 0.5:
            pattern, candidates = str(rng.choice(pattern_names())), None
        else:
            pattern = random_text(rng)
            candidates = [pattern, random_text(rng), random_text(rng)]
        plan.append({"seed": seed_i, "x": x, "y": y, "yaw": yaw, "pattern": pattern,
                     "candidates": candidates})
    return plan


def _number(row: dict, key: str, optional: bool = False, minimum: float | None = None) -> None:
    value = row[key]
    if value is None and optional:
        return
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{key} must be a finite number{' or null' if optional else ''}, got {value!r}")
    if minimum is not None and value < minimum:
        raise ValueError(f"{key} must be at least {minimum:g}, got {value!r}")


def _typed(row: dict, key: str, kind: type, optional: bool = False) -> None:
    value = row[key]
    taken = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
    if not (taken or (optional and value is None)):
        name = {bool: "true or false", str: "a text", int: "an integer"}[kind]
        raise ValueError(f"{key} must be {name}{' or null' if optional else ''}, got {value!r}")


def check_row(row) -> dict:
    """Check a sweep row read back (a partial file's) as `trial_verdict` writes one.

    Args:
        row: The row: exactly `SWEEP_KEYS`, each of its type (a bool is not a number, a text not
            a list), every number finite, the errors, the slip and the wall time not negative.

    Returns:
        `row` itself.

    Raises:
        ValueError: Naming the first field that is missing, unknown or not as above.
    """
    if not isinstance(row, dict):
        raise ValueError(f"a row must be a JSON object, got {type(row).__name__}")
    missing = [k for k in SWEEP_KEYS if k not in row]
    extra = sorted(set(row) - set(SWEEP_KEYS))
    if missing or extra:
        raise ValueError(f"missing {', '.join(missing)}" if missing else f"unknown field {', '.join(extra)}")
    _typed(row, "seed", int)
    _number(row, "seed", minimum=0)
    for key in ("x", "y", "yaw"):
        _number(row, key)
    for key in ("localization_error_m", "yaw_error_rad", "max_slip_m"):
        _number(row, key, optional=True, minimum=0)
    _number(row, "wall_s", minimum=0)
    for key, kind in (("pattern", str), ("held", bool), ("read_correct", bool), ("stage_reached", str),
                      ("reason", str)):
        _typed(row, key, kind)
    _typed(row, "decoded", str, optional=True)
    candidates = row["candidates"]
    if candidates is not None and not (isinstance(candidates, list)
                                       and all(isinstance(c, str) for c in candidates)):
        raise ValueError(f"candidates must be a list of texts or null, got {candidates!r}")
    return row


def _finite(value):
    return value if isinstance(value, float) and math.isfinite(value) else None


def trial_verdict(plan: dict, report: dict, wall_s: float) -> dict:
    """One sweep row (`SWEEP_KEYS`) from an inspection report (plain data)."""
    grasp = report["grasp"]
    stages = report["stages"]
    last = stages[-1] if stages else None
    held = bool(grasp.get("held"))
    label_text = None if plan["pattern"].upper().startswith("LOW-") else plan["pattern"].upper()
    read_correct = bool(last and last["correct"] and (label_text is None or last["decoded"] == label_text))
    reason = report["failure"]
    if not reason and not read_correct:
        reason = (f"read at {last['name']}: classified as {last['classified_as']}, decoded "
                  f"{last['decoded']!r}" if last else "no read")
    return {**{k: plan[k] for k in ("seed", "x", "y", "yaw", "pattern", "candidates")},
            "localization_error_m": _finite(report["localization_error_m"]),
            "yaw_error_rad": _finite(report.get("yaw_error_rad")),
            "held": held, "max_slip_m": _finite(grasp.get("max_slip_m")),
            "stage_reached": report.get("stage_reached", ""), "read_correct": read_correct,
            "decoded": last["decoded"] if last else None, "reason": reason, "wall_s": wall_s}


def _trial_job(plan: dict) -> dict:
    from dexter_drake.dexter.scenario import Scenario
    from dexter_drake.perception.barcodes import candidate_pool
    from dexter_drake.phases.inspection import Inspection

    start = time.perf_counter()
    try:
        pool = candidate_pool(plan["pattern"], plan["candidates"])
        base = Scenario()
        base.box_position = [plan["x"], plan["y"], base.box_position[2]]
        base.box_yaw = plan["yaw"]
        inspection = Inspection(plan["pattern"], pool, plan["seed"], stop_when_reliable=False,
                                scenario=base, fixed=frozenset({"box_position", "box_yaw"}))
        report = inspection.run().to_dict()
    except Exception as e:  # a crashed trial is a failed trial with its reason, never a traceback
        return {**{k: plan[k] for k in ("seed", "x", "y", "yaw", "pattern", "candidates")},
                "localization_error_m": None, "yaw_error_rad": None, "held": False, "max_slip_m": None,
                "stage_reached": "", "read_correct": False, "decoded": None,
                "reason": f"crashed: {type(e).__name__}: {e}".splitlines()[0],
                "wall_s": time.perf_counter() - start}
    return trial_verdict(plan, report, time.perf_counter() - start)


def reason_kind(reason: str) -> str:
    """A reason with its numbers blanked ("slipped 62 mm during φ_cg" → "slipped # mm during
    φ_cg"), so that the failure table counts kinds."""
    return re.sub(r"-?\d+(\.\d+)?", "#", reason) if reason else ""


def summarize(rows: list[dict], region: Workspace = WORKSPACE) -> dict:
    """Rates, medians and the failure-reason table of a sweep's rows."""
    n = len(rows)

    def values(key):
        return [r[key] for r in rows if r[key] is not None]

    loc, yaw, slip = values("localization_error_m"), values("yaw_error_rad"), values("max_slip_m")
    reasons = Counter(reason_kind(r["reason"]) for r in rows if r["reason"])
    return {
        "trials": n,
        "held_rate": sum(r["held"] for r in rows) / n,
        "read_rate": sum(r["read_correct"] for r in rows) / n,
        "success_rate": sum(r["held"] and r["read_correct"] for r in rows) / n,
        "median_wall_s": float(np.median([r["wall_s"] for r in rows])),
        "localization_error_m": {"median": float(np.median(loc)), "max": float(max(loc))} if loc else None,
        "yaw_error_rad": {"median": float(np.median(yaw)), "max": float(max(yaw))} if yaw else None,
        "max_slip_m": {"median": float(np.median(slip)), "max": float(max(slip))} if slip else None,
        "stage_reached": dict(Counter(r["stage_reached"] for r in rows)),
        "failure_reasons": [{"reason": k, "trials": v} for k, v in reasons.most_common()],
        "workspace": region.to_dict(),
    }


def run_sweep(trials: int, seed: int, jobs: int = 2, scheduler: str | None = None,
              progress: bool | str = True, on_row=None, region: Workspace = WORKSPACE,
              done: dict[int, dict] | None = None) -> dict:
    """{"trials": rows in seed order, "summary": `summarize`} on a process pool of `jobs` workers
    or the dask cluster at `scheduler` (`batch`); `on_row(row)` as each one finishes.

    `done`: rows already measured (trial index → row, e.g. read back from an interrupted run's
    partial file); only the other trials run, and the report is the one the whole run would give.
    A `done` row that is not its trial's plan (seed, pose, pattern, candidates) is a ValueError."""
    from dexter_drake.batch import make_executor, run_batch

    plan = sweep_plan(trials, seed, region)
    done = dict(done or {})
    for i, row in done.items():
        if not 0 <= i < trials or any(row.get(k) != plan[i][k] for k in PLAN_KEYS):
            raise ValueError(f"row {i} (seed {row.get('seed')}) is not trial {i} of this sweep")
    todo = [i for i in range(trials) if i not in done]
    each = (lambda i, row: on_row(row)) if on_row else None
    work = [plan[i] for i in todo]
    if not work:
        ran = []
    elif jobs <= 1 and scheduler is None:
        ran = run_batch(_trial_job, work, None, label="sweep", progress=progress, on_result=each)
    else:
        with make_executor(jobs, scheduler, tasks_per_worker=1) as executor:
            ran = run_batch(_trial_job, work, executor, label="sweep", progress=progress, on_result=each)
    rows_by_index = {**done, **dict(zip(todo, ran, strict=True))}
    rows = [rows_by_index[i] for i in range(trials)]
    return {"seed": seed, "trials": rows, "summary": summarize(rows, region)}
