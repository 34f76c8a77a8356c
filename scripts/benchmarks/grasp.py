"""Real-time factor (simulated s / wall s) of the bimanual grasp and of φ_cg, no rendering.

The grasp phase is the reach (R1) and φ_wc until wrench closure; the φ_cg phase is φ_R2 ◁ φ_wc
(Eq. 12) holding and lifting the box. One pose (box at (0.65, 0, 0)), the median of `--runs` runs
per setting, one after another in this process. Beside the wall-clock factor it prints simulated
s per CPU s of this process, which other load on a shared machine disturbs less. Besides the
default (control period 5 ms, plant step 2 ms) it times a 10 ms control period and a 4 ms plant
step, and says whether the grasp still held in each, so a faster setting is never reported
without its outcome.

Controllers against the plant: each default run is replayed with the controllers off — the same
station stepped under the joint-velocity command the closed loop sent (logged at the control
ticks) — and the controllers' time is the closed loop's CPU time less the replay's, per phase.

``--profile`` runs one default trial under cProfile and prints where the time goes (Drake's own
C++ step, each primitive's task, the prioritized solve, the rest of the Python ports).
``--outcomes N`` prints the grasp outcome (held, slip, closure time, κ_m at the start and end of
φ_cg, lift) of the first N seeded Fig. 5 poses (seed 0) with the compiled prioritized solve and
with the numpy SVD recursion it replaced, side by side: the two differ in rounding only.

``--outcomes N --plant-steps 0.004 0.005`` prints the same outcomes at the default plant step
(2 ms) and at each given step instead, with each trial's CPU time: the plant step is the lever
left on the closed loop's real-time factor (Drake's step is most of its time), and a step is
never reported without the grasp it gives.

Usage: python scripts/benchmarks/grasp.py [--runs 3] [--duration 4] [--quick] [--profile]
       [--outcomes N [--plant-steps S ...]]
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

import dexter_drake.control.composers.prioritized as prioritized
import dexter_drake.phases.grasp as grasp
from dexter_drake.dexter.station import build_station
from dexter_drake.phases.grasp import fig5_poses, run_grasp_trial, scenario_for

SETTINGS = (  # (label, control period s, plant time step s)
    ("default: control 5 ms, plant 2 ms", 0.005, 0.002),
    ("control 10 ms, plant 2 ms", 0.010, 0.002),
    ("control 5 ms, plant 4 ms", 0.005, 0.004),
)


def captured_trial(scenario, **kwargs):
    """run_grasp_trial, keeping its ControlledStation and context for the replay."""
    captured = {}
    build = grasp.build_grasp_station

    def capturing(*args, **kw):
        cs = build(*args, **kw)
        create = cs.create_context

        def create_context():
            captured["context"] = create()
            return captured["context"]
        cs.create_context = create_context
        captured["cs"] = cs
        return cs
    grasp.build_grasp_station = capturing
    try:
        trial = run_grasp_trial(scenario, **kwargs)
    finally:
        grasp.build_grasp_station = build
    return trial, captured["cs"], captured["context"]


def replay(cs, context, scenario, phase_ends) -> tuple[list[tuple[float, float]], float]:
    """Step the station alone under the closed loop's logged command: (CPU s, wall s) per phase,
    and the largest difference of the plant's positions from the closed loop's at the end.

    The command logged at tick t_k (after that tick's update) reaches the plant from the next
    plant step on, so the replay's breaks sit half a plant step after the ticks.
    """
    times, commands = cs.log_matrix(context, "command")
    hand = cs.primitives["wc"].GetOutputPort("hand_command").Eval(
        cs.primitives["wc"].GetMyContextFromRoot(context))
    builder = DiagramBuilder()
    station = build_station(scenario)
    system = builder.AddSystem(station.diagram)
    breaks = np.concatenate(([0.0], times + 0.5 * scenario.time_step))
    values = np.hstack((commands[:, :1] * 0.0, commands))
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, values)))
    builder.Connect(source.get_output_port(), system.GetInputPort("joint_velocity_command"))
    hands = builder.AddSystem(ConstantVectorSource(np.asarray(hand)))
    builder.Connect(hands.get_output_port(), system.GetInputPort("hand_position_command"))
    diagram = builder.Build()
    replay_context = diagram.CreateDefaultContext()
    station.reset_integrator(replay_context)
    simulator = Simulator(diagram, replay_context)
    simulator.Initialize()
    spent = []
    for end in phase_ends:
        cpu, wall = time.process_time(), time.perf_counter()
        simulator.AdvanceTo(end)
        spent.append((time.process_time() - cpu, time.perf_counter() - wall))
    plant = cs.plant
    q_closed = plant.GetPositions(cs.plant_context(context))
    q_replay = station.plant.GetPositions(station.plant.GetMyContextFromRoot(replay_context))
    return spent, float(np.abs(q_replay - q_closed).max())


def time_setting(control_period: float, time_step: float, runs: int, duration: float,
                 with_replay: bool) -> dict:
    ratios = {k: [] for k in ("grasp", "cg", "grasp_cpu", "cg_cpu", "grasp_ctrl", "cg_ctrl",
                              "replay_dq")}
    outcomes, slips = [], []
    for _ in range(runs):
        scenario = scenario_for(0.65, 0.0, 0.0).with_time_step(time_step)
        t, cs, context = captured_trial(scenario, seed=1, cg_duration=duration,
                                        control_period=control_period)
        phases = (("grasp", t.grasp_sim_s, t.grasp_wall_s), ("cg", t.cg_sim_s, t.cg_wall_s),
                  ("grasp_cpu", t.grasp_sim_s, t.grasp_cpu_s), ("cg_cpu", t.cg_sim_s, t.cg_cpu_s))
        for key, sim, spent in phases:
            if spent > 0:
                ratios[key].append(sim / spent)
        if with_replay and t.held:
            ((grasp_cpu, _), (cg_cpu, _)), deviation = replay(
                cs, context, scenario, [t.closure_time, t.closure_time + duration])
            ratios["replay_dq"].append(deviation)
            ratios["grasp_ctrl"].append((t.grasp_cpu_s - grasp_cpu) / grasp_cpu)
            ratios["cg_ctrl"].append((t.cg_cpu_s - cg_cpu) / cg_cpu)
        outcomes.append("held" if t.held else f"FAILED ({t.reason})")
        slips.append(1e3 * t.max_slip_m)
    out = {k: statistics.median(v) if v else float("nan") for k, v in ratios.items()}
    out["outcome"] = outcomes[0] if len(set(outcomes)) == 1 else "; ".join(outcomes)
    out["slip_mm"] = max(slips)
    return out


def profile_breakdown(duration: float) -> None:
    """One default trial under cProfile (CPU time): shares of the simulator's time (cProfile
    slows the Python parts, so they read high; the order is what to take from it)."""
    profiler = cProfile.Profile(time.process_time)  # CPU time: other load on the machine aside
    profiler.enable()
    run_grasp_trial(scenario_for(0.65, 0.0, 0.0), seed=1, cg_duration=duration)
    profiler.disable()
    stats = pstats.Stats(profiler).stats  # (file, line, name) → (cc, nc, tottime, cumtime, callers)
    advance = [v for k, v in stats.items() if "AdvanceTo" in k[2]]
    total = sum(v[3] for v in advance)
    rows = {"Drake C++ (plant step, SAP, geometry, systems)": sum(v[2] for v in advance)}
    for (path, _, name), v in stats.items():
        module = os.path.basename(path).removesuffix(".py")
        if name in ("compute_task", "compute_value") and "controllers" in path:
            # compute_value: a primitive outside the law in force, its logged value alone
            rows[f"primitive task: {module}"] = rows.get(f"primitive task: {module}", 0.0) + v[3]
        elif name == "prioritized_solve":
            rows["prioritized_solve"] = v[3]
    rows["Python ports, memos, composer, logs (the rest)"] = total - sum(rows.values())
    print(f"\nProfile of one default trial ({duration:g} s of φ_cg), cProfile, share of "
          f"Simulator.AdvanceTo's {total:.1f} CPU s")
    for name, seconds in sorted(rows.items(), key=lambda kv: -kv[1]):
        print(f"  {name:52s} {seconds:7.2f} s {100 * seconds / total:5.1f} %")


def print_outcomes(count: int, duration: float) -> None:
    """Each pose twice: with the compiled prioritized solve, then with the numpy SVD recursion it
    replaced (the kernel switched off in this process only), and the largest κ_m difference."""
    print(f"\nGrasp outcome, first {count} seeded Fig. 5 poses (seed 0), {duration:g} s of φ_cg: "
          f"compiled solve / SVD solve (before), max |Δκ_m| over the φ_cg series")
    print(f"  {'seed':>5s} {'solve':>8s} {'held':>5s} {'slip mm':>10s} {'closure s':>9s} "
          f"{'κ_m start':>10s} {'κ_m end':>10s} {'lift mm':>9s} {'max |Δκ_m|':>10s}")
    compiled = prioritized._compiled_solve
    for seed_i, x, y, yaw in fig5_poses(count, 0):
        series = []
        for label in ("compiled", "SVD"):
            prioritized._compiled_solve = compiled if label == "compiled" else (lambda *a: None)
            try:
                t = run_grasp_trial(scenario_for(x, y, yaw), seed=seed_i, cg_duration=duration)
            finally:
                prioritized._compiled_solve = compiled
            series.append(np.array(t.mom_mean))
            k0, k1 = (t.mom_mean[0], t.mom_mean[-1]) if t.mom_mean else (float("nan"),) * 2
            diff = (f"{np.abs(series[0] - series[1]).max():10.1e}"
                    if label == "SVD" and series[0].shape == series[1].shape else "")
            print(f"  {seed_i:5d} {label:>8s} {str(t.held):>5s} {1e3 * t.max_slip_m:10.6f} "
                  f"{t.closure_time:9.3f} {k0:10.7f} {k1:10.7f} {1e3 * t.lift_m:9.4f} {diff}")


def print_step_outcomes(count: int, duration: float, steps: list[float]) -> None:
    """Each pose at the default plant step (the scenario's, 2 ms) and at each of `steps`: the
    outcome beside the CPU time it cost, and κ_m's largest difference from the default's series
    over the samples both have (the φ_cg series, 5 ms apart)."""
    default = scenario_for(0.65, 0.0, 0.0).time_step
    print(f"\nGrasp outcome by plant step, first {count} seeded Fig. 5 poses (seed 0), {duration:g} s "
          f"of φ_cg, control period 5 ms; CPU s of the trial (build excluded: grasp + φ_cg)")
    print(f"  {'seed':>5s} {'step ms':>7s} {'held':>5s} {'slip mm':>9s} {'closure s':>9s} "
          f"{'κ_m start':>10s} {'κ_m end':>10s} {'lift mm':>8s} {'max |Δκ_m|':>10s} {'CPU s':>6s} "
          f"{'sim/CPU':>7s}  reason")
    totals = {}
    for seed_i, x, y, yaw in fig5_poses(count, 0):
        reference = None
        for step in [default, *steps]:
            scenario = scenario_for(x, y, yaw).with_time_step(step)
            t = run_grasp_trial(scenario, seed=seed_i, cg_duration=duration)
            series = np.array(t.mom_mean)
            if reference is None:
                reference, diff = series, ""
            else:
                k = min(len(series), len(reference))
                diff = f"{np.abs(series[:k] - reference[:k]).max():10.1e}" if k else ""
            k0, k1 = (t.mom_mean[0], t.mom_mean[-1]) if t.mom_mean else (float("nan"),) * 2
            cpu = t.grasp_cpu_s + t.cg_cpu_s
            sim = t.grasp_sim_s + t.cg_sim_s
            held, cpus, sims = totals.get(step, (0, 0.0, 0.0))
            totals[step] = (held + t.held, cpus + cpu, sims + sim)
            print(f"  {seed_i:5d} {1e3 * step:7.1f} {str(t.held):>5s} {1e3 * t.max_slip_m:9.4f} "
                  f"{t.closure_time:9.3f} {k0:10.7f} {k1:10.7f} {1e3 * t.lift_m:8.2f} {diff:>10s} "
                  f"{cpu:6.2f} {sim / cpu if cpu else float('nan'):7.2f}  {t.reason}")
    for step, (held, cpus, sims) in totals.items():
        print(f"  plant step {1e3 * step:.1f} ms: held {held}/{count}, {cpus:.1f} CPU s for "
              f"{sims:.1f} simulated s ({sims / cpus:.2f} sim s per CPU s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of φ_cg per run")
    parser.add_argument("--quick", action="store_true", help="the default setting only")
    parser.add_argument("--profile", action="store_true", help="print a cProfile breakdown")
    parser.add_argument("--outcomes", type=int, default=0, help="Fig. 5 poses to print outcomes of")
    parser.add_argument("--plant-steps", type=float, nargs="+", default=None, metavar="S",
                        help="with --outcomes: compare the outcomes at these plant steps (s) with "
                             "the default step's, instead of the two prioritized solves")
    args = parser.parse_args()
    print(f"Grasp + φ_cg real-time factor, median of {args.runs} runs, {args.duration:g} s of φ_cg, "
          f"{os.cpu_count()} CPU(s), no rendering (sim s / wall s, and sim s / CPU s); "
          f"controllers / plant: CPU s of the closed loop less its replay, over the replay's")
    print(f"  {'setting':36s} {'grasp':>6s} {'φ_cg':>6s} {'grasp/cpu':>9s} {'φ_cg/cpu':>8s} "
          f"{'ctrl/plant grasp':>16s} {'ctrl/plant φ_cg':>15s} {'slip mm':>7s}  outcome")
    for k, (label, period, step) in enumerate(SETTINGS[:1] if args.quick else SETTINGS):
        r = time_setting(period, step, args.runs, args.duration, with_replay=k == 0)
        print(f"  {label:36s} {r['grasp']:6.2f} {r['cg']:6.2f} {r['grasp_cpu']:9.2f} {r['cg_cpu']:8.2f} "
              f"{r['grasp_ctrl']:16.2f} {r['cg_ctrl']:15.2f} {r['slip_mm']:7.2f}  {r['outcome']}")
        if k == 0:
            print(f"  {'':36s} (the replay ends {r['replay_dq']:.1e} from the closed loop's positions)")
    print("  targets: φ_cg ≥ 1.0, grasp ≥ 2.0 (sim s / wall s); controllers / plant in φ_cg ≤ 0.3")
    if args.profile:
        profile_breakdown(args.duration)
    if args.outcomes and args.plant_steps:
        print_step_outcomes(args.outcomes, args.duration, args.plant_steps)
    elif args.outcomes:
        print_outcomes(args.outcomes, args.duration)


if __name__ == "__main__":
    main()
