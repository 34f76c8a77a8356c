"""Measure grasp trials under each plant and loop setting, side by side, resumably; write the table.

    .venv/bin/python scripts/measure_plant_settings.py --poses screen --settings 2ms-sap 4ms-sap 5ms-sap
    .venv/bin/python scripts/measure_plant_settings.py --poses 200 --settings 5ms-sap
    .venv/bin/python scripts/measure_plant_settings.py --report

The poses are the grasp map's (docs/grasp_map.md): `random_poses(200, --seed)`. `--poses screen`
takes a subset of them, the first 16 and the seven the grasp map found hardest (its three failures
and its four largest slips among the held); `--poses N` the first N. Each trial
(`experiments.plant_settings.measure_setting`) appends one JSON row to OUT/rows.jsonl as it
finishes; a run skips the (setting, pose) pairs already there, so a stopped run resumes and a
setting's screen rows count toward its 200. `--report` (and every run's end) writes OUT/summary.json
and OUT/plant_settings.md, a table per pose set from what rows.jsonl holds, beside the grasp map's
2 ms result of 3b932fa (docs/grasp_map/3b932fa/grasp_map.partial.jsonl) for the same poses, and puts the
same tables into --page between its two markers (the text around them is the page's own).
"""

import argparse
import json
import sys
from pathlib import Path

from dexter_drake.dexter.workspace import random_poses
from dexter_drake.experiments.plant_settings import BASELINE, SETTINGS, measure_setting, summarize_setting

# The grasp map's three failures (indices 10, 98, 145 of seed 2026's draws) and its four largest
# slips among the held (148, 24, 168, 65: 3.4-3.8 mm), beside the first 16 draws.
HARD = (10, 98, 145, 148, 24, 168, 65)
SCREEN = tuple(range(16)) + tuple(i for i in HARD if i >= 16)

parser = argparse.ArgumentParser()
parser.add_argument("--poses", default="screen", help="'screen' or how many of the seed's draws")
parser.add_argument("--seed", type=int, default=2026)
parser.add_argument("--settings", nargs="+", default=[BASELINE], choices=sorted(SETTINGS))
parser.add_argument("--cg-duration", type=float, default=2.0)
parser.add_argument("--out", default="docs/plant_settings")
parser.add_argument("--grasp-map", default="docs/grasp_map/3b932fa/grasp_map.partial.jsonl",
                    help="3b932fa's rows at the same poses (2 ms), for the table's first row")
parser.add_argument("--report", action="store_true", help="only write the report")
parser.add_argument("--page", default="docs/plant_settings.md",
                    help="the page whose tables (between its two markers) are rewritten")
args = parser.parse_args()
drawn = random_poses(200, args.seed)
if args.poses == "screen":
    poses = [drawn[i] for i in SCREEN]
elif args.poses.isdigit() and 1 <= int(args.poses) <= 200:
    poses = drawn[:int(args.poses)]
else:
    print(f"error: --poses must be 'screen' or a count from 1 to 200, not {args.poses!r}", file=sys.stderr)
    sys.exit(2)
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)
rows_path = out / "rows.jsonl"


def load(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] \
        if path.exists() else []


def key(row: dict) -> tuple:
    return row["setting"], row["x"], row["y"], row["yaw"], row.get("cg_duration_s", 2.0)


if not args.report:
    done = {key(r) for r in load(rows_path)}
    todo = [(name, p) for name in args.settings for p in poses
            if (name, *p, args.cg_duration) not in done]
    print(f"{len(args.settings) * len(poses) - len(todo)} of {len(args.settings) * len(poses)} "
          f"trials already measured; {len(todo)} to go", flush=True)
    for k, (name, (x, y, yaw)) in enumerate(todo):
        row = measure_setting(SETTINGS[name], x, y, yaw, cg_duration=args.cg_duration)
        row["cg_duration_s"] = args.cg_duration
        with open(rows_path, "a") as f:
            f.write(json.dumps(row) + "\n")
        print(f"[{k + 1}/{len(todo)}] {name} x {x:.3f} y {y:+.3f} yaw {yaw:+.3f}: "
              f"{'held' if row['held'] else row['reason']}, slip {1e3 * row['max_slip_m']:.2f} mm, "
              f"{row['cpu_s']:.1f} CPU s", flush=True)

rows = load(rows_path)
reference = {(r["x"], r["y"], r["yaw"]): r for r in load(Path(args.grasp_map))}
index = {p: i for i, p in enumerate(drawn)}
pose_sets = {"screen": [drawn[i] for i in SCREEN], "200": drawn}
summary = {"seed": args.seed, "screen_indices": list(SCREEN), "settings": {}, "tables": {}}
lines = []
for set_name, set_poses in pose_sets.items():
    wanted = set(set_poses)
    by_setting: dict[str, list[dict]] = {}
    for r in rows:
        if (r["x"], r["y"], r["yaw"]) in wanted and r.get("cg_duration_s", 2.0) == args.cg_duration:
            by_setting.setdefault(r["setting"], []).append(r)
    baseline = {(r["x"], r["y"], r["yaw"]): r for r in by_setting.get(BASELINE, [])}
    table = {}
    grasp_map = [reference[p] for p in set_poses if p in reference]
    if grasp_map:
        s = summarize_setting([dict(r, kappa_start=0.0, kappa_end=0.0, kappa_series=[]) for r in grasp_map])
        table["3b932fa grasp map (2 ms)"] = s
    for name in SETTINGS:  # the 200's table: the settings measured beyond the screen
        if name in by_setting and (set_name == "screen" or len(by_setting[name]) > len(SCREEN)):
            table[name] = summarize_setting(by_setting[name], baseline if name != BASELINE else None)
    summary["tables"][set_name] = table
    if not by_setting:
        continue
    title = ("the screen: " + str(len(set_poses)) + " poses (indices " + ", ".join(map(str, SCREEN)) + ")"
             if set_name == "screen" else f"the 200 poses of seed {args.seed}")
    lines += [f"### {title}", "",
              "| setting | trials | held | 95 % interval | median slip mm | largest held slip mm | "
              "κ_m ascent / 2 ms | max \\|Δκ_m\\| | closure shift s | median CPU s a trial |",
              "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
    for name, s in table.items():
        low, high = s["ci95"]
        lines.append(f"| {name} | {s['trials']} | {s['held']} | {100 * low:.1f}–{100 * high:.1f} % | "
                     f"{s['median_slip_mm']:.2f} | {s['max_held_slip_mm']:.2f} | {s['ascent_ratio']:.2f} | "
                     f"{s['max_kappa_diff']:.1e} | {s['closure_shift_s']:.3f} | {s['median_cpu_s']:.1f} |")
    lines.append("")
    failed = [r for name in table if name in by_setting for r in by_setting[name] if not r["held"]]
    for r in sorted(failed, key=lambda r: (r["setting"], index.get((r["x"], r["y"], r["yaw"]), -1))):
        lines.append(f"- {r['setting']}, pose {index.get((r['x'], r['y'], r['yaw']))} "
                     f"(x {r['x']:.3f}, y {r['y']:+.3f}, yaw {r['yaw']:+.3f}): [{r['stage']}] {r['reason']}")
    lines.append("")
summary["settings"] = {name: s.to_dict() for name, s in SETTINGS.items()}
(out / "summary.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
(out / "plant_settings.md").write_text("\n".join(lines))
page = Path(args.page)
START, END = "<!-- tables: scripts/measure_plant_settings.py -->", "<!-- /tables -->"
if page.exists() and START in page.read_text() and END in page.read_text():
    text = page.read_text()
    head, rest = text.split(START, 1)
    page.write_text(head + START + "\n" + "\n".join(lines) + "\n" + END + rest.split(END, 1)[1])
print("\n".join(lines))
