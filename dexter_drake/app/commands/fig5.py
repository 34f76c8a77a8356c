"""`dexter-drake fig5`: Fig. 5, kappa_m of both arms under phi_cg over seeded box poses; the trial
table and the paper's claims, or the trials as JSON; fig5.png and fig5.json in --out."""

from __future__ import annotations

import json

from dexter_drake.app.commands.common import (
    output_dir,
    positive,
    seed_of,
    write_all,
    write_json_atomically,
)

# The keys `fig5 --json` prints per trial.
FIG5_JSON_KEYS = ("seed", "held", "reason", "max_slip_m", "residual_N", "residual_Nm", "lift_m", "t",
                  "mom_left", "mom_right", "mom_mean")


def run(args) -> None:
    from dexter_drake.app.report import print_fig5
    from dexter_drake.experiments.fig5 import fig5, without_nan

    positive(args, "trials", "jobs", "duration")
    seed = seed_of(args)
    out = output_dir(args.out, ("fig5.png", "fig5.json")) if args.out else None
    data = fig5(args.trials, seed, args.jobs, args.duration, args.scheduler, progress=True)
    data = without_nan(data)
    if out is not None:
        from dexter_drake.app.plots import fig5_figure, save_atomically

        figure = fig5_figure(data)
        png, written = write_all(out, {"fig5.png": lambda path: save_atomically(figure, path),
                                       "fig5.json": lambda path: write_json_atomically(data, path)})
    if args.json:
        trials = [{k: r[k] for k in FIG5_JSON_KEYS} for r in data["trials"]]
        print(json.dumps({"trials": trials}, allow_nan=False))
        return
    print_fig5(data)
    if out is not None:
        print(f"wrote {png} and {written}")
