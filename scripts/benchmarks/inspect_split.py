"""Where the main job's time goes: `inspect`'s inspection split by part, in CPU seconds.

    .venv/bin/python scripts/benchmarks/inspect_split.py [--seed 0] [--runs 1]

Runs the inspection as `dexter-drake inspect` does (fusion with the eyes at the grasp and the
reads only) beside the fusion with an eyes' fix every 0.5 s (what `inspect` did before, and what
`dexter-drake fusion` does), alternating, in one process. The parts are the report's `timing_s`
measured in CPU seconds of this process (time.process_time) instead of wall seconds, so a loaded
machine changes them less. The first run after a code change also measures ρ* and calibrates the
eyes' detector ("calibration"); later runs read them from the cache.
"""

import argparse
import json
import statistics
import time
import types

from dexter_drake.perception.barcodes import candidate_pool
from dexter_drake.phases import inspection

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--runs", type=int, default=1, help="runs of each variant (medians printed)")
args = parser.parse_args()

inspection.time = types.SimpleNamespace(perf_counter=time.process_time)  # timing_s in CPU seconds
variants = {"at the reads (inspect)": True, "every 0.5 s (before)": False}
results = {name: [] for name in variants}
for _ in range(args.runs):
    for name, at_reads_only in variants.items():
        start = time.process_time()
        run = inspection.Inspection("ROBOT", candidate_pool("ROBOT", None), args.seed, fusion=True,
                                    fusion_at_reads_only=at_reads_only)
        report = run.run().to_dict()
        parts = dict(report["timing_s"], total=time.process_time() - start)
        results[name].append(parts)
        fused = {s["name"]: None if s.get("error_fused_m") is None else round(1e3 * s["error_fused_m"], 3)
                 for s in report["fusion"].get("stages", [])}
        print(f"{name}: held {report['grasp']['held']}, read {report['stages'][-1]['classified_as']}, "
              f"fused error mm {json.dumps(fused)}")

names = ["setup", "calibration", "localization", "simulation", "reads", "fusion", "series", "total"]
print(f"\nCPU s, median of {args.runs} (seed {args.seed})")
print(f"{'part':14s}" + "".join(f"{name:>26s}" for name in variants))
for part in names:
    row = [statistics.median(r.get(part, 0.0) for r in results[name]) for name in variants]
    print(f"{part:14s}" + "".join(f"{value:26.1f}" for value in row))
