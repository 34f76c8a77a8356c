"""The same seeded reach problems solved by strict priority, by pink 4.4 and by Drake's DiffIK.

    pip install -e ".[robots,bench]"        # example-robot-data; pin-pink 4.4 and daqp (optional)
    python scripts/benchmarks/reach.py [--problems 10] [--seed 0] [--max-steps 1000]

Problems (per robot, seeded): Franka Panda (7 arm joints, fingers held), UR5 (6), Baxter's left
arm (7; the rest held). Position only, orientation free; start at the middle of each joint's
range; target = the end frame's position at a random configuration inside the middle 60 % of each
joint's range; Euler steps of dt = 10 ms; converged when the error is below 0.1 mm, else stopped
at --max-steps. Ours and DiffIK are asked for the same task rate, v = k_p (p_target − p),
k_p = 4/s (no Cartesian speed cap); pink's FrameTask keeps its default gain 1 (it asks to close
the error within one step, bounded by the velocity limits; with gain k_p·dt the posture task's
pull left it short of the target in 7 of 10 Panda problems at cost 0.01). All respect the
model's joint velocity and position limits:

- ours: φ_rom ◁ φ_kc ◁ φ_pos, each primitive's (J, e) on one shared plant context and
  `limit_clamped_solve` (strict priority, joints clamped at their limits) — the reach command's
  law without the diagram; and the same law in the `reach` diagram (µs per tick only);
- pink 4.4: FrameTask (position cost 1, orientation cost 0) + ManipulabilityTask
  (cost w = 0.01 and 0.1) + PostureTask (cost 1e-3, the mid-range posture), one weighted QP
  (daqp) per step, pinocchio's own limits;
- Drake DoDifferentialInverseKinematics: V_WE = [0; v] with flags [F F F T T T], nominal posture
  the mid-range, joint-centering gain 1/s, the same limits; it solves a QP with OSQP.

Columns: converged problems, median steps to convergence, median final error, median final κ_m
(sqrt(det(J Jᵀ)) of the 6 × n spatial Jacobian, measured by Drake for every solver), the minimum
joint-limit margin over all problems and steps, median µs per step. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)

from dexter_drake.control import (
    CommandedJoints,
    ManipulabilityController,
    PointTarget,
    PositionController,
    RangeOfMotionController,
)
from dexter_drake.control.conditioning import manipulability
from dexter_drake.control.joint_limits import limit_clamped_solve
from dexter_drake.control.kinematics import ChainKinematics
from dexter_drake.experiments.reach import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.robots.loading import example_robot, load_robot

DT = 0.01
KP = 4.0
TOLERANCE = 1e-4
ROBOTS = {  # name → (example robot, end frame, commanded joints)
    "Panda": ("panda", "panda_hand_tcp", [f"panda_joint{i}" for i in range(1, 8)]),
    "UR5": ("ur5", "tool0", ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                             "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]),
    "Baxter left": ("baxter", "left_gripper",
                    [f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]),
}


@dataclass
class Problem:
    q0: np.ndarray  # the plant's positions at the start (commanded joints mid-range)
    target: np.ndarray


@dataclass
class Outcome:
    converged: bool
    steps: int
    error: float
    kappa: float
    margin: float
    us_per_step: list[float] = field(default_factory=list)


class Arm:
    """A robot's kinematic plant, commanded joints and end frame, and the problems on it."""

    def __init__(self, label: str, problems: int, seed: int):
        name, frame, joint_names = ROBOTS[label]
        self.path, self.packages, _ = example_robot(name)
        self.robot = load_robot(self.path, self.packages)
        self.plant = self.robot.plant
        self.frame = self.plant.GetFrameByName(frame)
        self.joints = CommandedJoints.of(self.plant, joint_names)
        self.lo, self.hi = self.joints.lower_limits(), self.joints.upper_limits()
        self.v_max = self.joints.velocity_limits()
        self.mid = (self.lo + self.hi) / 2
        self.kin = ChainKinematics(self.plant, self.frame, self.joints.chain_to(self.frame)[0])
        self.context = self.plant.CreateDefaultContext()
        q_default = self.plant.GetPositions(self.context)
        rng = np.random.default_rng(seed)
        self.problems = []
        for _ in range(problems):
            q = q_default.copy()
            q[self.joints.q] = rng.uniform(self.mid - 0.3 * (self.hi - self.lo),
                                           self.mid + 0.3 * (self.hi - self.lo))
            self.plant.SetPositions(self.context, q)
            target = self.frame.CalcPoseInWorld(self.context).translation().copy()
            q[self.joints.q] = self.mid
            self.problems.append(Problem(q, target))

    def measure(self, q_c: np.ndarray, q_full: np.ndarray) -> tuple[float, float]:
        """(position error to the current problem's target, κ_m) at commanded positions q_c."""
        q = q_full.copy()
        q[self.joints.q] = q_c
        self.plant.SetPositions(self.context, q)
        return self.kin.point(self.context), manipulability(self.kin.jacobian(self.context))


def run(arm: Arm, problem: Problem, step, max_steps: int) -> Outcome:
    """Iterate `step(q_c) -> q_c` until converged or max_steps; time every step."""
    q_c = problem.q0[arm.joints.q].copy()
    margin, times = np.inf, []
    for k in range(max_steps + 1):
        if not np.isfinite(q_c).all():  # a solver's failure: reported as not converged
            return Outcome(False, k, float("nan"), float("nan"), margin, times)
        p, _ = arm.measure(q_c, problem.q0)
        error = float(np.linalg.norm(p - problem.target))
        margin = min(margin, float(np.min(np.minimum(q_c - arm.lo, arm.hi - q_c))))
        if error < TOLERANCE or k == max_steps:
            break
        start = time.perf_counter()
        q_c = step(q_c)
        times.append(1e6 * (time.perf_counter() - start))
    _, kappa = arm.measure(q_c, problem.q0)
    return Outcome(error < TOLERANCE, k, error, kappa, margin, times)


def ours(arm: Arm, problem: Problem):
    """φ_rom ◁ φ_kc ◁ φ_pos as a plain loop: tasks on one plant context, then the solve."""
    plant, joints = arm.plant, arm.joints
    pos = PositionController(plant, joints, [PointTarget(arm.frame)], kp=KP, max_speed=np.inf)
    pos.damping = ReachConfig.pos_damping
    levels = [pos, ManipulabilityController(plant, joints, [arm.frame]),
              RangeOfMotionController(plant, joints)]  # most superior first
    damping = [p.damping for p in levels]
    pos.set_references([RigidTransform(problem.target)])
    context, q = plant.CreateDefaultContext(), problem.q0.copy()

    def step(q_c):
        q[joints.q] = q_c
        plant.SetPositions(context, q)
        tasks = [(t.jacobian, t.error) for t in (p.compute_task(context) for p in levels)]
        v = limit_clamped_solve(tasks, q_c, arm.lo, arm.hi, DT, arm.v_max, damping).velocity
        return q_c + DT * v

    return step


def diffik(arm: Arm, problem: Problem):
    """Drake's DoDifferentialInverseKinematics, position only, nominal posture mid-range."""
    plant, joints = arm.plant, arm.joints
    nq, nv = plant.num_positions(), plant.num_velocities()
    params = DifferentialInverseKinematicsParameters(nq, nv)
    params.set_time_step(DT)
    params.set_end_effector_velocity_flag([False, False, False, True, True, True])
    nominal = problem.q0.copy()
    params.set_nominal_joint_position(nominal)
    params.set_joint_centering_gain(np.eye(nv))
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    v_lim = np.zeros(nv)  # the joints that are not commanded are held
    v_lim[joints.v] = arm.v_max
    lo, hi = np.where(np.isfinite(lo), lo, -1e3), np.where(np.isfinite(hi), hi, 1e3)
    params.set_joint_position_limits((lo, hi))
    params.set_joint_velocity_limits((-v_lim, v_lim))
    context, q = plant.CreateDefaultContext(), problem.q0.copy()
    W = plant.world_frame()

    def step(q_c):
        q[joints.q] = q_c
        plant.SetPositions(context, q)
        p = plant.CalcPointsPositions(context, arm.frame, np.zeros(3), W)[:, 0]
        V = np.concatenate([np.zeros(3), KP * (problem.target - p)])
        result = DoDifferentialInverseKinematics(plant, context, V, arm.frame, params)
        if result.joint_velocities is None:
            return q_c
        return q_c + DT * np.asarray(result.joint_velocities)[joints.v]

    return step


def pink_solver(arm: Arm, problem: Problem, weight: float):
    """pink 4.4: FrameTask + ManipulabilityTask(cost=weight) + PostureTask, weighted QP (daqp)."""
    import pink
    import pinocchio as pin
    from pink.tasks import FrameTask, ManipulabilityTask, PostureTask

    full = pin.buildModelFromUrdf(str(arm.path))
    keep = set(arm.joints.names)
    lock = [full.getJointId(n) for n in full.names[1:] if n not in keep]
    q_ref = pin.neutral(full)
    model = pin.buildReducedModel(full, lock, q_ref) if lock else full
    names = [model.names[i] for i in range(1, model.njoints)]
    order = [arm.joints.names.index(n) for n in names]  # pink's coordinates in our column order
    data = model.createData()
    frame_name = arm.frame.name()
    frame_task = FrameTask(frame_name, position_cost=1.0, orientation_cost=0.0)  # gain 1: pink's default
    manip = ManipulabilityTask(frame_name, model, cost=weight)
    posture = PostureTask(cost=1e-3)
    q_mid = np.empty(model.nq)
    q_mid[:] = arm.mid[order]
    posture.set_target(q_mid)
    tasks = [frame_task, manip, posture]

    def step(q_c):
        configuration = pink.Configuration(model, data, q_c[order])
        X = configuration.get_transform_frame_to_world(frame_name)
        frame_task.set_target(pin.SE3(X.rotation, problem.target))  # orientation free
        v = pink.solve_ik(configuration, tasks, DT, solver="daqp")
        q_new = pin.integrate(model, configuration.q, v * DT)
        out = np.empty_like(q_c)
        out[order] = q_new
        return out

    return step


def summarize(outcomes: list[Outcome]) -> dict:
    done = [o for o in outcomes if o.converged]
    times = [t for o in outcomes for t in o.us_per_step]
    med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
    finite = [o for o in outcomes if np.isfinite(o.error)]
    return {"converged": len(done), "of": len(outcomes), "failed": len(outcomes) - len(finite),
            "steps": med([o.steps for o in done]), "error_mm": 1e3 * med([o.error for o in finite]),
            "kappa": med([o.kappa for o in finite]),
            "margin": min(o.margin for o in outcomes), "us": med(times)}


def diagram_us_per_tick(arm: Arm, problem: Problem, steps: int) -> float:
    """µs per tick of the same law in the `reach` diagram (kinematic plant, no geometry)."""
    robot = load_robot(arm.path, arm.packages)
    config = ReachConfig(duration=steps * DT, period=DT, kp=KP, max_speed=np.inf)
    reach = build_reach(robot, [ReachTask(arm.frame.name(), tuple(problem.target))],
                        joints=arm.joints.names, config=config)
    return run_reach(reach)["us_per_tick"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=1000)
    args = parser.parse_args()
    try:
        import pink  # noqa: F401

        weights = (0.01, 0.1)
    except ImportError:
        weights = ()
        print("pink not installed (pip install pin-pink daqp): its rows are left out")
    rows = []
    for label in ROBOTS:
        arm = Arm(label, args.problems, args.seed)
        solvers = {"ours: rom ◁ kc ◁ pos (strict priority)": ours,
                   "Drake DiffIK (nominal posture, centering 1/s)": diffik}
        for w in weights:
            solvers[f"pink 4.4 (manipulability cost {w})"] = (
                lambda arm, problem, w=w: pink_solver(arm, problem, w))
        for name, make in solvers.items():
            outcomes = [run(arm, p, make(arm, p), args.max_steps) for p in arm.problems]
            rows.append((label, name, summarize(outcomes)))
            r = rows[-1][2]
            print(f"  {label:12s} {name:48s} {r['converged']}/{r['of']} converged, "
                  f"{r['us']:.0f} us/step", flush=True)
        rows.append((label, "ours, the reach diagram (µs per tick only)",
                     {"us": diagram_us_per_tick(arm, arm.problems[0], 200)}))
    print()
    print("| robot | solver | converged | steps (median) | final error mm (median) | final κ_m (median) "
          "| min limit margin rad | µs/step (median) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, name, r in rows:
        if "converged" not in r:
            print(f"| {label} | {name} | | | | | | {r['us']:.0f} |")
            continue
        failed = f" ({r['failed']} non-finite)" if r["failed"] else ""
        print(f"| {label} | {name} | {r['converged']}/{r['of']}{failed} | {r['steps']:.0f} "
              f"| {r['error_mm']:.4f} | {r['kappa']:.4f} | {r['margin']:.3f} | {r['us']:.0f} |")


if __name__ == "__main__":
    main()
