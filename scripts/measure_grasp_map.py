"""Measure grasp-only trials at seeded random poses of the stated workspace, and draw the map.

    .venv/bin/python scripts/measure_grasp_map.py --random 200 --seed 2026 --jobs 1
    .venv/bin/python scripts/measure_grasp_map.py --random 200 --seed 2026 --report --causes

N poses drawn uniformly from `dexter.workspace.WORKSPACE` by one generator seeded with --seed
(`random_poses`), one grasp trial each (reach R1, phi_wc, 2 s of phi_cg; the true pose), as
scripts/measure_workspace.py, in the scenario --scenario (default: the shipped
scenarios/default.yaml, so the plant's settings are the file's; the report names them). Each result
is appended to OUT/grasp_map.partial.jsonl as it finishes; a second run with the same arguments
skips the poses already there (resumes). When every pose is measured, or with --report,
OUT/grasp_map.json and OUT/grasp_map.png are written from what the partial file holds (a report of
the poses measured so far says how many of N). With --causes each failed pose is run again with its
contact forces read (`experiments.grasp_contacts`), into OUT/grasp_map_causes.json (kept: a pose
already there is not run again) and drawn in OUT/grasp_map_causes.png.
"""

import argparse
import json
import sys
from pathlib import Path

from dexter_drake.dexter.scenario import ScenarioError, load_scenario, shipped_scenarios
from dexter_drake.dexter.workspace import random_poses
from dexter_drake.experiments.workspace import measure_workspace

parser = argparse.ArgumentParser()
parser.add_argument("--random", type=int, default=200, help="how many poses to draw")
parser.add_argument("--seed", type=int, default=2026)
parser.add_argument("--jobs", type=int, default=1)
parser.add_argument("--cg-duration", type=float, default=2.0)
parser.add_argument("--out", default=None, help="the run's folder (default: docs/grasp_map/seed<SEED>)")
parser.add_argument("--scenario", default=None,
                    help="scenario YAML (its plant settings; default: the shipped default.yaml)")
parser.add_argument("--pose", type=float, nargs=3, action="append", metavar=("X", "Y", "YAW"),
                    help="measure this pose (m, m, rad; repeatable) instead of random draws")
parser.add_argument("--report", action="store_true", help="only write the report from what is measured")
parser.add_argument("--causes", action="store_true",
                    help="re-run each failed pose with the contact results read (grasp_contacts)")
args = parser.parse_args()
if args.random < 1:
    print(f"error: --random must be at least 1, not {args.random}", file=sys.stderr)
    sys.exit(2)
scenario_path = str(args.scenario or shipped_scenarios()["default"])
try:
    plant_config = load_scenario(scenario_path).plant_config
except ScenarioError as e:
    print(f"error: {e}", file=sys.stderr)
    sys.exit(2)
plant = {"time_step": plant_config.time_step, "contact_model": plant_config.contact_model,
         "discrete_contact_approximation": plant_config.discrete_contact_approximation}
out = Path(args.out or ("docs/grasp_map/given" if args.pose else f"docs/grasp_map/seed{args.seed}"))
out.mkdir(parents=True, exist_ok=True)
partial = out / "grasp_map.partial.jsonl"
poses = [tuple(p) for p in args.pose] if args.pose else random_poses(args.random, args.seed)
source = "given" if args.pose else f"drawn (seed {args.seed})"


def measured() -> dict[tuple[float, float, float], dict]:
    if not partial.exists():
        return {}
    rows = [json.loads(line) for line in partial.read_text().splitlines() if line.strip()]
    return {(r["x"], r["y"], r["yaw"]): r for r in rows}


def save(result):  # keep what is measured if the run is stopped
    with open(partial, "a") as f:
        f.write(json.dumps(result) + "\n")


if not args.report:
    done = measured()
    todo = [p for p in poses if p not in done]
    print(f"{len(done)} of {len(poses)} poses already measured; {len(todo)} to go", flush=True)
    if todo:
        measure_workspace(todo, cg_duration=args.cg_duration, jobs=args.jobs, on_pose=save,
                          scenario_path=scenario_path)

from dexter_drake.app.plots import grasp_contacts_figure, grasp_map_figure, save_atomically  # noqa: E402
from dexter_drake.dexter.workspace import WORKSPACE  # noqa: E402
from dexter_drake.experiments.workspace import grasp_map_summary  # noqa: E402
from dexter_drake.plain_data import json_safe  # noqa: E402

done = measured()
results = [done[p] for p in poses if p in done]  # in the draw's order
if not results:
    print(f"error: nothing measured yet for these poses in {partial}", file=sys.stderr)
    sys.exit(2)
causes_path = out / "grasp_map_causes.json"
causes = json.loads(causes_path.read_text()) if causes_path.exists() else {}
if args.causes:
    from dexter_drake.experiments.grasp_contacts import contact_trace, failure_cause

    for p in results:
        key = f"{p['x']!r},{p['y']!r},{p['yaw']!r}"
        if not p["held"] and key not in causes:
            trace = contact_trace(p["x"], p["y"], p["yaw"], cg_duration=args.cg_duration,
                                  scenario_path=scenario_path)
            causes[key] = json_safe({"cause": failure_cause(trace), **trace})
            causes_path.write_text(json.dumps(causes) + "\n")
for p in results:
    key = f"{p['x']!r},{p['y']!r},{p['yaw']!r}"
    if key in causes:
        p["cause"] = causes[key]["cause"]
data = {"seed": None if args.pose else args.seed, "drawn": len(poses), "cg_duration_s": args.cg_duration,
        "plant": plant,
        "workspace": WORKSPACE.to_dict(), "poses": results, "summary": grasp_map_summary(results)}
(out / "grasp_map.json").write_text(json.dumps(json_safe(data), indent=1) + "\n")
save_atomically(grasp_map_figure(data), out / "grasp_map.png")
traced = [causes[key] for key in (f"{p['x']!r},{p['y']!r},{p['yaw']!r}" for p in results) if key in causes]
if traced:
    save_atomically(grasp_contacts_figure(traced), out / "grasp_map_causes.png")


def cause_text(cause: dict | None) -> str:
    """One table cell: what `grasp_contacts.failure_cause` measured."""
    if not cause:
        return "not re-run"
    if cause["stage"] == "cg":
        when = "never" if cause["slip_at_s"] is None else f"{cause['slip_at_s']:.2f} s after closure"
        now, least = cause["squeeze_at_N"], cause["least_squeeze_N"]
        return (f"slip reached {1e3 * cause['slip_m']:.1f} mm {when} (lift {1e3 * cause['lift_m']:.0f} mm); "
                f"squeeze then {now['left']:.1f}/{now['right']:.1f} N, least {least['left']:.1f}/"
                f"{least['right']:.1f} N; lost contact: {', '.join(cause['lost']) or 'none'}")
    if cause["stage"] == "wc":
        bound_N, bound_Nm = cause["bounds"] or (float("nan"), float("nan"))
        squeeze, least = cause["squeeze_N"], cause["least_residual_Nm"]
        touching = ", ".join(cause["touching"]) or "none"
        return (f"at the timeout squeeze {squeeze['left']:.1f}/{squeeze['right']:.1f} N, residual "
                f"{cause['residual_N']:.2f} N (bound {bound_N:g}), {cause['residual_Nm']:.3f} N·m (bound "
                f"{bound_Nm:g}; with both hands pressing: least {least:.3f}, median "
                f"{cause['median_residual_Nm']:.3f}, above the bound {100 * cause['above_bound']:.0f} % "
                f"of the time); closed at most {cause['longest_closed_s']:.2f} s running; touching: "
                f"{touching}")
    return json.dumps(cause)


s = data["summary"]
rows = [f"| {p['x']:.3f} | {p['y']:+.3f} | {p['yaw']:+.3f} | {p['stage']} | {p['reason']} | "
        f"{cause_text(p.get('cause'))} |" for p in results if not p["held"]]
low, high = s["ci95"]
(out / "grasp_map.md").write_text(
    f"{s['held']}/{s['trials']} held ({100 * s['rate']:.1f} %; 95 % Clopper–Pearson interval "
    f"{100 * low:.1f}–{100 * high:.1f} %) of the {s['trials']} measured of {len(poses)} {source}; "
    f"failures by stage {s['failures_by_stage']}; largest slip of a held trial "
    f"{1e3 * s['max_held_slip_m']:.1f} mm; least squeeze under φ_cg of a held trial "
    f"{s['least_held_squeeze_N']:.1f} N ({s['held_below_squeeze_floor']} held trials below "
    f"{s['squeeze_floor_N']:.1f} N); median {s['median_cpu_s']:.1f} CPU s, {s['median_wall_s']:.1f} "
    f"wall s a trial; plant: {plant['time_step'] * 1e3:g} ms step, "
    f"{plant['discrete_contact_approximation']}, {plant['contact_model']}.\n\n"
    "| x (m) | y (m) | yaw (rad) | stage | reason | measured cause |\n"
    "|---|---|---|---|---|---|\n" + "".join(r + "\n" for r in rows))
print(f"{s['held']}/{s['trials']} held of {len(poses)} {source} (95 % CI {100 * s['ci95'][0]:.1f}-"
      f"{100 * s['ci95'][1]:.1f} %); median {s['median_cpu_s']:.1f} CPU s, {s['median_wall_s']:.1f} wall s "
      f"a trial; wrote {out / 'grasp_map.png'}")
for p in results:
    if not p["held"]:
        print(f"  x {p['x']:.3f} y {p['y']:+.3f} yaw {p['yaw']:+.3f}: [{p['stage']}] {p['reason']}")
        if "cause" in p:
            print(f"    measured: {json.dumps(p['cause'])}")
