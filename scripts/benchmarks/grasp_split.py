"""Where one grasp trial's CPU time goes: the plant's step, its contact geometry, our controllers.

    PYTHONPATH=. python scripts/benchmarks/grasp_split.py [--time-step 0.002] [--approximation sap]
        [--control-period 0.005] [--x 0.65 --y 0 --yaw 0] [--cg-duration 2]

One grasp trial as the grasp map runs it (reach R1, φ_wc, 2 s of φ_cg, the box's true pose) under
cProfile in CPU time, then the floor: the same station stepped alone under the joint-velocity
command the closed loop sent (the plant with its joint PD and gravity feed-forward, no Python), and
the plant's contact geometry alone: at every logged state, the hydroelastic contact surfaces (with
the point-contact fallback) that a plant step computes, timed and multiplied by the plant steps
per control tick. Printed, in CPU s of this process:

- build (the diagrams), the simulation (Simulator.AdvanceTo), the record (κ_m over φ_cg);
- within the simulation: Drake's C++ (AdvanceTo's own time: the plant step, SAP, geometry, the
  systems' C++ ports) against the Python called from it, by part (each primitive's task, φ_obs's
  distance queries, the prioritized solve, the ports, memos and logs);
- the floor (the replay) and within it the contact geometry, the rest being the contact solver,
  the multibody dynamics and the Drake systems around them.

cProfile slows Python by about 1.3–2×: the Python shares read high, the floor and the geometry are
timed without it.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time

import numpy as np
from pydrake.geometry import HydroelasticContactRepresentation

sys.path.insert(0, os.path.dirname(__file__))
from grasp import captured_trial, replay  # noqa: E402  (scripts/benchmarks/grasp.py)

from dexter_drake.experiments.plant_settings import PlantSetting  # noqa: E402

PARTS = (  # (label, predicate on (module file, function name)), the first that matches wins
    ("φ_obs distance queries (QueryObject)", lambda f, n: "ComputeSignedDistance" in n),
    ("φ_obs (the rest of its task)", lambda f, n: f.endswith("collision.py") and n == "compute_task"),
    ("φ_wc (wrench closure, contact results)",
     lambda f, n: f.endswith("wrench_closure.py") and n == "compute_task"),
    ("φ_kc (manipulability gradient)", lambda f, n: f.endswith("manipulability.py") and n == "compute_task"),
    ("φ_pos, φ_rom", lambda f, n: (f.endswith("position.py") or f.endswith("range_of_motion.py"))
     and n == "compute_task"),
    ("prioritized solve", lambda f, n: n == "prioritized_solve"),
)


def python_parts(stats: dict) -> dict[str, float]:
    """Cumulative CPU s of each part in PARTS (a part's own callees included, nested parts not
    counted twice: a ComputeSignedDistance… call under φ_obs's task counts as the query)."""
    rows = {label: 0.0 for label, _ in PARTS}
    for (path, _, name), (_, _, _, cumtime, _) in stats.items():
        for label, match in PARTS:
            if match(path, name):
                rows[label] += cumtime
                break
    query = rows[PARTS[0][0]]
    rows[PARTS[1][0]] = max(0.0, rows[PARTS[1][0]] - query)
    return rows


def geometry_time(cs, context, time_step: float, control_period: float) -> tuple[float, int]:
    """CPU s of the plant's contact geometry over the trial: the hydroelastic surfaces and point
    pairs at each logged state (one per control tick), times the plant steps per tick."""
    times, states = cs.log_matrix(context, "state")
    plant = cs.plant
    scratch = cs.diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(scratch)
    port = cs.diagram.GetOutputPort("query_object")
    spent = 0.0
    for k in range(times.size):
        plant.SetPositionsAndVelocities(plant_context, states[:, k])
        query = port.Eval(scratch)  # poses updated outside the timing: the plant's FK is its own
        cpu = time.process_time()
        query.ComputeContactSurfacesWithFallback(HydroelasticContactRepresentation.kPolygon)
        spent += time.process_time() - cpu
    steps_per_tick = control_period / time_step
    return spent * steps_per_tick, times.size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-step", type=float, default=0.002)
    parser.add_argument("--approximation", default="sap")
    parser.add_argument("--control-period", type=float, default=0.005)
    parser.add_argument("--x", type=float, default=0.65)
    parser.add_argument("--y", type=float, default=0.0)
    parser.add_argument("--yaw", type=float, default=0.0)
    parser.add_argument("--cg-duration", type=float, default=2.0)
    args = parser.parse_args()
    setting = PlantSetting(name="given", time_step=args.time_step,
                           discrete_contact_approximation=args.approximation,
                           control_period=args.control_period)
    scenario = setting.scenario(args.x, args.y, args.yaw)
    cpu0 = time.process_time()  # the first trial also pays the process's one-time set-up
    captured_trial(scenario, cg_duration=args.cg_duration, control_period=args.control_period)
    first = time.process_time() - cpu0
    cpu0 = time.process_time()
    plain, _, _ = captured_trial(scenario, cg_duration=args.cg_duration,
                                 control_period=args.control_period)
    unprofiled = time.process_time() - cpu0

    profiler = cProfile.Profile(time.process_time)
    cpu0 = time.process_time()
    profiler.enable()
    trial, cs, context = captured_trial(scenario, cg_duration=args.cg_duration,
                                        control_period=args.control_period)
    profiler.disable()
    total = time.process_time() - cpu0
    stats = pstats.Stats(profiler).stats
    advance = [v for k, v in stats.items() if "AdvanceTo" in k[2]]
    sim_cum, sim_own = sum(v[3] for v in advance), sum(v[2] for v in advance)
    record = sum(v[3] for k, v in stats.items() if k[2] == "_record_cg")
    build = sum(v[3] for k, v in stats.items() if k[2] == "build_grasp_station")
    parts = python_parts(stats)

    print(f"One grasp trial (x {args.x}, y {args.y}, yaw {args.yaw}; {args.cg_duration:g} s of φ_cg), "
          f"plant {1e3 * args.time_step:g} ms {args.approximation}, "
          f"control {1e3 * args.control_period:g} ms: "
          f"{'held' if trial.held else trial.reason}, slip {1e3 * trial.max_slip_m:.2f} mm, "
          f"{trial.sim_s:.2f} simulated s; load {os.getloadavg()[0]:.2f}")
    print(f"\nUnder cProfile, CPU s (total {total:.2f})")
    print(f"  {'build (diagrams)':52s} {build:7.2f}")
    print(f"  {'record (κ_m and slip over φ_cg)':52s} {record:7.2f}")
    print(f"  {'simulation (Simulator.AdvanceTo)':52s} {sim_cum:7.2f}")
    print(f"    {'Drake C++ (plant step, geometry, SAP, systems)':50s} {sim_own:7.2f} "
          f"{100 * sim_own / sim_cum:5.1f} %")
    python = sim_cum - sim_own
    print(f"    {'Python called from the step':50s} {python:7.2f} {100 * python / sim_cum:5.1f} %")
    for label, seconds in sorted(parts.items(), key=lambda kv: -kv[1]):
        print(f"      {label:48s} {seconds:7.2f} {100 * seconds / sim_cum:5.1f} %")
    rest = python - sum(parts.values())
    print(f"      {'ports, memos, composer, loggers (the rest)':48s} {rest:7.2f} "
          f"{100 * rest / sim_cum:5.1f} %")

    phase_ends = [trial.closure_time, trial.closure_time + args.cg_duration]
    spent, deviation = replay(cs, context, scenario, phase_ends)
    floor = sum(cpu for cpu, _ in spent)
    geometry, ticks = geometry_time(cs, context, args.time_step, args.control_period)
    print(f"\nThe floor, without cProfile: the station alone replaying the closed loop's command "
          f"(ends {deviation:.1e} from the closed loop's positions)")
    print(f"  {'replay, CPU s':52s} {floor:7.2f} ({trial.sim_s / floor:.2f} simulated s per CPU s)")
    print(f"    {'contact geometry (hydroelastic + fallback)':50s} {geometry:7.2f} "
          f"{100 * geometry / floor:5.1f} % ({ticks} states × "
          f"{args.control_period / args.time_step:g} steps)")
    print(f"    {'contact solver, dynamics, systems (the rest)':50s} {floor - geometry:7.2f} "
          f"{100 * (floor - geometry) / floor:5.1f} %")
    loop = plain.grasp_cpu_s + plain.cg_cpu_s
    print(f"\nWithout cProfile: the trial {unprofiled:.2f} CPU s (the process's first: {first:.2f}); its "
          f"closed loop {loop:.2f} (grasp {plain.grasp_cpu_s:.2f}, φ_cg {plain.cg_cpu_s:.2f}) against the "
          f"floor's {floor:.2f}: the controllers and their ports {loop - floor:.2f} CPU s "
          f"({(loop - floor) / floor:.2f} of the plant's)")
    print(f"  grasp phase {plain.grasp_sim_s / plain.grasp_cpu_s:.2f}, "
          f"φ_cg {plain.cg_sim_s / plain.cg_cpu_s:.2f} "
          f"simulated s per CPU s")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
