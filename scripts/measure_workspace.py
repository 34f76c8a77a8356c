"""Measure where Dexter grasps and lifts the box (experiments.workspace) and draw the map.

    .venv/bin/python scripts/measure_workspace.py --out docs/   # docs/workspace.png, workspace.json

A grid on and beyond the stated workspace's bounds (x 0.54-0.76 m, y -0.14-0.14 m, yaw +-0.35 rad), one
grasp trial per pose with 2 s of phi_cg, two worker processes.
"""

import argparse
import json
from pathlib import Path

from dexter_drake.app.plots import map_bounds, map_yaws, save_atomically, workspace_figure
from dexter_drake.dexter.workspace import out_of_reach_map, workspace_grid
from dexter_drake.experiments.workspace import measure_workspace

parser = argparse.ArgumentParser()
parser.add_argument("--out", default="docs")
parser.add_argument("--jobs", type=int, default=2)
parser.add_argument("--margin", type=int, default=32, help="how many poses beyond the bounds")
args = parser.parse_args()
# The stated bounds at both extreme yaws first, then a margin beyond them on every side.
stated = workspace_grid((0.58, 0.65, 0.72), (-0.10, 0.0, 0.10), (-0.35, 0.35))
margin = [p for p in workspace_grid((0.54, 0.58, 0.65, 0.72, 0.76), (-0.14, -0.10, 0.0, 0.10, 0.14),
                                    (-0.35, 0.35)) if p not in stated]
poses = stated + margin[: args.margin]
out = Path(args.out)
partial = out / "workspace.partial.jsonl"
partial.unlink(missing_ok=True)


def save(result):  # keep what is measured if the run is stopped
    with open(partial, "a") as f:
        f.write(json.dumps(result) + "\n")


data = measure_workspace(poses, jobs=args.jobs, on_pose=save)
(out / "workspace.json").write_text(json.dumps(data, indent=1) + "\n")
partial.unlink(missing_ok=True)
reach_maps = [out_of_reach_map(yaw, *map_bounds(data["workspace"]))
              for yaw in map_yaws(data["poses"], data["workspace"])]
save_atomically(workspace_figure(data, reach_maps), out / "workspace.png")
held = sum(p["held"] for p in data["poses"])
print(f"{held}/{len(poses)} held; wrote {out / 'workspace.png'}")
for p in data["poses"]:
    if not p["held"]:
        print(f"  x {p['x']:.3f} y {p['y']:+.3f} yaw {p['yaw']:+.2f}: {p['reason']}")
