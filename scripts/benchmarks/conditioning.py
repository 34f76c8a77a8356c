"""Median µs per call of ∂κ_m/∂q of one WAM, ours against Drake AutoDiff, differences and peers.

    PYTHONPATH=. python scripts/benchmarks/conditioning.py [--calls 1000] [--repeats 7] [--ticks 200]

κ_m = sqrt(det(J Jᵀ)) of the flange Jacobian (Eq. 2) and its gradient, the cost φ_kc pays per arm
per tick, on the same random configurations for every method:

- ours: SetPositions + Drake Jacobian (``ChainKinematics.jacobian``) on the left arm of
  ``models/sdf/dexter.sdf`` (and on a 7-DOF DH plant) + closed-form Hessian +
  ``manipulability_gradient``; "numpy only" rows start from a given J;
- Drake AutoDiff on the DH plant: ∂J/∂q by AutoDiff + the same contraction, and κ_m end to end in
  AutoDiffXd (Cholesky of J Jᵀ: κ_m = Π diag L);
- central differences of κ_m (2n Jacobians);
- pinocchio (``pin``, optional): the WAM from a URDF built from the DH table,
  computeJointJacobians + computeJointKinematicHessians + getFrame{Jacobian,KinematicHessian}
  (pin 4.1.0 returns the Hessian's data in column-major order: docs/models.md) + our contraction;
- roboticstoolbox-python (optional): ``DHRobot.jacobm`` and its C ETS path ``ets().jacobm``.

Batches of the methods are interleaved so that load on this shared machine hits all alike. The
second table is one tick of R1 = φ_rom ◁ φ_kc ◁ φ_pos ◁ φ_obs on the 16 arm and head joints.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
from pydrake.math import RigidTransform
from pydrake.math import matmul as ad_matmul
from pydrake.math import sqrt as ad_sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.composers.prioritized import _svd_solve, _validated, prioritized_solve
from dexter_drake.control.fields import ChainKinematics, kappa_gradient, kappa_weight, revolute_chain_hessian
from dexter_drake.control.fields.manipulability import (
    _gradient_from_weight,
    manipulability,
    manipulability_gradient,
    manipulability_gradient_from_jacobian,
)
from dexter_drake.dexter import dh
from dexter_drake.dexter.control import arm_chain
from dexter_drake.dexter.dh_plant import add_dh_chain
from dexter_drake.dexter.robot import DexterIndices
from dexter_drake.dexter.station import add_dexter


def interleaved_medians(methods: dict, inputs: list, calls: int, repeats: int) -> dict[str, float]:
    """Median over `repeats` rounds of the mean µs per call of each method over `calls` inputs.

    Each round times one batch of every method in turn, so slow spells are shared.
    """
    batch = [inputs[k % len(inputs)] for k in range(calls)]
    times = {name: [] for name in methods}
    for f in methods.values():
        f(batch[0])
    for _ in range(repeats):
        for name, f in methods.items():
            start = time.perf_counter()
            for x in batch:
                f(x)
            times[name].append((time.perf_counter() - start) / calls * 1e6)
    return {name: float(np.median(t)) for name, t in times.items()}


def print_table(title: str, medians: dict[str, float], base: str, notes: dict[str, str]) -> None:
    print(f"\n{title}")
    print(f"{'method':<66} {'µs/call':>9} {'× ours':>8}  max|Δ| vs ours")
    for name, us in medians.items():
        print(f"{name:<66} {us:>9.1f} {us / medians[base]:>8.2f}  {notes.get(name, '')}")


JACOBIAN_ALONE = "Drake's Jacobian alone (SetPositions + CalcJacobianSpatialVelocity)"

# --- κ_m gradient methods --------------------------------------------------------------------


def wam_urdf(links=dh.WAM_DH) -> str:
    """The DH chain as URDF: link i is DH frame i−1 turned by θ_i, joint i+1 sits at B_i."""
    parts = ['<robot name="wam"><link name="link0"/>']
    origin = '<origin xyz="0 0 0" rpy="0 0 0"/>'
    for i, link in enumerate(links, start=1):
        parts.append(
            f'<link name="link{i}"/><joint name="j{i}" type="revolute"><parent link="link{i - 1}"/>'
            f'<child link="link{i}"/>{origin}<axis xyz="0 0 1"/>'
            f'<limit lower="{link.q_min}" upper="{link.q_max}" effort="1" velocity="1"/></joint>'
        )
        origin = f'<origin xyz="{link.a!r} 0 {link.d!r}" rpy="{link.alpha!r} 0 0"/>'
    parts.append(f'<link name="flange"/><joint name="flange_mount" type="fixed">'
                 f'<parent link="link{len(links)}"/><child link="flange"/>{origin}</joint></robot>')
    return "".join(parts)


def autodiff_kappa(J: np.ndarray) -> AutoDiffXd:
    """κ = sqrt(det(J Jᵀ)) = Π diag(L), L the Cholesky factor of J Jᵀ, all in AutoDiffXd."""
    M = ad_matmul(J, J.T)
    m = M.shape[0]
    L = [[None] * m for _ in range(m)]
    kappa = 1.0
    for j in range(m):
        d = M[j, j] - sum(L[j][k] * L[j][k] for k in range(j))
        L[j][j] = ad_sqrt(d)
        kappa = kappa * L[j][j]
        for i in range(j + 1, m):
            L[i][j] = (M[i, j] - sum(L[i][k] * L[j][k] for k in range(j))) / L[j][j]
    return kappa


def gradient_methods(qs: np.ndarray):
    """(methods, reference) — name → f(q) returning ∂κ_m/∂q, and ours on the real model."""
    n = len(dh.WAM_DH)
    # Ours on Dexter: the left arm of models/sdf/dexter.sdf, inside the full robot plant.
    robot = MultibodyPlant(0.0)
    add_dexter(robot)
    robot.Finalize()
    robot_context = robot.CreateDefaultContext()
    left_arm = DexterIndices.from_plant(robot).arm("left")
    left = arm_chain(robot, left_arm)

    def ours_dexter(q):
        robot.SetPositions(robot_context, left_arm, q)
        return manipulability_gradient_from_jacobian(left.jacobian(robot_context))

    world = robot.world_frame()
    flange = left.frame_E
    kv = JacobianWrtVariable.kV

    def drake_jacobian_alone(q):
        robot.SetPositions(robot_context, left_arm, q)
        return robot.CalcJacobianSpatialVelocity(robot_context, kv, flange, np.zeros(3), world, world)

    def ours_dexter_hessian(q):
        robot.SetPositions(robot_context, left_arm, q)
        J = left.jacobian(robot_context)
        return manipulability_gradient(J, left.hessian(robot_context, J))

    # A 7-DOF DH plant for ours, AutoDiff and differences.
    plant = MultibodyPlant(0.0)
    chain = add_dh_chain(plant, dh.WAM_DH, plant.world_frame(), "wam")
    plant.Finalize()
    context = plant.CreateDefaultContext()
    kin = ChainKinematics(plant, chain.flange_frame, chain.joints)

    def ours_dh(q):
        plant.SetPositions(context, q)
        return manipulability_gradient_from_jacobian(kin.jacobian(context))

    jacobians = {}
    for q in qs:
        plant.SetPositions(context, q)
        jacobians[q.tobytes()] = kin.jacobian(context)

    def ours_numpy(q):
        return manipulability_gradient_from_jacobian(jacobians[q.tobytes()])

    def ours_numpy_contraction(q):  # the contraction before the compiled kernel
        J = jacobians[q.tobytes()]
        return _gradient_from_weight(J, kappa_weight(J))

    def ours_numpy_hessian(q):
        J = jacobians[q.tobytes()]
        return manipulability_gradient(J, revolute_chain_hessian(J))

    plant_ad = plant.ToAutoDiffXd()
    context_ad = plant_ad.CreateDefaultContext()
    frame_ad = plant_ad.GetFrameByName(chain.flange_frame.name(), chain.model_instance)
    world_ad = plant_ad.world_frame()
    kv = JacobianWrtVariable.kV

    def autodiff_jacobian(q):
        plant_ad.SetPositions(context_ad, InitializeAutoDiff(q))
        return plant_ad.CalcJacobianSpatialVelocity(context_ad, kv, frame_ad, np.zeros(3),
                                                    world_ad, world_ad)

    def autodiff_dJ(q):
        J_ad = autodiff_jacobian(q)
        dJ = ExtractGradient(J_ad.reshape(-1, order="F"))  # (6n, n): row 6j + a is J[a, j]
        H = dJ.reshape(n, 6, n).transpose(2, 1, 0)  # [i, a, j] = ∂J[a, j]/∂q_i
        return kappa_gradient(np.vectorize(lambda x: x.value())(J_ad), H)

    def autodiff_end_to_end(q):
        return autodiff_kappa(autodiff_jacobian(q)).derivatives()

    h = 1e-6

    def finite_differences(q):
        g = np.empty(n)
        for i in range(n):
            dq = np.zeros(n)
            dq[i] = h
            plant.SetPositions(context, q + dq)
            k_plus = manipulability(kin.jacobian(context))
            plant.SetPositions(context, q - dq)
            g[i] = (k_plus - manipulability(kin.jacobian(context))) / (2 * h)
        return g

    methods = {
        "ours: Dexter left arm (SetPositions + J + gradient from J)": ours_dexter,
        JACOBIAN_ALONE: drake_jacobian_alone,
        "ours: Dexter left arm (SetPositions + J + Hessian + gradient)": ours_dexter_hessian,
        "ours: DH plant (SetPositions + J + gradient from J)": ours_dh,
        "ours, from J: manipulability_gradient_from_jacobian(J) (compiled kernel)": ours_numpy,
        "ours, from J: the numpy contraction (before the kernel)": ours_numpy_contraction,
        "ours, numpy only: revolute_chain_hessian + manipulability_gradient": ours_numpy_hessian,
        "Drake AutoDiff dJ/dq (DH plant) + contraction": autodiff_dJ,
        "Drake AutoDiff end to end (κ_m = Π diag chol(J Jᵀ) in AutoDiffXd)": autodiff_end_to_end,
        f"central differences of κ_m ({2 * n} Drake Jacobians)": finite_differences,
    }
    methods.update(pinocchio_methods())
    methods.update(rtb_methods())
    return methods


def pinocchio_methods() -> dict:
    try:
        import pinocchio as pin
    except ImportError:
        print("pinocchio (pin): not installed")
        return {}
    model = pin.buildModelFromXML(wam_urdf())
    data = model.createData()
    flange = model.getFrameId("flange")
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    n = model.nv

    def pinocchio(q):
        pin.computeJointJacobians(model, data, q)
        pin.computeJointKinematicHessians(model, data)
        J = pin.getFrameJacobian(model, data, flange, frame)  # [v; ω], 6 × n
        H = pin.getFrameKinematicHessian(model, data, flange, frame)
        # pin 4.1.0: the data are column-major: element [a, j, i] = ∂J[a, j]/∂q_i sits at
        # a + 6j + 6n·i of the flat buffer, so row i of this (n, n, 6) view, transposed, is ∂J/∂q_i.
        return kappa_gradient(J, H.reshape(n, n, 6).transpose(0, 2, 1))

    def pinocchio_jacobian_ours(q):
        J = pin.computeFrameJacobian(model, data, q, flange, frame)
        return manipulability_gradient_from_jacobian(np.vstack((J[3:], J[:3])))  # ours is [ω; v]

    version = pin.__version__
    return {f"pinocchio {version} (Jacobians + kinematic Hessians + contraction)": pinocchio,
            f"hybrid: pinocchio {version} J + ours gradient from J": pinocchio_jacobian_ours}


def rtb_methods() -> dict:
    try:
        import roboticstoolbox as rtb
    except ImportError:
        print("roboticstoolbox-python: not installed")
        return {}
    robot = rtb.DHRobot([rtb.RevoluteDH(d=link.d, a=link.a, alpha=link.alpha,
                                        qlim=[link.q_min, link.q_max]) for link in dh.WAM_DH])
    ets = robot.ets()
    return {
        f"roboticstoolbox {rtb.__version__} DHRobot.jacobm": lambda q: robot.jacobm(q)[:, 0],
        f"roboticstoolbox {rtb.__version__} ets().jacobm (C Jacobian, Hessian)":
            lambda q: ets.jacobm(q)[:, 0],
    }


def gradient_table(args) -> None:
    qs = list(np.random.default_rng(0).uniform(dh.WAM_Q_MIN, dh.WAM_Q_MAX, (args.configurations, 7)))
    methods = gradient_methods(np.array(qs))
    reference = next(iter(methods))
    expected = np.array([methods[reference](q) for q in qs])
    notes = {}
    for name, f in methods.items():
        if name == JACOBIAN_ALONE:
            continue
        error = np.abs(np.array([f(q) for q in qs]) - expected).max()
        notes[name] = f"{error:.1e}"
        exact = not name.startswith("central")
        if exact and error > 1e-8:
            raise SystemExit(f"{name} disagrees with ours by {error:.1e}")
    medians = interleaved_medians(methods, qs, args.calls, args.repeats)
    print_table(f"∂κ_m/∂q of one WAM (n = 7), {len(qs)} configurations, median of "
                f"{args.repeats} rounds of {args.calls} calls", medians, reference, notes)
    ratio = medians[reference] / medians[JACOBIAN_ALONE]
    print(f"ours (state set → gradient) = {ratio:.2f} × Drake's Jacobian call alone "
          f"({medians[reference]:.1f} µs / {medians[JACOBIAN_ALONE]:.1f} µs; target ≤ 1.5 ×)")


# --- One tick of R1 ----------------------------------------------------------------------------


def r1_table(args) -> None:
    from dexter_drake.control.law import R1
    from dexter_drake.dexter.control import STANDARD_PRIMITIVES
    from dexter_drake.dexter.controlled_station import build_controlled_station

    probe = build_controlled_station({"R1": R1}, STANDARD_PRIMITIVES)
    probe_context = probe.create_context()
    palms = [probe.primitives["pos"].frames[k] for k in range(2)]
    plant_context = probe.plant_context(probe_context)
    # Targets 5 cm in front of the palms' start poses, so φ_pos has a live error.
    targets = [RigidTransform([0.05, 0.0, 0.0]) @ probe.plant.CalcRelativeTransform(
        plant_context, probe.plant.world_frame(), frame) for frame in palms]
    controlled = build_controlled_station({"R1": R1}, STANDARD_PRIMITIVES,
                                          references={"pos.reference": targets})
    context = controlled.create_context()
    plant = controlled.plant
    plant_context = controlled.plant_context(context)
    q0 = plant.GetPositions(plant_context).copy()
    commanded_q = controlled.station.indices.commanded_q
    rng = np.random.default_rng(1)
    perturbations = [q0.copy() for _ in range(64)]
    for q in perturbations:
        q[commanded_q] += rng.uniform(-0.02, 0.02, commanded_q.size)

    composer = controlled.composers["R1"]
    composer_context = composer.GetMyContextFromRoot(context)
    velocity = composer.GetOutputPort("velocity")
    ports = {f"φ_{name} task (its jacobian port)": (
        controlled.primitives[name].GetOutputPort("jacobian"),
        controlled.primitives[name].GetMyContextFromRoot(context),
    ) for name in reversed(R1.names)}  # most superior first

    def full_tick(q):
        plant.SetPositions(plant_context, q)
        velocity.Eval(composer_context)

    def split_tick(q) -> list[float]:
        """One tick at a fresh state, timed piece by piece: each primitive, then the composer."""
        plant.SetPositions(plant_context, q)
        stamps = [time.perf_counter()]
        for port, port_context in ports.values():
            port.Eval(port_context)
            stamps.append(time.perf_counter())
        velocity.Eval(composer_context)  # the tasks are cached now: error ports + solve
        stamps.append(time.perf_counter())
        return list(np.diff(stamps) * 1e6)

    # One prioritized solve on the tick's tasks: the compiled path and the numpy SVD recursion.
    task_sets = []
    for q in perturbations:
        plant.SetPositions(plant_context, q)
        task_sets.append(_validated(composer.tasks(composer_context)))
    v_limit, damping = composer.v_max, composer.damping
    solvers = {
        "compiled (prioritized_solve)": lambda t: prioritized_solve(
            [(J, e) for J, e in zip(t[0], t[1], strict=True)], v_limit, damping),
        "numpy SVD recursion (before the kernel)": lambda t: _svd_solve(
            t[0], t[1], t[2], v_limit, damping, 1e-10),
    }
    agreement = max(float(np.abs(solvers["compiled (prioritized_solve)"](t).velocity
                                 - solvers["numpy SVD recursion (before the kernel)"](t).velocity).max())
                    for t in task_sets)
    solve_us = interleaved_medians(solvers, task_sets, args.ticks, args.repeats)
    shapes = " + ".join(f"{J.shape[0]}" for J in task_sets[0][0])
    print(f"\nOne prioritized solve of R1's tasks ({len(task_sets[0][0])} levels of {shapes} rows, "
          f"{composer.num_joints} joints), median µs; max |Δ velocity| {agreement:.1e} rad/s")
    base = solve_us["compiled (prioritized_solve)"]
    for name, us in solve_us.items():
        print(f"  {name:<64} {us:>9.1f} {us / base:>8.2f}")
    print("  target ≤ 40 µs")

    def timed_tick(q) -> float:
        start = time.perf_counter()
        full_tick(q)
        return (time.perf_counter() - start) * 1e6

    full_tick(perturbations[-1])
    full = float(np.median([timed_tick(perturbations[k % len(perturbations)])
                            for k in range(args.ticks * args.repeats)]))
    pieces = np.median([split_tick(perturbations[k % len(perturbations)])
                        for k in range(args.ticks * args.repeats)], axis=0)
    print(f"\nOne tick of R1 = {R1} on {composer.num_joints} joints at fresh states, median µs "
          f"over {args.repeats * args.ticks} ticks, the whole tick and piece by piece)")
    print(f"{'full tick: SetPositions + composer velocity (4 primitives + solve)':<66} {full:>9.1f}"
          f"   (target ≤ 250 µs)")
    for name, us in zip([*ports, "composer: error ports + prioritized_solve"], pieces, strict=True):
        print(f"  {name:<64} {us:>9.1f}")
    print(f"  {'sum of the pieces':<64} {pieces.sum():>9.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--configurations", type=int, default=64)
    parser.add_argument("--ticks", type=int, default=200)
    parser.add_argument("--gradient-only", action="store_true", help="skip the R1 tick tables")
    parser.add_argument("--tick-only", action="store_true", help="skip the gradient table")
    args = parser.parse_args()
    if not args.tick_only:
        gradient_table(args)
    if not args.gradient_only:
        r1_table(args)


if __name__ == "__main__":
    main()
