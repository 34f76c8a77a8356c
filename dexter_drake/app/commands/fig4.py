"""`dexter-drake fig4`: Fig. 4(c, d), top-down arm and box trajectories of two seeded trials under
phi_cg, as fig4.png in --out."""

from __future__ import annotations

from dexter_drake.app.commands.common import CommandError, output_dir, positive, seed_of


def run(args) -> None:
    from dexter_drake.app.plots import fig4_figure, save_atomically
    from dexter_drake.experiments.fig4 import fig4

    positive(args, "duration", "jobs")
    seed = seed_of(args)
    out = output_dir(args.out, ("fig4.png",))
    data = fig4(seed, trials=2, jobs=args.jobs, cg_duration=args.duration, progress=True)
    try:
        path = save_atomically(fig4_figure(data), out / "fig4.png")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    states = ", ".join(f"trial {t['seed']} {'held' if t['held'] else 'failed: ' + t['reason']}"
                       for t in data["trials"])
    print(f"wrote {path} (top-down arms and box under phi_cg: {states})")
