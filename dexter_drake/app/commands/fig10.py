"""`dexter-drake fig10`: Fig. 10, the classification error per frequency class at the three
stages over seeded trials; fig10.png and fig10.json in --out."""

from __future__ import annotations

import json

from dexter_drake.app.commands.common import batch_command, figure_files, write_figure


def run(args) -> None:
    from dexter_drake.app.plots import fig10_figure
    from dexter_drake.app.report import print_fig10
    from dexter_drake.experiments.fig10 import STAGES, fig10, paper_claims

    out, report = batch_command(args, fig10, figure_files("fig10"))
    written = write_figure(fig10_figure, report, out, "fig10") if out else []
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print_fig10(report, STAGES, paper_claims(report))
    for path in written:
        print(f"wrote {path}")
