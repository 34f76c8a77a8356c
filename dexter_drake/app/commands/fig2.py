"""`dexter-drake fig2`: Fig. 2, the 2-D localizability field with J_v J_v^T error ellipses, as
fig2.png in --out."""

from __future__ import annotations

from dexter_drake.app.commands.common import CommandError, output_dir


def run(args) -> None:
    from dexter_drake.experiments.fig2 import fig2

    out = output_dir(args.out, ("fig2.png",))
    from dexter_drake.app.plots import fig2_figure, save_atomically

    data = fig2()
    try:
        path = save_atomically(fig2_figure(data), out / "fig2.png")
    except OSError as e:
        raise CommandError(f"cannot write to --out {out}: {e.strerror or e}") from None
    print(f"wrote {path} (2-D MoL field, baseline {data['baseline_m']} m, "
          f"{len(data['ellipses'])} J_v J_v^T ellipses)")
