"""µs per control tick of the strict hierarchy with inequality levels, beside today's composer.

Usage: python scripts/benchmarks/hierarchy.py [--calls 200] [--repeats 5] [--runs 3]

Needs the ``[robots]`` extra (the Franka Panda of example-robot-data). The ticks are those of two
kinematic Panda reaches under the `HierarchicalQPComposer` (T = 10 ms, 7 joints, 4 levels: the
velocity limits, the joint position limits over the period, φ_pos, φ_kc — `kc <| pos`): one to a
reachable target (no bound active at most ticks) and one 2 m out (joints driven into their
limits, bounds active). On those recorded levels, interleaved in one process:

* the composition alone: `hierarchical_solve` with DAQP per level (ours); the same cascade with
  each QP through Drake's MathematicalProgram and OSQP or Clarabel, and through proxsuite where
  it is importable; DAQP's own hierarchical mode (one call, levels as break points, no damping);
  and today's `limit_clamped_solve` (clamp at the limits and re-solve), with max|Δq̇| against ours;
* the closed loop: `run_reach`'s µs per tick (primitives, composer, integrator) with
  ``composer="qp"`` and with today's `JointLimitedComposer`, alternating, medians over `--runs`.
"""

from __future__ import annotations

import argparse

import daqp
import numpy as np
from conditioning import interleaved_medians
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver

import dexter_drake.control.composers.hierarchical as hierarchical
import dexter_drake.control.composers.hierarchical_qp as qp_composer
from dexter_drake.control.composers import hierarchical_solve, limit_clamped_solve
from dexter_drake.control.limits import Bounds
from dexter_drake.control.loop import ReachConfig, ReachTask, build_reach, run_reach
from dexter_drake.robots.loading import example_robot, load_robot

LAW = "kc <| pos"
TARGETS = {"reachable (0.4, 0.2, 0.5) m": (0.4, 0.2, 0.5), "2 m out (2.0, 0.5, 0.6) m": (2.0, 0.5, 0.6)}
PERIOD = 0.01


def panda():
    path, packages, _ = example_robot("panda")
    return load_robot(path, packages, None)


def recorded_ticks(target) -> list[tuple]:
    """(levels, damping) of every tick of a QP-composed reach to `target`."""
    ticks = []
    solve = qp_composer.hierarchical_solve

    def recording(levels, damping):
        ticks.append((levels, damping))
        return solve(levels, damping)

    qp_composer.hierarchical_solve = recording
    try:
        run_reach(build_reach(panda(), [ReachTask("panda_hand_tcp", target)], LAW,
                              config=ReachConfig(duration=4.0, composer="qp", settle=False)))
    finally:
        qp_composer.hierarchical_solve = solve
    # Each tick is evaluated once by the integrator's update and once by the logger: keep one.
    unique, seen = [], set()
    for levels, damping in ticks:
        key = b"".join(lv.upper.tobytes() if isinstance(lv, Bounds) else lv[1].tobytes() for lv in levels)
        if key not in seen:
            seen.add(key)
            unique.append((levels, damping))
    return unique


def drake_qp(solver):
    def qp(H, f, rows, lower, upper, infeasible_ok=False):
        prog = MathematicalProgram()
        y = prog.NewContinuousVariables(len(f))
        prog.AddQuadraticCost(H, f, y, is_convex=True)
        keep = np.isfinite(lower) | np.isfinite(upper)
        if keep.any():
            prog.AddLinearConstraint(rows[keep], lower[keep], upper[keep], y)
        result = solver.Solve(prog)
        if not result.is_success():
            if infeasible_ok:
                return None
            raise ValueError(f"{solver.solver_id().name()} failed")
        return result.GetSolution(y)
    return qp


def proxsuite_qp():
    try:
        import proxsuite
    except ImportError:
        return None

    def qp(H, f, rows, lower, upper, infeasible_ok=False):
        lo, hi = np.maximum(lower, -1e20), np.minimum(upper, 1e20)
        result = proxsuite.proxqp.dense.solve(H, f, None, None, rows, lo, hi, eps_abs=1e-9)
        if result.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
            if infeasible_ok:
                return None
            PROXSUITE_FAILURES.append(result.info.status)  # its iterate is kept: counted, printed
        return result.x
    return qp


PROXSUITE_FAILURES: list = []


def with_qp(qp):
    """hierarchical_solve with its per-level QP replaced by `qp`."""
    def solve(tick):
        original = hierarchical._qp
        hierarchical._qp = qp
        try:
            return hierarchical_solve(*tick).velocity
        finally:
            hierarchical._qp = original
    return solve


def daqp_hierarchical(tick) -> np.ndarray:
    """DAQP's own lexicographic mode: every level's rows soft, levels as break points (tasks as
    equalities J q̇ = e, bounds as inequalities), H = I: no per-level damping."""
    levels, _ = tick
    rows, upper, lower, sense, breaks = [], [], [], [], []
    for level in levels:
        if isinstance(level, Bounds):
            rows.append(level.matrix)
            upper.append(np.minimum(level.upper, 1e30))
            lower.append(np.maximum(level.lower, -1e30))
            sense.append(np.zeros(len(level.upper), dtype=np.int32))
        else:
            rows.append(level[0])
            upper.append(level[1])
            lower.append(level[1])
            sense.append(np.full(len(level[1]), 5, dtype=np.int32))
        breaks.append(sum(len(r) for r in rows))
    n = rows[0].shape[1]
    x, _, _, _ = daqp.solve(np.eye(n), np.zeros(n), np.ascontiguousarray(np.vstack(rows)),
                            np.concatenate(upper), np.concatenate(lower), np.concatenate(sense),
                            np.array(breaks, dtype=np.int32))
    return np.asarray(x)


def level_residuals(tick, velocity) -> np.ndarray:
    """Each level's residual at `velocity` (a task's ‖e − Jq̇‖, a bounds level's violation)."""
    return hierarchical_solve(*tick).with_velocity(velocity).residuals


def clamped(tick) -> np.ndarray:
    """Today's composer on the same tick: the velocity box as v_max, the joint box as limits."""
    levels, damping = tick
    speed, joints = levels[0], levels[1]
    tasks = [lv for lv in levels[2:]]
    v_max = speed.upper
    # JointPositionLimit's box is ((q_min + margin − q)/T, (q_max − margin − q)/T): any q inside
    # with the same distances to the limits; take q_min = −1, q_max = q_min + T·(upper − lower).
    q_min = -np.ones(len(v_max))
    q = q_min - PERIOD * joints.lower
    q_max = q + PERIOD * joints.upper
    return limit_clamped_solve(tasks, q, q_min, q_max, PERIOD, v_max, damping[2:]).velocity


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    methods = {
        "ours: hierarchical_solve, DAQP 0.11 per level": lambda t: hierarchical_solve(*t).velocity,
        "the same cascade, Drake MathematicalProgram + OSQP": with_qp(drake_qp(OsqpSolver())),
        "the same cascade, Drake MathematicalProgram + Clarabel": with_qp(drake_qp(ClarabelSolver())),
    }
    prox = proxsuite_qp()
    if prox is not None:
        methods["the same cascade, proxsuite dense"] = with_qp(prox)
    methods["DAQP's hierarchical mode (one call, no damping)"] = daqp_hierarchical
    methods["today: limit_clamped_solve (clamp and re-solve)"] = clamped
    for title, target in TARGETS.items():
        ticks = recorded_ticks(target)
        active = [t for t in ticks if hierarchical_solve(*t).qps > 0]
        for subset, label in ((ticks, "all ticks"), (active, "ticks with a QP (a bound active)")):
            if not subset:
                continue
            ours = [hierarchical_solve(*t) for t in subset]
            notes = {}
            for name, f in methods.items():
                # Where the last level leaves directions free, its minimisers are many and q̇ is
                # not unique: compare what each level gets (each level's residual, per tick).
                deviation = max(float(np.max(np.abs(level_residuals(t, f(t)) - r.residuals)))
                                for t, r in zip(subset, ours, strict=True))
                change = max(float(np.max(np.abs(f(t) - r.velocity)))
                             for t, r in zip(subset, ours, strict=True))
                notes[name] = f"{deviation:.1e}  ({change:.1e} rad/s)"
            medians = interleaved_medians(methods, subset, args.calls, args.repeats)
            print(f"\n{title}: {label} ({len(subset)} of {len(ticks)})")
            base = next(iter(methods))
            print(f"{'method':<58} {'µs/tick':>9} {'× ours':>8}  max|Δ residual| (max|Δq̇|) vs ours")
            for name, us in medians.items():
                print(f"{name:<58} {us:>9.1f} {us / medians[base]:>8.2f}  {notes[name]}")
    if prox is not None:
        print(f"\nproxsuite QPs not solved to eps_abs = 1e-9 (its iterate kept): {len(PROXSUITE_FAILURES)}")
    print("\nclosed loop, rom <| kc <| pos on the Panda, 4 s (µs per tick, median of runs)")
    for title, target in TARGETS.items():
        times = {"qp": [], "nullspace": []}
        for _ in range(args.runs):
            for composer in times:
                data = run_reach(build_reach(panda(), [ReachTask("panda_hand_tcp", target)],
                                             config=ReachConfig(duration=4.0, composer=composer)))
                times[composer].append(data["us_per_tick"])
        qp, ns = np.median(times["qp"]), np.median(times["nullspace"])
        print(f"  {title}: QP composer {qp:.0f}, JointLimitedComposer {ns:.0f} ({qp / ns:.2f}×)")


if __name__ == "__main__":
    main()
