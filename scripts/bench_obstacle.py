"""µs per φ_obs evaluation (signed-distance query + per-pair Jacobians + task) in Dexter's station.

Usage: python scripts/bench_obstacle.py
"""

from __future__ import annotations

import time

import numpy as np

from dexter_drake.dexter_control import DexterControl
from dexter_drake.scenario import READY, Scenario
from dexter_drake.station import build_station


def main(n: int = 2000) -> None:
    low = [READY[0] - 0.38, *READY[1:]]  # hands a few cm above the table: several pairs active
    station = build_station(Scenario(left_arm_q=low, right_arm_q=low))
    plant, scene_graph = station.plant, station.scene_graph
    obs = DexterControl(plant).obs()
    context = station.create_context()
    plant_context = plant.GetMyContextFromRoot(context)
    sg_context = scene_graph.GetMyContextFromRoot(context)
    port = scene_graph.get_query_output_port()
    q = plant.GetPositions(plant_context).copy()
    rng = np.random.default_rng(0)
    pairs = obs.monitored_pairs(plant_context, port.Eval(sg_context))
    start = time.perf_counter()
    for _ in range(n):
        q[station.indices.commanded_q] += rng.normal(0, 1e-4, 16)  # defeat every cache
        plant.SetPositions(plant_context, q)
        obs._query = port.Eval(sg_context)
        obs.compute_task(plant_context)
    us = (time.perf_counter() - start) / n * 1e6
    print(f"φ_obs: {us:.0f} µs per evaluation, {len(pairs)} monitored pairs within "
          f"{obs.d0} m (closest {min(p.distance for p in pairs) * 1e3:.0f} mm)")


if __name__ == "__main__":
    main()
