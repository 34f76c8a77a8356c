"""Time how fast the ``dexter-drake`` command starts: wall time from the shell of ``--help`` and of
``read IMAGE``, for two source trees side by side (the code before a change and after it).

    python scripts/benchmarks/startup.py --before /tmp/startup-before --after . [--runs 9]

Each run is a fresh interpreter (a subprocess of `--python`, default this one, started with -P in
the tree's folder) with PYTHONPATH set to the tree, running what the ``dexter-drake`` console
script runs (``app.cli.main``). One untimed run of each case first (it writes the bytecode caches);
the timed runs alternate between the trees so that both see the same machine load. Prints a table
of the medians (s) and the after/before ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

IMAGE = Path(__file__).resolve().parents[2] / "tests" / "data" / "robot_seed1_manipulable_left.png"
CONSOLE_SCRIPT = "import sys; from dexter_drake.app.cli import main; sys.exit(main())"


def wall_s(python: str, tree: Path, args: list[str]) -> float:
    """Seconds from starting `python` on `tree` with the command line `args` to its exit."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    start = time.perf_counter()
    # -P and cwd=tree: the interpreter puts no current directory ahead of PYTHONPATH on sys.path
    done = subprocess.run([python, "-P", "-c", CONSOLE_SCRIPT, *args], env=env, cwd=tree,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode not in (0, 1):  # read's exit code 1: no barcode found
        raise SystemExit(f"{tree}: dexter-drake {' '.join(args)} failed ({done.returncode}): {done.stderr}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True, help="source tree before the change")
    parser.add_argument("--after", type=Path, required=True, help="source tree after the change")
    parser.add_argument("--runs", type=int, default=9, help="timed runs per tree and case (default 9)")
    parser.add_argument("--python", default=sys.executable, help="interpreter (default: this one)")
    parser.add_argument("--image", type=Path, default=IMAGE, help="the image `read` reads (default: "
                        "tests/data/robot_seed1_manipulable_left.png)")
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    trees = {"before": args.before.resolve(), "after": args.after.resolve()}
    shown = os.path.relpath(args.image)
    args.image = args.image.resolve()
    cases = {"dexter-drake --help": ["--help"], f"dexter-drake read {shown}": ["read", str(args.image)]}
    medians = {}
    for case, argv in cases.items():
        times = {name: [] for name in trees}
        for tree in trees.values():
            wall_s(args.python, tree, argv)  # untimed: bytecode caches, the page cache
        for _ in range(args.runs):
            for name, tree in trees.items():
                times[name].append(wall_s(args.python, tree, argv))
        medians[case] = {name: statistics.median(t) for name, t in times.items()}
    width = max(map(len, cases))
    print(f"startup wall time, median of {args.runs} runs each (s); before {trees['before']}, "
          f"after {trees['after']}")
    print(f"  {'command':{width}s} {'before':>8s} {'after':>8s} {'after/before':>12s}")
    for case, m in medians.items():
        print(f"  {case:{width}s} {m['before']:8.3f} {m['after']:8.3f} {m['after'] / m['before']:12.3f}")


if __name__ == "__main__":
    main()
