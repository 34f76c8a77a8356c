"""Figures drawn from the experiments' plain data (matplotlib, Agg); no physics here.

`save_atomically` writes to a temporary file beside the target and renames it, so a failed or
interrupted write never leaves a half-written image.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402


def save_atomically(figure, path: Path, dpi: int = 110) -> Path:
    """Save `figure` as PNG at `path` via a temporary file in the same folder and a rename."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    try:
        figure.savefig(temporary, dpi=dpi, format="png")
        os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 → what a plain open() would give
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return path


def fig2_figure(data: dict, ellipse_scale: float | None = None):
    """Fig. 2: the relative MoL field (log grey scale, white = precise) with J_v J_vᵀ ellipses."""
    x, z = np.array(data["x"]), np.array(data["z"])
    field = np.log10(np.maximum(np.array(data["mol_relative"]), 1e-4))
    figure, axes = plt.subplots(figsize=(6.4, 5.6))
    image = axes.imshow(field, origin="lower", extent=(x[0], x[-1], z[0], z[-1]), cmap="gray",
                        vmin=-4, vmax=0, aspect="equal")
    figure.colorbar(image, ax=axes, label="log10 relative MoL  sqrt(det(G^T G))")
    largest = max(e["semi_axes_m"][0] for e in data["ellipses"])
    scale = ellipse_scale or 0.18 / largest
    for e in data["ellipses"]:
        cx, cz = e["center_m"]
        a, b = (scale * s for s in e["semi_axes_m"])
        axes.add_patch(Ellipse((cx, cz), 2 * a, 2 * b, angle=np.degrees(e["major_axis_angle_rad"]),
                               fill=False, edgecolor="tab:red", linewidth=1.4))
        axes.plot(cx, cz, "+", color="tab:red", markersize=8)
    cams = np.array(data["cameras"])
    axes.plot(cams[:, 0], cams[:, 1], "s", color="tab:blue", markersize=6, label="cameras")
    axes.set_xlabel("lateral x (m)")
    axes.set_ylabel("forward z (m)")
    axes.set_title(f"Fig. 2: localizability field, baseline {data['baseline_m']:.2f} m\n"
                   f"ellipses: J_v J_v^T (shape and relative size, x{scale:.3g})", fontsize=10)
    axes.legend(loc="upper right", fontsize=8)
    figure.tight_layout()
    return figure


def inspection_figure(report: dict):
    """κ_m of each arm and their mean, and the label's MoL, over an inspection run, with its phases."""
    import matplotlib.pyplot as plt

    series = report["series"]
    t = series["t"]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.plot(t, series["mom_left"], lw=1, label="left arm")
    top.plot(t, series["mom_right"], lw=1, label="right arm")
    top.plot(t, series["mom_mean"], lw=2, color="k", label="mean (φ_kc's objective)")
    top.set_ylabel("κ_m = √det(J Jᵀ)")
    top.legend(loc="lower right", fontsize=8)
    bottom.semilogy(t, series["mol"], color="tab:purple", lw=1.5)
    bottom.set_ylabel("MoL of the label (rad²/m²)")
    bottom.set_xlabel("time (s)")
    for axis in (top, bottom):
        for phase in series["phases"]:
            axis.axvline(phase["t"], color="0.7", lw=0.8, ls="--")
    for phase in series["phases"]:
        top.text(phase["t"], top.get_ylim()[1], f" {phase['law']}", va="top", fontsize=7, color="0.4")
    top.set_title(f"Inspection of {report['pattern']} (seed {report['seed']})")
    figure.tight_layout()
    return figure
