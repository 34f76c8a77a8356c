"""Measure what the package ships as data (dexter_drake/measured/): run before building the wheel.

    .venv/bin/python scripts/ship_measurements.py [--force]

The eyes' detector calibration on the default label and ρ* of the three frequency classes
(`cache.ship_measurement`), each in a fresh interpreter of its own, so that a record's key names
exactly the modules its measurement loaded. A record whose key still matches the files is kept
(nothing measured) unless --force. Prints each record's path and whether it was measured or kept.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

SHIPPED = Path(__file__).resolve().parents[1] / "dexter_drake" / "measured"
MEASUREMENTS = (  # (module, cached function, positional arguments)
    ("dexter_drake.dexter.calibration", "_measure", ("ROBOT",)),
    ("dexter_drake.dexter.read_reliability", "rendered_reliable_px_per_period", ("low",)),
    ("dexter_drake.dexter.read_reliability", "rendered_reliable_px_per_period", ("medium",)),
    ("dexter_drake.dexter.read_reliability", "rendered_reliable_px_per_period", ("high",)),
)

ONE = """
import importlib, json, os, sys
os.environ["DEXTER_DRAKE_NO_CACHE"] = "1"  # measure, never read a record
from dexter_drake import cache
module, name, args, force = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), sys.argv[4] == "1"
function = getattr(importlib.import_module(module), name)
measure = function._measures
bound = cache.inspect.signature(measure).bind(*args)
bound.apply_defaults()
path = cache.shipped_path(measure, dict(bound.arguments))
os.environ.pop("DEXTER_DRAKE_NO_CACHE")
current, _ = cache._shipped_value(measure, dict(bound.arguments))
if current and not force:
    print(f"kept {path.name}")
else:
    os.environ["DEXTER_DRAKE_NO_CACHE"] = "1"
    print(f"measured {cache.ship_measurement(function, *args).name}")
"""

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--force", action="store_true", help="measure even where the record is current")
args = parser.parse_args()
for module, name, arguments in MEASUREMENTS:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", ONE, module, name, json.dumps(arguments),
                           "1" if args.force else "0"], capture_output=True, text=True)
    if done.returncode != 0:
        print(f"error: {name}{tuple(arguments)}: {done.stderr.strip().splitlines()[-1]}", file=sys.stderr)
        sys.exit(1)
    print(f"{done.stdout.strip()} ({name}{tuple(arguments)}, {time.perf_counter() - start:.0f} s)")
for path in SHIPPED.glob("*.json"):  # readable by every user of an installed copy
    path.chmod(0o644)
