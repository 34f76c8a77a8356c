"""`dexter-drake fusion`: Kalman fusion of the eyes' and the hands' estimates over seeded
inspections; errors in mm per stage; fusion.png and fusion.json in --out (and each trial under
--out/fusion_trials as it finishes)."""

from __future__ import annotations

import contextlib
import json
import sys
from pathlib import Path

from dexter_drake.app.commands.common import (
    batch_command,
    figure_files,
    interrupted_by,
    interrupted_exit_code,
    write_figure,
)


def _kept(args, checkpoint: Path | None) -> str:
    """What an interrupted run leaves: the trials saved in `checkpoint`, which the same command
    reads back instead of running them again."""
    if checkpoint is None:
        return "nothing kept (no --out)"
    from dexter_drake.experiments.fusion import read_checkpoint

    seeds = range(args.seed, args.seed + args.trials)
    kept = sum(read_checkpoint(checkpoint / f"trial_{s}.json", s) is not None for s in seeds)
    if not kept:
        with contextlib.suppress(OSError):
            checkpoint.rmdir()  # only if empty: nothing to continue from
        return f"0 of {args.trials} trials finished, nothing kept"
    return (f"{kept} of {args.trials} trials finished, kept in {checkpoint}; the same command "
            f"continues from them")


def run(args) -> int | None:
    from dexter_drake.app.fusion_plot import fusion_figure
    from dexter_drake.app.report import print_fusion_report
    from dexter_drake.experiments.fusion import ESTIMATORS, fusion

    checkpoint = Path(args.out) / "fusion_trials" if args.out else None

    def experiment(trials, seed, jobs, scheduler, progress):  # trials saved under --out as they finish
        return fusion(trials, seed, jobs, scheduler, progress, checkpoint=checkpoint)
    try:
        out, (report, images) = batch_command(args, experiment, (*figure_files("fusion"), "fusion_trials/"))
    except KeyboardInterrupt:
        print(f"dexter-drake fusion: interrupted{interrupted_by()}: {_kept(args, checkpoint)}",
              file=sys.stderr, flush=True)
        return interrupted_exit_code()
    written = write_figure(lambda data: fusion_figure(data, images), report, out, "fusion") if out else []
    if args.json:  # the per-sample logs stay in fusion.json
        trials = [{k: v for k, v in t.items() if k != "samples"} for t in report["trials"]]
        brief = {**report, "trials": trials}
        print(json.dumps(brief, indent=2))
        return None
    print_fusion_report(report, args.seed, args.trials, ESTIMATORS)
    for path in written:
        print(f"wrote {path}")
    return None
