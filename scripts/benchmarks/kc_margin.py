"""How much φ_kc raises κ_m under the default law: `rom <| kc <| pos` beside `pos` alone.

For each robot, seeded reachable position targets (an end frame's position at a random
configuration in the middle 60 % of the joints' ranges), reached from mid-range with both laws;
prints the ratio of their final κ_m (median, min, max over the problems), whether both converged,
and how the law's run ends: the largest ‖q̇‖ over its last second (rad/s) and the smallest
step-to-step cosine of q̇ there (−1: the command reverses every tick).

    python scripts/benchmarks/kc_margin.py [--robots ur5 xarm7 kinova] [--problems 5] [--law LAW]
"""

from __future__ import annotations

import argparse
import logging

import numpy as np
from pydrake.geometry import SceneGraph

from dexter_drake.control.loop import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.robots.loading import example_robot_data_dir, load_robot

# Robot: (path under example-robot-data, end frame).
ROBOTS = {
    "ur5": ("robots/ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("robots/panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "xarm7": ("robots/xarm_description/urdf/xarm7.urdf", "link_eef"),
    "kinova": ("robots/kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "z1": ("robots/z1_description/urdf/z1.urdf", "link06"),
}


def load(name: str):
    root = example_robot_data_dir()
    path, frame = ROBOTS[name]
    return load_robot(root / path, {"example-robot-data": root}, SceneGraph()), frame


def targets(name: str, count: int, seed: int) -> list[ReachTask]:
    robot, frame = load(name)
    plant = robot.plant
    reach = build_reach(robot, [ReachTask(frame, (0.3, 0.0, 0.3))], law="pos")
    joints = reach.joints
    lo, hi = joints.lower_limits(), joints.upper_limits()
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    rng = np.random.default_rng(seed)
    context = plant.CreateDefaultContext()
    out = []
    for _ in range(count):
        q = plant.GetPositions(context)
        mid, half = (lo + hi) / 2, 0.3 * (hi - lo)
        q[joints.q] = rng.uniform(mid - half, mid + half)
        plant.SetPositions(context, q)
        p_WF = plant.GetFrameByName(frame).CalcPoseInWorld(context).translation()
        out.append(ReachTask(frame, tuple(p_WF)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["ur5", "xarm7", "kinova"])
    parser.add_argument("--problems", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--law", default="rom <| kc <| pos")
    parser.add_argument("--duration", type=float, default=6.0)
    args = parser.parse_args()
    logging.getLogger("drake").setLevel(logging.ERROR)
    print(f"law '{args.law}' beside 'pos'; {args.problems} problems per robot, seed {args.seed}")
    for name in args.robots:
        ratios, converged, speeds, cosines = [], 0, [], []
        for task in targets(name, args.problems, args.seed):
            config = ReachConfig(duration=args.duration)
            runs = []
            for law in (args.law, "pos"):
                reach = build_reach(load(name)[0], [task], law=law, config=config)
                runs.append(run_reach(reach))
                runs[-1]["q_dot"] = reach.velocity_logger.FindLog(reach.context).data()
            ratios.append(runs[0]["mom"][-1] / runs[1]["mom"][-1])
            converged += runs[0]["converged"] and runs[1]["converged"]
            last = int(round(1.0 / config.period))
            speed = np.array(runs[0]["joint_speed"][-last:])
            speeds.append(speed.max())
            cosines.append(step_cosine(runs[0]["q_dot"][:, -last:]))
        print(f"{name:7s} κ_m(law)/κ_m(pos) median {np.median(ratios):.4f}  min {np.min(ratios):.4f}"
              f"  max {np.max(ratios):.4f}  both converged {converged}/{len(ratios)}"
              f"  last second: max ‖q̇‖ {np.max(speeds):.4f} rad/s, min cos {np.min(cosines):.3f}")


def step_cosine(q_dot: np.ndarray) -> float:
    """The smallest cosine between consecutive velocity commands (columns), 1 where q̇ ≈ 0."""
    a, b = q_dot[:, :-1], q_dot[:, 1:]
    norms = np.linalg.norm(a, axis=0) * np.linalg.norm(b, axis=0)
    moving = norms > 1e-12
    return float(np.min(np.sum(a * b, axis=0)[moving] / norms[moving])) if moving.any() else 1.0


if __name__ == "__main__":
    main()
