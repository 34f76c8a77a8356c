"""The same seeded reach problems solved by strict priority, Drake's DiffIK, pink 4.4 and mink 1.3.

    pip install -e ".[robots,bench]"   # example-robot-data; pin-pink 4.4, mink 1.3, daqp (optional)
    python scripts/benchmarks/reach.py [--pose] [--problems 10] [--seed 0] [--max-steps 1000]
        [--peers examples|developers|both] [--json FILE] [--reuse-peers FILE]
    python scripts/benchmarks/reach.py --report docs/reach_benchmark   # the tables → docs/benchmarks.md

Problems (per robot, seeded): Franka Panda (7 arm joints, fingers held), UR5 (6), Baxter's left
arm (7; the rest held), UR10 (6). Seed 0 gives the developers' 10 problems per robot; another
seed held-out ones. Position only, orientation free; start at the middle of each joint's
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
  the mid-range, joint-centering gain 1/s, the same limits; it solves a QP with OSQP;
- mink 1.3: FrameTask (position cost 1, orientation cost 0, gain 1) + PostureTask (cost 1e-3,
  the mid-range posture), `mink.solve_ik` with daqp, ConfigurationLimit and VelocityLimit (the
  same velocity limits). mink 1.3 has no manipulability task. Its MuJoCo model is compiled by
  `mujoco.MjModel.from_xml_path` from a temporary copy of the same URDF with every <visual> and
  <collision> removed (kinematics only; no meshes to find), the joints that are not commanded
  made fixed at 0 (the plant's default there), and <mujoco><compiler fusestatic="false"/> so
  that the end frame's link stays a body; its end-frame pose matches Drake's to 1e-15 m.

--pose: pose targets (position and orientation). Target = the end frame's full pose X_WF at a
random configuration drawn uniformly from the middle 90 % of each joint's range and kept only if
the frame's origin lies between 93 % and 95 % of the arm's reach from the first commanded
joint's origin (the reach: the largest such distance over 20 000 seeded draws from the same
range), so every target is reachable and near the reach boundary. Ours runs
φ_rom ◁ φ_kc ◁ φ_orient[F] ◁ φ_pos[F] (φ_orient: ω = k_p θa, no turn-rate cap, `reach`'s
dampings: φ_pos 0.05 with the error-scaled λ = 1, φ_orient 1e-3); DiffIK a full 6-D
V_WE = [k_p θa; k_p (p_T − p)], flags all true; pink's and mink's FrameTasks position and
orientation cost 1 (gain 1). Converged: position error below 0.1 mm and orientation error below
1 mrad.

The peers run at two settings: their examples' (pink's and mink's FrameTask with lm_damping 1,
no posture task) and the developers' (below: a posture task, pink's manipulability task).

Columns: converged problems, median steps to convergence, median final error, median final κ_m
(sqrt(det(J Jᵀ)) of the 6 × n spatial Jacobian, measured by Drake for every solver), the minimum
joint-limit margin over all problems and steps, median CPU µs per step over the solver's own run
(each solver's own kinematics included), and the median CPU µs per step on the same states: along
ours' trajectory over the first 200 steps of 3 problems every solver steps from the same q, in a
rotating order, so that all meet the same load (`same_state_cost`). With --pose also the median
final orientation error (mrad). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DoDifferentialInverseKinematics,
)

from dexter_drake.control import (
    CommandedJoints,
    ManipulabilityController,
    OrientationController,
    PointTarget,
    PositionController,
    RangeOfMotionController,
)
from dexter_drake.control.composers import limit_clamped_solve
from dexter_drake.control.fields import ChainKinematics, manipulability
from dexter_drake.control.loop import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.control.primitives import orientation_error
from dexter_drake.robots.loading import example_robot, load_robot

DT = 0.01
KP = 4.0
TOLERANCE = 1e-4
TOLERANCE_RAD = 1e-3
REACH_FRACTION = (0.93, 0.95)  # --pose: targets at 93–95 % of the arm's reach
ROBOTS = {  # name → (example robot, end frame, commanded joints)
    "Panda": ("panda", "panda_hand_tcp", [f"panda_joint{i}" for i in range(1, 8)]),
    "UR5": ("ur5", "tool0", ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                             "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]),
    "Baxter left": ("baxter", "left_gripper",
                    [f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]),
    "UR10": ("ur10", "tool0", ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]),
}


@dataclass
class Problem:
    q0: np.ndarray  # the plant's positions at the start (commanded joints mid-range)
    target: np.ndarray
    rotation: RotationMatrix | None = None  # R_WT, --pose only


@dataclass
class Outcome:
    converged: bool
    steps: int
    error: float
    kappa: float
    margin: float
    angle: float = float("nan")  # final orientation error (rad), --pose only
    us_per_step: list[float] = field(default_factory=list)


class Arm:
    """A robot's kinematic plant, commanded joints and end frame, and the problems on it."""

    def __init__(self, label: str, problems: int, seed: int, pose: bool = False):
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
        self.reach = float("nan")
        if pose:
            self._pose_problems(problems, rng, q_default)
            return
        for _ in range(problems):
            q = q_default.copy()
            q[self.joints.q] = rng.uniform(self.mid - 0.3 * (self.hi - self.lo),
                                           self.mid + 0.3 * (self.hi - self.lo))
            self.plant.SetPositions(self.context, q)
            target = self.frame.CalcPoseInWorld(self.context).translation().copy()
            q[self.joints.q] = self.mid
            self.problems.append(Problem(q, target))

    def _pose_problems(self, problems: int, rng, q_default: np.ndarray) -> None:
        """Full poses at configurations in the middle 90 % of the ranges, 93–95 % of the reach."""
        first = self.plant.GetJointByName(self.joints.names[0])
        self.plant.SetPositions(self.context, q_default)
        shoulder = first.frame_on_parent().CalcPoseInWorld(self.context).translation().copy()
        half = 0.45 * (self.hi - self.lo)

        def draw():
            q = q_default.copy()
            q[self.joints.q] = rng.uniform(self.mid - half, self.mid + half)
            self.plant.SetPositions(self.context, q)
            X = self.frame.CalcPoseInWorld(self.context)
            return q, X, float(np.linalg.norm(X.translation() - shoulder))

        self.reach = max(draw()[2] for _ in range(20000))
        lo, hi = (f * self.reach for f in REACH_FRACTION)
        while len(self.problems) < problems:
            q, X, r = draw()
            if lo <= r <= hi:
                q[self.joints.q] = self.mid
                self.problems.append(Problem(q, X.translation().copy(), X.rotation()))

    def measure(self, q_c: np.ndarray, q_full: np.ndarray) -> tuple[RigidTransform, float]:
        """(X_WF, κ_m) at commanded positions q_c."""
        q = q_full.copy()
        q[self.joints.q] = q_c
        self.plant.SetPositions(self.context, q)
        X = self.frame.CalcPoseInWorld(self.context)
        return X, manipulability(self.kin.jacobian(self.context))


def run(arm: Arm, problem: Problem, step, max_steps: int) -> Outcome:
    """Iterate `step(q_c) -> q_c` until converged or max_steps; time every step."""
    q_c = problem.q0[arm.joints.q].copy()
    margin, times = np.inf, []
    angle = float("nan")
    for k in range(max_steps + 1):
        if not np.isfinite(q_c).all():  # a solver's failure: reported as not converged
            return Outcome(False, k, float("nan"), float("nan"), margin, float("nan"), times)
        X, kappa = arm.measure(q_c, problem.q0)
        error = float(np.linalg.norm(X.translation() - problem.target))
        if problem.rotation is not None:
            angle = float(np.linalg.norm(orientation_error(problem.rotation, X.rotation())))
        margin = min(margin, float(np.min(np.minimum(q_c - arm.lo, arm.hi - q_c))))
        converged = error < TOLERANCE and not angle >= TOLERANCE_RAD  # NaN angle: position only
        if converged or k == max_steps:
            break
        start = time.process_time()
        q_c = step(q_c)
        times.append(1e6 * (time.process_time() - start))
    return Outcome(converged, k, error, kappa, margin, angle, times)


def ours(arm: Arm, problem: Problem):
    """φ_rom ◁ φ_kc ◁ φ_pos (--pose: φ_rom ◁ φ_kc ◁ φ_orient[F] ◁ φ_pos[F]) as a plain loop: tasks
    on one plant context, then the solve."""
    plant, joints = arm.plant, arm.joints
    pos = PositionController(plant, joints, [PointTarget(arm.frame)], kp=KP, max_speed=np.inf)
    pos.damping = ReachConfig.pos_damping
    pos.lm_damping = ReachConfig.lm_damping / KP**2  # reach's φ_pos (`_reach_pos`)
    levels = [pos]  # most superior first
    if problem.rotation is not None:
        orient = OrientationController(plant, joints, arm.frame, gain=KP)
        orient.damping = ReachConfig.orient_damping
        orient.R_WT = problem.rotation
        levels.append(orient)
    levels += [ManipulabilityController(plant, joints, [arm.frame], gain=ReachConfig.kc_gain),
               RangeOfMotionController(plant, joints)]
    damping = [p.damping for p in levels]
    lm_damping = [p.lm_damping for p in levels]
    pos.set_references([RigidTransform(problem.target)])
    context, q = plant.CreateDefaultContext(), problem.q0.copy()

    def step(q_c):
        q[joints.q] = q_c
        plant.SetPositions(context, q)
        tasks = [(t.jacobian, t.error) for t in (p.compute_task(context) for p in levels)]
        v = limit_clamped_solve(tasks, q_c, arm.lo, arm.hi, DT, arm.v_max, damping,
                                lm_damping=lm_damping).velocity
        return q_c + DT * v

    return step


def diffik(arm: Arm, problem: Problem):
    """Drake's DoDifferentialInverseKinematics (position only, or the full pose with --pose),
    nominal posture mid-range."""
    plant, joints = arm.plant, arm.joints
    nq, nv = plant.num_positions(), plant.num_velocities()
    params = DifferentialInverseKinematicsParameters(nq, nv)
    params.set_time_step(DT)
    oriented = problem.rotation is not None
    params.set_end_effector_velocity_flag([oriented] * 3 + [True] * 3)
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
        X = plant.CalcRelativeTransform(context, W, arm.frame)
        w = KP * orientation_error(problem.rotation, X.rotation()) if oriented else np.zeros(3)
        V = np.concatenate([w, KP * (problem.target - X.translation())])
        result = DoDifferentialInverseKinematics(plant, context, V, arm.frame, params)
        if result.joint_velocities is None:
            return q_c
        return q_c + DT * np.asarray(result.joint_velocities)[joints.v]

    return step


def pink_solver(arm: Arm, problem: Problem, weight: float | None):
    """pink 4.4: FrameTask + ManipulabilityTask(cost=weight) + PostureTask, weighted QP (daqp);
    weight None: the examples' settings, the FrameTask alone with lm_damping 1."""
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
    oriented = problem.rotation is not None
    frame_task = FrameTask(frame_name, position_cost=1.0,  # gain 1: pink's default
                           orientation_cost=1.0 if oriented else 0.0,
                           lm_damping=1.0 if weight is None else 0.0)
    tasks = [frame_task]
    if weight is not None:
        manip = ManipulabilityTask(frame_name, model, cost=weight)
        posture = PostureTask(cost=1e-3)
        q_mid = np.empty(model.nq)
        q_mid[:] = arm.mid[order]
        posture.set_target(q_mid)
        tasks += [manip, posture]

    def step(q_c):
        configuration = pink.Configuration(model, data, q_c[order])
        if oriented:
            R = problem.rotation.matrix()
        else:  # orientation free
            R = configuration.get_transform_frame_to_world(frame_name).rotation
        frame_task.set_target(pin.SE3(R, problem.target))
        v = pink.solve_ik(configuration, tasks, DT, solver="daqp")
        q_new = pin.integrate(model, configuration.q, v * DT)
        out = np.empty_like(q_c)
        out[order] = q_new
        return out

    return step


def mujoco_model(arm: Arm):
    """MuJoCo's model of the same URDF: meshes stripped, uncommanded joints fixed, links kept."""
    import mujoco

    tree = ET.parse(arm.path)
    root = tree.getroot()
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    keep = set(arm.joints.names)
    for joint in root.findall("joint"):
        if joint.get("type") != "fixed" and joint.get("name") not in keep:
            joint.set("type", "fixed")  # held at 0, the plant's default there
    for element in root.findall("transmission") + root.findall("gazebo"):
        root.remove(element)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false",
                  discardvisual="true", boundmass="1e-4", boundinertia="1e-8")
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        tree.write(f, encoding="unicode")
    return mujoco.MjModel.from_xml_path(f.name)


def mink_solver(arm: Arm, problem: Problem, model, examples: bool = False):
    """mink 1.3: FrameTask + PostureTask, `mink.solve_ik` (daqp), configuration and velocity limits;
    examples: the examples' settings, the FrameTask alone with lm_damping 1."""
    import mink

    order = [int(model.joint(n).qposadr[0]) for n in arm.joints.names]  # ours → mink's qpos
    oriented = problem.rotation is not None
    frame_task = mink.FrameTask(arm.frame.name(), "body", position_cost=1.0,
                                orientation_cost=1.0 if oriented else 0.0,  # gain 1 (default)
                                lm_damping=1.0 if examples else 0.0)
    R = problem.rotation.matrix() if oriented else np.eye(3)  # cost 0: any rotation
    frame_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(R),
                                                                 problem.target))
    tasks = [frame_task]
    if not examples:
        posture = mink.PostureTask(model, cost=1e-3)
        q_mid = np.zeros(model.nq)
        q_mid[order] = arm.mid
        posture.set_target(q_mid)
        tasks.append(posture)
    limits = [mink.ConfigurationLimit(model),
              mink.VelocityLimit(model, dict(zip(arm.joints.names, arm.v_max, strict=True)))]
    configuration = mink.Configuration(model)
    q = np.zeros(model.nq)

    def step(q_c):
        q[order] = q_c
        configuration.update(q)
        v = mink.solve_ik(configuration, tasks, DT, "daqp", limits=limits)
        configuration.integrate_inplace(v, DT)
        return configuration.q[order].copy()

    return step


def same_state_cost(arm: Arm, solvers: dict, problems: int = 3, steps: int = 200) -> dict:
    """Median CPU µs per step of each solver on the same states, interleaved: along ours'
    trajectory (the first solver's) each solver steps from the same q, in a rotating order, so
    that every solver meets the same load. Returns solver name → µs."""
    names = list(solvers)
    times = {name: [] for name in names}
    for problem in arm.problems[:problems]:
        steppers = [solvers[name](arm, problem) for name in names]
        q_c = problem.q0[arm.joints.q].copy()
        for k in range(steps):
            advanced = None
            for i in range(len(names)):
                j = (i + k) % len(names)
                start = time.process_time()
                q_next = steppers[j](q_c)
                times[names[j]].append(1e6 * (time.process_time() - start))
                if j == 0:
                    advanced = q_next
            if not np.isfinite(advanced).all():
                break
            q_c = advanced
    return {name: statistics.median(ts) for name, ts in times.items()}


def summarize(outcomes: list[Outcome]) -> dict:
    done = [o for o in outcomes if o.converged]
    times = [t for o in outcomes for t in o.us_per_step]
    med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
    finite = [o for o in outcomes if np.isfinite(o.error)]
    return {"converged": len(done), "of": len(outcomes), "failed": len(outcomes) - len(finite),
            "steps": med([o.steps for o in done]), "error_mm": 1e3 * med([o.error for o in finite]),
            "kappa": med([o.kappa for o in finite]), "angle_mrad": 1e3 * med([o.angle for o in finite]),
            "margin": min(o.margin for o in outcomes), "us": med(times)}


def diagram_us_per_tick(arm: Arm, problem: Problem, steps: int) -> float:
    """µs per tick of the same law in the `reach` diagram (kinematic plant, no geometry)."""
    robot = load_robot(arm.path, arm.packages)
    config = ReachConfig(duration=steps * DT, period=DT, kp=KP, max_speed=np.inf, kr=KP,
                         max_rate=np.inf)
    F = arm.frame.name()
    rpy, law = None, None
    if problem.rotation is not None:
        rpy = tuple(RollPitchYaw(problem.rotation).vector())
        law = f"rom <| kc <| orient[{F}] <| pos[{F}]"
    reach = build_reach(robot, [ReachTask(F, tuple(problem.target), rpy)], law=law,
                        joints=arm.joints.names, config=config)
    return run_reach(reach)["us_per_tick"]


SOLVERS_OURS = "ours: {law} (strict priority)"


def solvers_for(arm: Arm, law: str, peers: str) -> dict:
    """Solver name → factory(arm, problem) → step, for the peers' settings asked for."""
    solvers = {SOLVERS_OURS.format(law=law): ours,
               "Drake DiffIK (nominal posture, centering 1/s)": diffik}
    try:
        import pink  # noqa: F401

        has_pink = True
    except ImportError:
        has_pink = False
        print("pink not installed (pip install pin-pink daqp): its rows are left out")
    try:
        import mink  # noqa: F401

        model = mujoco_model(arm)
    except ImportError:
        model = None
        print("mink not installed (pip install mink daqp): its rows are left out")
    if peers in ("examples", "both"):
        if has_pink:
            solvers["pink 4.4, examples' settings (lm_damping 1, no posture)"] = (
                lambda arm, problem: pink_solver(arm, problem, None))
        if model is not None:
            solvers["mink 1.3, examples' settings (lm_damping 1, no posture)"] = (
                lambda arm, problem: mink_solver(arm, problem, model, examples=True))
    if peers in ("developers", "both"):
        for w in (0.01, 0.1) if has_pink else ():
            solvers[f"pink 4.4 (manipulability cost {w}, posture 1e-3)"] = (
                lambda arm, problem, w=w: pink_solver(arm, problem, w))
        if model is not None:
            solvers["mink 1.3 (posture cost 1e-3, no manipulability task)"] = (
                lambda arm, problem: mink_solver(arm, problem, model))
    return solvers


def table(rows: list, pose: bool) -> list[str]:
    """The Markdown table of `rows` [(robot, solver, summary)]."""
    angle_head, angle_rule = (" final orientation error mrad (median) |", "---|") if pose else ("", "")
    lines = [f"| robot | solver | converged | steps (median) | final error mm (median) |{angle_head} "
             "final κ_m (median) | min limit margin rad | CPU µs/step (median) | "
             "CPU µs/step, same states |",
             f"|---|---|---|---|---|{angle_rule}---|---|---|---|"]
    for label, name, r in rows:
        if "converged" not in r:
            lines.append(f"| {label} | {name} | | | |{' |' if pose else ''} | | {r['us']:.0f} | |")
            continue
        failed = f" ({r['failed']} non-finite)" if r["failed"] else ""
        angle = f" {r['angle_mrad']:.4f} |" if pose else ""
        lines.append(f"| {label} | {name} | {r['converged']}/{r['of']}{failed} | {r['steps']:.0f} "
                     f"| {r['error_mm']:.4f} |{angle} {r['kappa']:.4f} | {r['margin']:.3f} "
                     f"| {r['us']:.0f} | {r.get('us_same_state', float('nan')):.0f} |")
    return lines


def summary(runs: list) -> list[str]:
    """One Markdown row per run and robot: ours' converged count beside the best peer's, and ours'
    cost per step over mink's (examples' settings)."""
    lines = ["| targets | seed | robot | ours | best peer | ours ÷ mink, own runs (a reused "
             "peer's from its run) | ours ÷ mink, same states |", "|---|---|---|---|---|---|---|"]
    for run in sorted(runs, key=lambda r: (-r["pose"], r["seed"])):
        robots = dict.fromkeys(label for label, _, _ in run["rows"])
        for label in robots:
            rows = {name: r for robot, name, r in run["rows"] if robot == label and "converged" in r}
            ours = next(r for name, r in rows.items() if name.startswith("ours"))
            peers = {name: r for name, r in rows.items() if not name.startswith("ours")}
            best = max(r["converged"] for r in peers.values())
            names = [name.split(" (")[0].split(",")[0] for name, r in peers.items()
                     if r["converged"] == best]
            mink = next((r for name, r in peers.items() if name.startswith("mink") and "examples" in name),
                        None)
            own = f"{ours['us'] / mink['us']:.2f}" if mink else ""
            same = (f"{ours['us_same_state'] / mink['us_same_state']:.2f}"
                    if mink and "us_same_state" in mink else "")
            lines.append(f"| {'pose' if run['pose'] else 'position'} | {run['seed']} | {label} | "
                         f"{ours['converged']}/{ours['of']} | {best}/{ours['of']} "
                         f"({', '.join(dict.fromkeys(names))}) | {own} | {same} |")
    return lines


REPORT_BEGIN = "<!-- reach benchmark: generated by scripts/benchmarks/reach.py --report -->"
REPORT_END = "<!-- reach benchmark: end -->"


def report(data_dir: Path, page: Path) -> None:
    """Write the tables of every run in `data_dir` (*.json, `main --json`) into `page` between
    REPORT_BEGIN and REPORT_END (replacing what was there; appended where there is none)."""
    runs = [json.loads(f.read_text()) for f in sorted(data_dir.glob("*.json"))]
    if not runs:
        raise SystemExit(f"no runs in {data_dir}: run with --json first")
    out = [REPORT_BEGIN, "", "Summary (ours against the best peer on each robot; cost: ours ÷ mink's at its "
           "examples' settings, CPU µs per step over each solver's own run and on the same states):",
           "", *summary(runs)]
    for run in sorted(runs, key=lambda r: (r["pose"], r["seed"])):
        kind = "Pose targets (`--pose`)" if run["pose"] else "Position targets"
        out += ["", f"{kind}, seed {run['seed']}, {run['problems']} problems per robot "
                f"({run['date']}, commit {run['commit']}, load {run['load']}; peers: {run['peers']}"
                + (f", their convergence rows from the run at {run['peers_from']}"
                   if run.get("peers_from") else "") + "):", ""]
        out += table([tuple(row) for row in run["rows"]], run["pose"])
    out.append(REPORT_END)
    text = page.read_text()
    if REPORT_BEGIN in text and REPORT_END in text:
        head, rest = text.split(REPORT_BEGIN, 1)
        text = head + "\n".join(out) + rest.split(REPORT_END, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + "\n".join(out) + "\n"
    page.write_text(text)
    print(f"wrote {len(runs)} runs' tables into {page}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=1000)
    parser.add_argument("--pose", action="store_true",
                        help="pose targets (position and orientation) at 93–95 %% of the reach")
    parser.add_argument("--robots", nargs="+", choices=list(ROBOTS), default=list(ROBOTS))
    parser.add_argument("--peers", choices=("examples", "developers", "both"), default="both",
                        help="the peers at their examples' settings, the developers' or both")
    parser.add_argument("--json", type=Path, help="also write the rows to this file")
    parser.add_argument("--reuse-peers", type=Path, metavar="JSON",
                        help="take the peers' convergence rows from this earlier --json run of the "
                             "same problems (the peers' code is not ours; its cost is re-measured)")
    parser.add_argument("--report", type=Path, metavar="DIR",
                        help="write the tables of DIR/*.json into docs/benchmarks.md, run nothing")
    args = parser.parse_args()
    if args.report is not None:
        report(args.report, Path(__file__).resolve().parents[2] / "docs" / "benchmarks.md")
        return
    law = "rom ◁ kc ◁ orient[F] ◁ pos[F]" if args.pose else "rom ◁ kc ◁ pos"
    reused = {}  # (robot, solver) → summary: the peers' rows of an earlier run of the same problems
    if args.reuse_peers is not None:
        earlier = json.loads(args.reuse_peers.read_text())
        same = all(earlier[k] == getattr(args, k) for k in ("pose", "seed", "problems", "max_steps"))
        if not same:
            raise SystemExit(f"{args.reuse_peers}: another set of problems (pose, seed, problems, "
                             "max_steps differ)")
        reused = {(label, name): r for label, name, r in earlier["rows"]
                  if not name.startswith("ours") and "converged" in r}
    rows = []
    load = os.getloadavg()[0]
    for label in args.robots:
        arm = Arm(label, args.problems, args.seed, pose=args.pose)
        if args.pose:
            print(f"  {label}: reach {arm.reach:.3f} m, targets at "
                  f"{REACH_FRACTION[0]:.0%}–{REACH_FRACTION[1]:.0%} of it", flush=True)
        solvers = solvers_for(arm, law, args.peers)
        same_state = same_state_cost(arm, solvers)
        for name, make in solvers.items():
            if (label, name) in reused:
                summary = reused[label, name]
            else:
                outcomes = [run(arm, p, make(arm, p), args.max_steps) for p in arm.problems]
                summary = summarize(outcomes)
            rows.append((label, name, {**summary, "us_same_state": same_state[name]}))
            r = rows[-1][2]
            reached = [k for k, o in enumerate(outcomes) if o.converged]
            print(f"  {label:12s} {name:56s} {r['converged']}/{r['of']} converged, "
                  f"{r['us']:.0f} CPU us/step; problems reached: {reached}", flush=True)
        rows.append((label, "ours, the reach diagram (wall µs per tick only)",
                     {"us": diagram_us_per_tick(arm, arm.problems[0], 200)}))
    print()
    print("\n".join(table(rows, args.pose)))
    if args.json is not None:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=Path(__file__).parent).stdout.strip() or "unknown"
        run_data = {"pose": args.pose, "seed": args.seed, "problems": args.problems,
                    "max_steps": args.max_steps, "peers": args.peers,
                    "date": time.strftime("%Y-%m-%d"), "commit": commit,
                    "load": f"{load:.1f}–{os.getloadavg()[0]:.1f}", "rows": rows,
                    "peers_from": None if args.reuse_peers is None else
                    json.loads(args.reuse_peers.read_text())["commit"]}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(run_data, indent=1) + "\n")


if __name__ == "__main__":
    main()
