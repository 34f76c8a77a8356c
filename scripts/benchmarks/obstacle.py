"""µs per φ_obs evaluation (signed-distance query + per-pair Jacobians + task) in Dexter's station.

Usage: python scripts/benchmarks/obstacle.py [--calls 200] [--repeats 7]

First line: φ_obs's task with the hands a few cm above the table. Then the believed held box
(`CollisionAvoidance.hold(..., X_FB, size)`, as the inspection's φ_cg and φ_R3 ◁ φ_wc use it): the
monitored pairs with the box's 56-point surface lattice queried point by point (the reference)
against the broad phase that queries only the points near an obstacle, interleaved in one process,
at three believed poses; each row also checks that both give the same pairs, bit for bit.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from conditioning import interleaved_medians
from pydrake.math import RigidTransform, RollPitchYaw

from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.scenario import BOX_SIZE, READY, TABLE_TOP_Z, Scenario
from dexter_drake.dexter.station import build_station

# Believed box poses X_WB: on the table where the grasp closes, tilted 2 cm above it, lifted.
BELIEVED = {
    "on the table": RigidTransform([0.65, 0.0, TABLE_TOP_Z + BOX_SIZE[2] / 2]),
    "tilted, a corner 2 cm above the table": RigidTransform(
        RollPitchYaw(0.2, 0.3, 0.1), [0.65, 0.25, TABLE_TOP_Z + 0.16]),
    "lifted 0.3 m": RigidTransform([0.55, 0.0, TABLE_TOP_Z + 0.4]),
}
# ... and fixed to the left palm P as a grasp holds it (its 0.20 m side along the palm's normal z):
# the hand's geometries are then near every lattice point, as in the inspection.
IN_PALM = RigidTransform(RollPitchYaw(np.pi / 2, 0, 0), [0, 0, BOX_SIZE[1] / 2])


def same_pairs(a, b) -> bool:
    return len(a) == len(b) and all(
        x.name_A == y.name_A and x.name_B == y.name_B and x.distance == y.distance
        and (x.gradient is None) == (y.gradient is None)
        and (x.gradient is None or np.array_equal(x.gradient, y.gradient)) for x, y in zip(a, b, strict=True))


def main(calls: int = 200, repeats: int = 7) -> None:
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
    for _ in range(calls * 5):
        q[station.indices.commanded_q] += rng.normal(0, 1e-4, 16)  # defeat every cache
        plant.SetPositions(plant_context, q)
        obs._query = port.Eval(sg_context)
        obs.compute_task(plant_context)
    us = (time.perf_counter() - start) / (calls * 5) * 1e6
    print(f"φ_obs: {us:.0f} µs per evaluation, {len(pairs)} monitored pairs within "
          f"{obs.d0} m (closest {min(p.distance for p in pairs) * 1e3:.0f} mm)")

    idx = station.indices
    palm = plant.GetFrameByName("palm_surface", idx.left_hand)
    hands = [plant.get_body(b) for h in (idx.left_hand, idx.right_hand) for b in plant.GetBodyIndices(h)]
    q0 = plant.GetPositions(plant_context).copy()
    inputs = []
    for _ in range(20):
        qk = q0.copy()
        qk[idx.commanded_q] += rng.normal(0, 1e-3, 16)
        inputs.append(qk)
    print(f"\nbelieved held box ({len(BELIEVED) + 1} poses; µs per monitored_pairs, medians of "
          f"{repeats} rounds of {calls} calls, interleaved)")
    print(f"{'believed pose':<40} {'without box':>11} {'per point':>10} {'broad phase':>12} "
          f"{'ratio':>6}  pairs  same")
    plant.SetPositions(plant_context, q0)
    X_PW = plant.CalcRelativeTransform(plant_context, palm, plant.world_frame())
    poses = {label: X_PW @ X_WB for label, X_WB in BELIEVED.items()} | {"in the left palm": IN_PALM}
    for label, X_PB in poses.items():
        fast, reference, bare = (DexterControl(plant).obs() for _ in range(3))
        for o in (fast, reference):
            o.hold(station.box, palm, hands, X_FB=X_PB, size=BOX_SIZE)
        reference._nearest_to_lattice = reference._nearest_to_lattice_exhaustive

        def method(o):
            def f(q_sample):
                plant.SetPositions(plant_context, q_sample)
                return o.monitored_pairs(plant_context, port.Eval(sg_context), gradient_within=o.clearance)
            return f

        same = all(same_pairs(method(fast)(x), method(reference)(x)) for x in inputs)
        n = sum(p.name_A.startswith("believed") for p in method(fast)(inputs[0]))
        m = interleaved_medians({"bare": method(bare), "ref": method(reference), "fast": method(fast)},
                                inputs, calls, repeats)
        print(f"{label:<40} {m['bare']:>11.0f} {m['ref']:>10.0f} {m['fast']:>12.0f} "
              f"{m['ref'] / m['fast']:>6.1f}  {n:>5}  {same}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    main(args.calls, args.repeats)
