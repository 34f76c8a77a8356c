"""This tree's speed beside another commit's, in one run: grasp trials and `inspect`, in CPU time.

    git worktree add --detach ../base 3b932fa
    PYTHONPATH=. python scripts/benchmarks/versus.py --base ../base [--poses 6] [--inspects 2]
        [--out docs/versus.json]

Each tree runs in subprocesses of its own (PYTHONPATH = the tree, cwd = the tree), taking turns
(base, this tree, base, …) so that the machine's load falls on both alike:

- **grasp trials**: the first `--poses` poses of the grasp map (`random_poses(200, 2026)`), one
  worker process per tree, the two taking turns pose by pose, each running its trial as the grasp
  map does (`experiments.workspace`'s job: the
  diagram's build, the reach R1, φ_wc, 2 s of φ_cg, at that tree's default plant and loop
  settings); per trial its CPU s, whether it held, and the grasp phase's and φ_cg's simulated s
  per CPU s;
- **`inspect --seed 0 --no-playback`**, warm (its measurements cached: one untimed run first
  per tree), `--inspects` times per tree: wall s and the child's CPU s (user + system).

With `--first`, this tree's `inspect` also runs once as the first run after an install: an empty
cache folder of its own (`DEXTER_DRAKE_CACHE_DIR`; numba's kernels compiled, ρ* and the eyes'
calibration read from what the package ships or measured).

Prints medians and ratios (base / this tree) and the load, and writes them with every sample to
`--out` as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TRIALS = """
import json, sys, time
from dexter_drake.dexter.workspace import random_poses
from dexter_drake.phases.grasp import run_grasp_trial, scenario_for
poses = random_poses(200, 2026)
for line in sys.stdin:  # one pose index a line; one JSON row back for each
    x, y, yaw = poses[int(line)]
    cpu = time.process_time()
    t = run_grasp_trial(scenario_for(x, y, yaw), cg_duration=2.0)
    print(json.dumps({"cpu_s": time.process_time() - cpu, "held": t.held, "slip_mm": 1e3 * t.max_slip_m,
                      "grasp_sim_per_cpu": t.grasp_sim_s / t.grasp_cpu_s if t.grasp_cpu_s else None,
                      "cg_sim_per_cpu": t.cg_sim_s / t.cg_cpu_s if t.cg_cpu_s else None}), flush=True)
"""


def alternate_trials(trees: dict[str, Path], poses: int) -> dict[str, list[dict]]:
    """Grasp trials of the first `poses` poses, one worker process per tree, taking turns pose by
    pose (the first trial of each worker, which also pays the process's one-time set-up, is pose
    0 for both)."""
    workers = {name: subprocess.Popen([sys.executable, "-c", TRIALS], cwd=tree, text=True,
                                      env=dict(os.environ, PYTHONPATH=str(tree)),
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE)
               for name, tree in trees.items()}
    rows: dict[str, list[dict]] = {name: [] for name in trees}
    try:
        for k in range(poses):
            for name, worker in workers.items():
                worker.stdin.write(f"{k}\n")
                worker.stdin.flush()
                line = worker.stdout.readline()
                if not line:
                    raise SystemExit(f"error: the {name} tree's trial worker stopped at pose {k}")
                rows[name].append(json.loads(line))
    finally:
        for worker in workers.values():
            worker.stdin.close()
            worker.wait()
    return rows


def run_child(tree: Path, argv: list[str], **env_extra: str) -> tuple[str, float, float]:
    """(stdout, wall s, CPU s of the child) of `python argv` in `tree` (`env_extra` set)."""
    env = dict(os.environ, PYTHONPATH=str(tree), **env_extra)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"error in {tree}: {' '.join(argv[:3])}: {done.stderr.strip()[-400:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return done.stdout, wall, cpu


def inspect_argv(out: str) -> list[str]:
    return ["-m", "dexter_drake.app.cli", "inspect", "--seed", "0", "--no-playback", "--out", out]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, type=Path, help="the other commit's work tree")
    parser.add_argument("--poses", type=int, default=6)
    parser.add_argument("--inspects", type=int, default=2, help="0: the grasp trials only")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--first", action="store_true", help="also this tree's first inspect")
    args = parser.parse_args()
    trees = {"base": args.base.resolve(), "this": Path(__file__).resolve().parents[2]}
    commits = {name: subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
                                    capture_output=True, text=True).stdout.strip()
               for name, tree in trees.items()}
    result = {"commits": commits, "load_start": os.getloadavg(), "trials": {}, "inspect": {}}
    result["trials"] = alternate_trials(trees, args.poses)
    with tempfile.TemporaryDirectory() as scratch:
        if args.first:
            _, wall, cpu = run_child(trees["this"], inspect_argv(str(Path(scratch) / "first")),
                                     DEXTER_DRAKE_CACHE_DIR=str(Path(scratch) / "empty_cache"))
            result["first_inspect"] = {"wall_s": wall, "cpu_s": cpu}
        for name, tree in trees.items():  # warm: each tree's measurements cached, untimed
            if args.inspects:
                run_child(tree, inspect_argv(str(Path(scratch) / name)))
        for _ in range(args.inspects):
            for name, tree in trees.items():
                _, wall, cpu = run_child(tree, inspect_argv(str(Path(scratch) / name)))
                result["inspect"].setdefault(name, []).append({"wall_s": wall, "cpu_s": cpu})
    result["load_end"] = os.getloadavg()

    def median(rows, key):
        values = [r[key] for r in rows if r.get(key) is not None]
        return statistics.median(values) if values else float("nan")
    summary = {}
    for name in trees:
        trials, inspects = result["trials"][name], result["inspect"].get(name, [])
        summary[name] = {"trial_cpu_s": median(trials, "cpu_s"), "held": sum(r["held"] for r in trials),
                         "trials": len(trials), "grasp_sim_per_cpu": median(trials, "grasp_sim_per_cpu"),
                         "cg_sim_per_cpu": median(trials, "cg_sim_per_cpu"),
                         "inspect_wall_s": median(inspects, "wall_s"),
                         "inspect_cpu_s": median(inspects, "cpu_s")}
    result["summary"] = summary
    b, t = summary["base"], summary["this"]
    print(f"base {commits['base']} beside this tree {commits['this']}; load "
          f"{result['load_start'][0]:.1f} at the start, {result['load_end'][0]:.1f} at the end")
    print(f"{'':34s} {'base':>9s} {'this':>9s} {'ratio':>7s}")
    for label, key, better in (("grasp trial, median CPU s", "trial_cpu_s", "lower"),
                               ("grasp phase, sim s per CPU s", "grasp_sim_per_cpu", "higher"),
                               ("φ_cg, sim s per CPU s", "cg_sim_per_cpu", "higher"),
                               ("inspect warm, median wall s", "inspect_wall_s", "lower"),
                               ("inspect warm, median CPU s", "inspect_cpu_s", "lower")):
        ratio = b[key] / t[key] if better == "lower" else t[key] / b[key]
        print(f"{label:34s} {b[key]:9.2f} {t[key]:9.2f} {ratio:6.2f}×")
    print(f"{'held':34s} {b['held']:>4d}/{b['trials']:<4d} {t['held']:>4d}/{t['trials']:<4d}")
    if "first_inspect" in result:
        first = result["first_inspect"]
        print(f"this tree's first inspect (empty cache): {first['wall_s']:.1f} s wall, "
              f"{first['cpu_s']:.1f} CPU s")
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
