"""The `fusion` command's figure: errors with their ±2σ bands over time, and the covariance
ellipses of eyes, hands and their fusion drawn on the left camera's views at the three stages."""

from __future__ import annotations

import numpy as np

from dexter_drake.app.plots import Ellipse, plt
from dexter_drake.dexter.cameras import CENTER_PX, FOCAL_PX

COLOURS = {"visual": "tab:blue", "kinematic": "tab:orange", "fused": "tab:green"}
ELLIPSE_MAGNIFICATION = 20.0  # the 2σ ellipses are tiny at image scale (the eyes: σ_v ≈ 0.05 px)


def image_covariance(p_W: np.ndarray, R: np.ndarray, X_WC: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pixel (u, v) of p_W in camera C and the 2 × 2 pixel covariance of a 3-D covariance R:
    J = (f/z) [[1, 0, −x/z], [0, 1, −y/z]] R_CW at p_C = (x, y, z)."""
    X_CW = np.linalg.inv(np.asarray(X_WC))
    x, y, z = X_CW[:3, :3] @ np.asarray(p_W) + X_CW[:3, 3]
    J = (FOCAL_PX / z) * np.array([[1.0, 0.0, -x / z], [0.0, 1.0, -y / z]]) @ X_CW[:3, :3]
    pixel = np.array([FOCAL_PX * x / z + CENTER_PX[0], FOCAL_PX * y / z + CENTER_PX[1]])
    return pixel, J @ np.asarray(R) @ J.T


def _ellipse(axes, centre, cov, colour, label):
    values, vectors = np.linalg.eigh(cov)
    values = np.maximum(values, 0.0)
    angle = np.degrees(np.arctan2(vectors[1, -1], vectors[0, -1]))
    width, height = 2 * 2 * ELLIPSE_MAGNIFICATION * np.sqrt(values[::-1])
    axes.add_patch(Ellipse(centre, width, height, angle=angle, fill=False, color=colour, lw=1.5, label=label))


def fusion_figure(report: dict, images: dict):
    """Top: the first trial's signed error of M along x, y, z (world) for each estimator, with its
    ±2σ band. Bottom: the left camera's view at each stage with the 2σ ellipses (magnified)."""
    trial = next((t for t in report["trials"] if t.get("samples")), None)
    figure, axes = plt.subplots(2, 3, figsize=(13.0, 7.6))
    if trial is None:
        figure.suptitle("no trial with fusion samples")
        return figure
    samples = trial["samples"]
    for k, name in enumerate("xyz"):
        panel = axes[0, k]
        for estimator, colour in COLOURS.items():
            rows = [s for s in samples if estimator in s and s["phase"] != "table"]
            if not rows:
                continue
            t = np.array([s["t"] for s in rows])
            error = np.array([s[estimator]["p_W"][k] - s["true"][k] for s in rows]) * 1e3
            sigma = np.array([np.sqrt(s[estimator]["R"][k][k]) for s in rows]) * 1e3
            style = {"visual": dict(ls="", marker="o", ms=3), "kinematic": dict(lw=0.8),
                     "fused": dict(lw=1.6)}[estimator]
            panel.plot(t, error, color=colour, label=estimator, **style)
            panel.fill_between(t, -2 * sigma, 2 * sigma, color=colour, alpha=0.15, lw=0)
        panel.axhline(0.0, color="k", lw=0.5)
        panel.set_xlabel("simulated time (s)")
        panel.set_ylabel(f"error of M along {name}_W (mm)")
        panel.set_title(f"{name}: error and ±2σ (seed {trial['seed']})")
    axes[0, 0].legend(fontsize=8)
    for k, stage in enumerate(("table", "manipulable", "acute")):
        panel = axes[1, k]
        panel.set_axis_off()
        sample = next((s for s in samples if s.get("read") == stage), None)
        if stage in images:
            panel.imshow(images[stage])
        if sample is None or "X_WL" not in sample:
            panel.set_title(f"{stage}: no visual fix")
            continue
        for estimator, colour in COLOURS.items():
            if estimator in sample:
                fix = sample[estimator]
                pixel, cov = image_covariance(fix["p_W"], fix["R"], sample["X_WL"])
                _ellipse(panel, pixel, cov, colour, estimator)
        panel.set_title(f"{stage}: 2σ ellipses ×{ELLIPSE_MAGNIFICATION:g}", fontsize=9)
    axes[1, 0].legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    return figure
