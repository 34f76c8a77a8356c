"""`dexter-drake fig6`: Fig. 6, the MoL under phi_R3 <| phi_wc one- and two-handed; fig6.png and
fig6.json in --out."""

from __future__ import annotations

import json

from dexter_drake.app.commands.common import figure_files, output_dir, write_figure


def run(args) -> None:
    from dexter_drake.app.plots import fig6_figure
    from dexter_drake.app.report import print_fig6
    from dexter_drake.experiments.fig6 import fig6

    out = output_dir(args.out, figure_files("fig6")) if args.out else None
    report = fig6()
    written = write_figure(fig6_figure, report, out, "fig6") if out else []
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print_fig6(report)
    for path in written:
        print(f"wrote {path}")
