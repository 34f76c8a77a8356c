"""Write docs/grasp_map.md from the grasp-map runs under docs/grasp_map/ (their grasp_map.json and
grasp_map.md, written by scripts/measure_grasp_map.py --report): every number on the page is read
from those files.

    .venv/bin/python scripts/write_grasp_map_page.py [--out docs/grasp_map.md]
"""

import argparse
import json
import math
import sys
from pathlib import Path
from statistics import median

from dexter_drake.control.primitives.wrench_closure import WrenchClosureParameters
from dexter_drake.experiments.workspace import SQUEEZE_KEPT
from dexter_drake.phases.grasp import CG_RAMP_S, LIFT_MIN, SLIP_MAX

DOCS = Path(__file__).resolve().parent.parent / "docs"
# (folder under docs/grasp_map, heading, the target: held at least K of N, or None)
RUNS = (
    ("given", "The poses issue 27 names, measured again", None),
    ("seed2718", "Random poses of a fresh seed (2718)", (398, 400)),
    ("seed2026", "The 200 random poses of seed 2026", (199, 200)),
    ("3b932fa", "Before: the 200 poses of seed 2026 measured at 3b932fa", None),
)
COMMANDS = {
    "seed2718": "--random 400 --seed 2718 --jobs 1",
    "seed2026": "--random 200 --seed 2026 --jobs 1",
}

parser = argparse.ArgumentParser()
parser.add_argument("--out", default=str(DOCS / "grasp_map.md"))
args = parser.parse_args()


def target_text(summary: dict, drawn: int, target) -> str:
    if target is None:
        return ""
    need, of = target
    held, n = summary["held"], summary["trials"]
    failed = n - held
    if n >= of:
        verdict = "met" if held >= need else "not met"
        return f"**Target ≥ {need} of {of} held: {verdict}** ({held} of {n})."
    if of - failed < need:
        return f"**Target ≥ {need} of {of} held: not met** ({failed} failed of the {n} measured so far)."
    return (f"**Target ≥ {need} of {of} held: open** — {n} of {of} measured so far, {failed} failed "
            f"(at most {of - failed} of {of} can still be held).")


def run_section(folder: str, heading: str, target) -> list[str]:
    run = DOCS / "grasp_map" / folder
    data_path = run / "grasp_map.json"
    if not data_path.exists():
        return [f"## {heading}", "", f"Not measured yet (no {data_path.relative_to(DOCS)}).", ""]
    data = json.loads(data_path.read_text())
    s, drawn = data["summary"], data["drawn"]
    low, high = s["ci95"]
    lines = [f"## {heading}: {s['held']} of {s['trials']} held", ""]
    command = COMMANDS.get(folder) or (" \\\n    ".join(
        f"--pose {p['x']!r} {p['y']!r} {p['yaw']!r}" for p in data["poses"]) + " --jobs 1")
    lines += ["```", f"python scripts/measure_grasp_map.py {command}",
              f"python scripts/measure_grasp_map.py {command.split(' --jobs')[0]} --report --causes",
              "```", ""] if folder != "3b932fa" else []
    plant = data.get("plant")
    plant_text = (f"plant {plant['time_step'] * 1e3:g} ms, {plant['discrete_contact_approximation']}, "
                  f"{plant['contact_model']}" if plant else "plant: the default of the time (2 ms, sap, "
                  "hydroelastic_with_fallback)")
    lines.append(f"- **Held**: {s['held']}/{s['trials']} ({100 * s['rate']:.1f} %; exact 95 % interval "
                 f"{100 * low:.1f}–{100 * high:.1f} %), {s['trials']} measured of {drawn} poses; "
                 f"failures by stage "
                 f"{s['failures_by_stage'] or 'none'}; {plant_text}.")
    least = s.get("least_held_squeeze_N")
    if least is not None and math.isfinite(least):
        lines.append(f"- **The squeeze under φ_cg**: least of a held trial {least:.1f} N; "
                     f"{s['held_below_squeeze_floor']} held trial(s) below {s['squeeze_floor_N']:.1f} N "
                     f"({100 * SQUEEZE_KEPT:.0f} % of the target).")
    elif "least_held_squeeze_N" not in s:
        squeezes = [p["min_squeeze_N"] for p in data["poses"]
                    if p["held"] and p.get("min_squeeze_N") is not None]
        floor = SQUEEZE_KEPT * WrenchClosureParameters().squeeze_target
        if squeezes:
            lines.append(f"- **The squeeze under φ_cg**: least of a held trial {min(squeezes):.1f} N; "
                         f"{sum(q < floor for q in squeezes)} held trial(s) below {floor:.1f} N.")
    lines.append(f"- **Slip**: largest of a held trial {1e3 * s['max_held_slip_m']:.1f} mm; median "
                 f"{s['median_cpu_s']:.1f} CPU s a trial.")
    text = target_text(s, drawn, target)
    if text:
        lines += ["", text]
    lines += ["", f"![The poses of this run, held and failed, and each trial's slip]"
              f"(grasp_map/{folder}/grasp_map.png)", ""]
    if folder == "given":
        lines += ["The two φ_wc non-closures and the φ_cg slip of the 3b932fa map (below, in full "
                  "precision), "
                  "and the Fig. 5 seed slip at the pose issue 27 gives (x 0.6025, y −0.0069, yaw 0.0008, "
                  "rounded as the issue gives it).", "",
                  "| x (m) | y (m) | yaw (rad) | held | least squeeze under φ_cg (N) | slip (mm) "
                  "| reason |",
                  "|---|---|---|---|---|---|---|"]
        for p in data["poses"]:
            held = "yes" if p["held"] else "no"
            lines.append(f"| {p['x']:.4f} | {p['y']:+.4f} | {p['yaw']:+.4f} | {held} | "
                         f"{p['min_squeeze_N']:.1f} | {1e3 * p['max_slip_m']:.1f} | {p['reason'] or '—'} |")
        lines.append("")
    table = [line for line in (run / "grasp_map.md").read_text().splitlines() if line.startswith("|")]
    if len(table) > 2:
        lines += ["Each failure, with its measured cause (the run's [grasp_map.md]"
                  f"(grasp_map/{folder}/grasp_map.md)):", "", *table, ""]
    elif folder != "given":
        lines += ["No failure.", ""]
    return lines


page = [
    "# The grasp at seeded random poses: the grasp map",
    "",
    "<!-- Generated by scripts/write_grasp_map_page.py from docs/grasp_map/*/grasp_map.json; "
    "do not edit. -->",
    "",
    "How often does Dexter's grasp hold across the stated workspace? Each run below measures one grasp",
    "trial per pose (`experiments.workspace.measure_workspace`): the true box pose, the reach R1, φ_wc",
    "until wrench closure has held 0.3 s (4 s at most), then 2 s of φ_cg = φ_R2 ◁ φ_wc. **Held** means",
    f"lifted at least {1e3 * LIFT_MIN:.0f} mm, both hands pressing, and the box moved less than "
    f"{1e3 * SLIP_MAX:.0f} mm in either",
    "palm since the grasp closed (`phases.grasp.hold_failure`). Random poses are drawn in turn from",
    "`dexter.workspace.WORKSPACE` by one generator seeded with the run's seed (a shorter run measures the",
    "first poses of a longer one); every result is appended to the run's `grasp_map.partial.jsonl` as it",
    "finishes and a second run resumes; `--causes` runs each failure again with the contact results read",
    "(`experiments.grasp_contacts`). The interval is the exact (Clopper–Pearson) 95 % interval.",
    "",
    "Since issue 27 (each mechanism measured at the poses below, `phases.grasp` and",
    "`control.primitives.wrench_closure` say why):",
    "",
    "- **φ_cg keeps the squeeze.** The station's first-order lag on the command (τ = 50 ms) applied",
    "  commands made for the Jacobians of the last ~τ, which left φ_wc's nullspace while the arms moved:",
    "  the palms' gap opened during the lift, the squeeze fell to about half its target and the box slid",
    "  on one bar per hand. The grasp station now passes the command through unfiltered, and the switch",
    f"  to φ_cg ramps φ_cg's command in from φ_wc's over {CG_RAMP_S:g} s (`LawSwitch`; both meet φ_wc's",
    "  rows, so every blend does).",
    "- **φ_wc's moment bound is what friction resists**: the residual moment ρ_m of the normal forces",
    "  is carried by a couple of friction forces ρ_m/d at the two hands, on top of half the box's",
    "  weight m·g each; closure needs the more loaded hand's friction within μ·F_min/s, which gives",
    "  ρ_m ≤ d·(μ·F_min/s − m·g/2) for a couple along the weight and more for one across it (d the",
    "  distance between the hands' contact centroids along the squeeze, μ the pads' and the box's",
    "  combined Coulomb coefficient, F_min the lesser squeeze, s = "
    f"{WrenchClosureParameters().friction_safety:g}, `friction_safety`),",
    "  instead of a fixed 0.6 N·m: a full squeeze with a small residual closes; a grasp whose squeeze",
    "  cannot carry the weight and the moment does not, and its reason gives both numbers.",
    "",
]


def paired_section(before: str, after: str) -> list[str]:
    """The poses both runs measured, before and after: held, slip and least squeeze side by side."""
    def rows(folder):
        path = DOCS / "grasp_map" / folder / "grasp_map.partial.jsonl"
        lines = path.read_text().splitlines() if path.exists() else []
        return {(r["x"], r["y"], r["yaw"]): r for r in map(json.loads, filter(None, lines))}
    old, new = rows(before), rows(after)
    both = [k for k in new if k in old]
    if not both:
        return []

    def stats(table):
        held = [table[k] for k in both if table[k]["held"]]
        slip = sorted(r["max_slip_m"] for r in held)
        squeeze = sorted(r["min_squeeze_N"] for r in held)
        floor = SQUEEZE_KEPT * WrenchClosureParameters().squeeze_target
        return (f"{len(held)}/{len(both)} | {1e3 * median(slip):.2f} / {1e3 * slip[-1]:.2f} | "
                f"{median(squeeze):.1f} / {squeeze[0]:.1f} | {sum(q < floor for q in squeeze)}")
    return [f"## The same {len(both)} poses of seed 2026, before and after", "",
            "| run | held | slip of a held trial, median / largest (mm) | least squeeze under φ_cg of a "
            "held trial, median / least (N) | held trials below 70 % of the target |",
            "|---|---|---|---|---|",
            f"| {before} | {stats(old)} |", f"| {after} (this code) | {stats(new)} |", ""]


FIG5 = DOCS / "fig5_seeds"
FIG5_SEEDS = tuple(range(3101, 3111))  # `fig5 --trials 6 --seed S --jobs 1 --out docs/fig5_seeds/seedS`
FIG5_KEEP = ("seed", "box_xy_yaw", "held", "reason", "max_slip_m", "min_squeeze_N", "residual_Nm", "lift_m")


def fig5_section() -> list[str]:
    """Fig. 5 on fresh seeds: each run's fig5.json (not committed: its time series are 1.3 MB a seed)
    condensed into docs/fig5_seeds/summary.json (committed), which the section is written from."""
    summary_path = FIG5 / "summary.json"
    runs = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    for seed in FIG5_SEEDS:
        path = FIG5 / f"seed{seed}" / "fig5.json"
        if path.exists():
            d = json.loads(path.read_text())
            runs[str(seed)] = {"cg_duration_s": d["cg_duration_s"], "all_held": d["all_held"],
                               "all_monotonic": d["all_monotonic"], "all_higher": d["all_higher"],
                               "largest_decrease": max(c["largest_decrease"] for c in d["claims"]),
                               "trials": [{k: t[k] for k in FIG5_KEEP} for t in d["trials"]]}
    if not runs:
        return []
    FIG5.mkdir(exist_ok=True)
    summary_path.write_text(json.dumps(runs, indent=1) + "\n")
    trials = [t for r in runs.values() for t in r["trials"]]
    held = [t for t in trials if t["held"]]
    lines = [f"## Fig. 5 on fresh seeds: {len(held)} of {len(trials)} held, {len(runs)} of "
             f"{len(FIG5_SEEDS)} seeds run", "",
             "```", "dexter-drake fig5 --trials 6 --seed S --jobs 1 --out docs/fig5_seeds/seedS   "
             f"# S = {FIG5_SEEDS[0]} … {FIG5_SEEDS[-1]}", "```", "",
             "| seed | held | κ_m never decreases after settling (largest decrease) | ends higher | "
             "largest slip (mm) | least squeeze under φ_cg (N) |", "|---|---|---|---|---|---|"]
    for seed, r in sorted(runs.items()):
        n_held = sum(t["held"] for t in r["trials"])
        lines.append(f"| {seed} | {n_held}/{len(r['trials'])} | {'yes' if r['all_monotonic'] else 'no'} "
                     f"({r['largest_decrease']:.1e}) | {'yes' if r['all_higher'] else 'no'} | "
                     f"{1e3 * max(t['max_slip_m'] for t in r['trials']):.2f} | "
                     f"{min(t['min_squeeze_N'] for t in r['trials']):.1f} |")
    return [*lines, ""]


for folder, heading, target in RUNS:
    page += run_section(folder, heading, target)
    if folder == "seed2026":
        page += paired_section("3b932fa", "seed2026")
page += fig5_section()
Path(args.out).write_text("\n".join(page).rstrip() + "\n")
print(f"wrote {args.out}", file=sys.stderr)
