"""Real-time factor (simulated s / wall s) of the bimanual grasp and of φ_cg, no rendering.

The grasp phase is the reach (R1) and φ_wc until wrench closure; the φ_cg phase is φ_R2 ◁ φ_wc
(Eq. 12) holding and lifting the box. One pose (box at (0.65, 0, 0)), the median of `--runs` runs
per setting, one after another in this process. Beside the wall-clock factor it prints simulated
s per CPU s of this process, which other load on a shared machine disturbs less. Besides the
default (control period 5 ms, plant step 2 ms) it times a 10 ms control period and a 4 ms plant
step, and says whether the grasp still held in each, so a faster setting is never reported
without its outcome.

Usage: python scripts/bench_grasp.py [--runs 3] [--duration 4] [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics

from dexter_drake.experiments.grasp import run_grasp_trial, scenario_for

SETTINGS = (  # (label, control period s, plant time step s)
    ("default: control 5 ms, plant 2 ms", 0.005, 0.002),
    ("control 10 ms, plant 2 ms", 0.010, 0.002),
    ("control 5 ms, plant 4 ms", 0.005, 0.004),
)


def time_setting(control_period: float, time_step: float, runs: int, duration: float) -> dict:
    ratios = {k: [] for k in ("grasp", "cg", "grasp_cpu", "cg_cpu")}
    outcomes, slips = [], []
    for _ in range(runs):
        scenario = dataclasses.replace(scenario_for(0.65, 0.0, 0.0), time_step=time_step)
        t = run_grasp_trial(scenario, seed=1, cg_duration=duration, control_period=control_period)
        phases = (("grasp", t.grasp_sim_s, t.grasp_wall_s), ("cg", t.cg_sim_s, t.cg_wall_s),
                  ("grasp_cpu", t.grasp_sim_s, t.grasp_cpu_s), ("cg_cpu", t.cg_sim_s, t.cg_cpu_s))
        for key, sim, spent in phases:
            if spent > 0:
                ratios[key].append(sim / spent)
        outcomes.append("held" if t.held else f"FAILED ({t.reason})")
        slips.append(1e3 * t.max_slip_m)
    out = {k: statistics.median(v) if v else float("nan") for k, v in ratios.items()}
    out["outcome"] = outcomes[0] if len(set(outcomes)) == 1 else "; ".join(outcomes)
    out["slip_mm"] = max(slips)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of φ_cg per run")
    parser.add_argument("--quick", action="store_true", help="the default setting only")
    args = parser.parse_args()
    print(f"Grasp + φ_cg real-time factor, median of {args.runs} runs, {args.duration:g} s of φ_cg, "
          f"{os.cpu_count()} CPU(s), no rendering (sim s / wall s, and sim s / CPU s)")
    print(f"  {'setting':36s} {'grasp':>6s} {'φ_cg':>6s} {'grasp/cpu':>9s} {'φ_cg/cpu':>8s} "
          f"{'slip mm':>7s}  outcome")
    for label, period, step in SETTINGS[:1] if args.quick else SETTINGS:
        r = time_setting(period, step, args.runs, args.duration)
        print(f"  {label:36s} {r['grasp']:6.2f} {r['cg']:6.2f} {r['grasp_cpu']:9.2f} {r['cg_cpu']:8.2f} "
              f"{r['slip_mm']:7.2f}  {r['outcome']}")


if __name__ == "__main__":
    main()
