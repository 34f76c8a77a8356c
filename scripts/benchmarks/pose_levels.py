"""Pose targets near the reach boundary: orientation as its own level, or in one 6-D level with
its rows in radians (L = 1 m/rad) or scaled to metres by a length L, all in the `reach` diagram.

The problems are those of ``scripts/benchmarks/reach.py --pose`` (the end frame's full pose at a
seeded configuration, 93–95 % of the arm's reach, start mid-range); each law runs for
--duration s at the reach command's defaults. Prints, per law, the converged problems
(position error < 1 mm and angle < 1 mrad at the end), the median final errors and κ_m.

    python scripts/benchmarks/pose_levels.py [--robot Panda] [--problems 10] [--seed 0] [--laws LAW ...]
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import numpy as np
from pydrake.math import RollPitchYaw

from dexter_drake.control.loop import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.robots.loading import load_robot

sys.path.insert(0, str(Path(__file__).parent))
from reach import ROBOTS, Arm  # noqa: E402  (the benchmark's problems, not a package)

LAWS = ("rom <| kc <| orient <| pos", "rom <| kc <| pose(length=1)", "rom <| kc <| pose(length=0.5)",
        "rom <| kc <| pose")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="Panda", choices=tuple(ROBOTS))
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--laws", nargs="+", default=list(LAWS), help="the laws to run")
    args = parser.parse_args()
    logging.getLogger("drake").setLevel(logging.ERROR)
    arm = Arm(args.robot, args.problems, args.seed, pose=True)
    frame = arm.frame.name()
    print(f"{args.robot}: {args.problems} pose targets at 93-95 % of the reach ({arm.reach:.3f} m), "
          f"seed {args.seed}, {args.duration:g} s at 10 ms")
    print("| law | converged | median error (mm) | median angle (mrad) | median final κ_m |")
    print("|---|---|---|---|---|")
    for law in args.laws:
        results = []
        for problem in arm.problems:
            task = ReachTask(frame, tuple(problem.target), tuple(RollPitchYaw(problem.rotation).vector()))
            reach = build_reach(load_robot(arm.path, arm.packages), [task], law=law,
                                joints=arm.joints.names, config=ReachConfig(duration=args.duration))
            results.append(run_reach(reach))
        errors = [r["tasks"][0]["error_m"] for r in results]
        angles = [r["tasks"][0]["error_rad"] for r in results]
        print(f"| `{law}` | {sum(r['converged'] for r in results)}/{len(results)} "
              f"| {1e3 * np.median(errors):.3g} | {1e3 * np.median(angles):.3g} "
              f"| {np.median([r['mom'][-1] for r in results]):.4f} |")


if __name__ == "__main__":
    main()
