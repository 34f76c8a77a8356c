"""`dexter-drake fusion`: Kalman fusion of the eyes' and the hands' estimates over seeded
inspections; errors in mm per stage; fusion.png and fusion.json in --out (and each trial under
--out/fusion_trials as it finishes)."""

from __future__ import annotations

import json
from pathlib import Path

from dexter_drake.app.commands.common import batch_command, write_figure


def run(args) -> None:
    from dexter_drake.app.fusion_plot import fusion_figure
    from dexter_drake.app.report import print_fusion_report
    from dexter_drake.experiments.fusion import ESTIMATORS, fusion

    def experiment(trials, seed, jobs, scheduler, progress):  # trials saved under --out as they finish
        checkpoint = Path(args.out) / "fusion_trials" if args.out else None
        return fusion(trials, seed, jobs, scheduler, progress, checkpoint=checkpoint)
    out, (report, images) = batch_command(args, experiment)
    written = write_figure(lambda data: fusion_figure(data, images), report, out, "fusion") if out else []
    if args.json:  # the per-sample logs stay in fusion.json
        trials = [{k: v for k, v in t.items() if k != "samples"} for t in report["trials"]]
        brief = {**report, "trials": trials}
        print(json.dumps(brief, indent=2))
        return
    print_fusion_report(report, args.seed, args.trials, ESTIMATORS)
    for path in written:
        print(f"wrote {path}")
