"""`dexter-drake sweep`: the whole inspection over seeded placements; the trial table, success
rates and failure reasons, or the trials and summary as JSON; sweep.json, sweep_map.png and
failure_reasons.md in --out (and sweep.partial.jsonl there while it runs)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from dexter_drake.app.commands.common import (
    CommandError,
    output_dir,
    positive,
    seed_of,
    write_json_atomically,
)


def write_sweep(data: dict, out: Path) -> list[Path]:
    """sweep.json, sweep_map.png (held / not per placement) and failure_reasons.md in `out`."""
    from dexter_drake.app.plots import map_bounds, map_yaws, save_atomically, success_map_figure
    from dexter_drake.app.report import failure_table
    from dexter_drake.dexter.workspace import out_of_reach_map

    summary = data["summary"]
    try:
        paths = [write_json_atomically({"trials": data["trials"], "summary": summary},
                                       out / "sweep.json")]
        title = f"sweep seed {data['seed']}, held {100 * summary['held_rate']:.0f} %"
        workspace = summary["workspace"]
        reach_maps = [out_of_reach_map(yaw, *map_bounds(workspace))
                      for yaw in map_yaws(data["trials"], workspace)]
        paths.append(save_atomically(success_map_figure(data["trials"], workspace, title,
                                                        reach_maps=reach_maps), out / "sweep_map.png"))
        temporary = out / ".failure_reasons.md.tmp"
        temporary.write_text(failure_table(summary))
        os.replace(temporary, out / "failure_reasons.md")
        paths.append(out / "failure_reasons.md")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    return paths


def run(args) -> None:
    from dexter_drake.app.report import print_sweep
    from dexter_drake.experiments.sweep import REGIONS, run_sweep

    jobs_given, args.jobs = args.jobs is not None, 2 if args.jobs is None else args.jobs
    positive(args, "trials", "jobs")
    seed = seed_of(args)
    if args.scheduler is not None and jobs_given:
        raise CommandError("give --jobs or --scheduler, not both")
    out = output_dir(args.out) if args.out else None
    partial = out / "sweep.partial.jsonl" if out is not None else None

    def save_row(row: dict) -> None:  # a long sweep keeps what it has measured if it is stopped
        with open(partial, "a") as f:
            f.write(json.dumps(row, allow_nan=False) + "\n")
    if partial is not None and partial.exists():
        partial.unlink()
    data = run_sweep(args.trials, seed, args.jobs, args.scheduler, progress=not args.json,
                     on_row=save_row if partial is not None else None, region=REGIONS[args.region])
    written = write_sweep(data, out) if out is not None else []
    if partial is not None and partial.exists():
        partial.unlink()
    if args.json:
        print(json.dumps({"trials": data["trials"], "summary": data["summary"]}, allow_nan=False))
        return
    print_sweep(data)
    for path in written:
        print(f"wrote {path}")
