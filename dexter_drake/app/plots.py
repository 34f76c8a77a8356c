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


FIG10_STAGES = ("table", "manipulable", "acute")
FIG10_STAGE_LABELS = ("on the table", "after phi_R2 <| phi_wc", "after phi_R3 <| phi_wc")


def fig10_figure(data: dict):
    """Fig. 10: classification error (%) of each frequency class at the three stages, as bars."""
    classes = ("low", "medium", "high")
    colors = ("0.85", "0.55", "0.2")
    figure, axes = plt.subplots(figsize=(6.4, 4.2))
    x = np.arange(len(FIG10_STAGES))
    width = 0.26
    for k, (cls, color) in enumerate(zip(classes, colors, strict=True)):
        errors = [100 * (data["error"][cls][s] if data["error"][cls][s] is not None else np.nan)
                  for s in FIG10_STAGES]
        axes.bar(x + (k - 1) * width, errors, width, color=color, edgecolor="black", label=cls)
    distances = data["distance_m"]
    axes.set_xticks(x, [f"{label}\n{100 * distances[s]:.0f} cm" if distances[s] is not None else label
                        for label, s in zip(FIG10_STAGE_LABELS, FIG10_STAGES, strict=True)], fontsize=8)
    axes.set_ylabel("classification error (%)")
    axes.set_ylim(0, 105)
    axes.set_title(f"Fig. 10: classification error by frequency class ({data['trials']} trials, "
                   f"{data.get('reads_per_bar', {}).get('low', '?')} reads per bar)", fontsize=10)
    axes.legend(title="frequency", fontsize=8)
    figure.tight_layout()
    return figure


ARM_COLOURS = {"left": "tab:blue", "right": "tab:red"}


def fig5_figure(data: dict):
    """Fig. 5: κ_m of each arm and their mean under φ_cg — per trial light, averaged over the held
    trials bold (the paper plots the average of 6 trials)."""
    figure, axes = plt.subplots(figsize=(7.0, 4.4))
    series = (("mom_left", "left arm", "tab:blue"), ("mom_right", "right arm", "tab:red"),
              ("mom_mean", "mean of both", "black"))
    for trial in data["trials"]:
        if not trial["held"]:
            continue
        for key, _, colour in series:
            axes.plot(trial["t"], trial[key], color=colour, alpha=0.25, linewidth=0.8)
    average = data["average"]
    for key, label, colour in series:
        if average["t"]:
            axes.plot(average["t"], average[key], color=colour, linewidth=2.2, label=label)
    held = average["trials"]
    failed = len(data["trials"]) - held
    axes.set_xlabel("time under φ_cg (s)")
    axes.set_ylabel("MoM  κ_m = sqrt(det(J J^T))")
    axes.set_title(f"Fig. 5: manipulability under φ_cg = φ_R2 ◁ φ_wc, average of {held} held trial(s)"
                   + (f", {failed} failed" if failed else ""), fontsize=10)
    axes.legend(loc="lower right", fontsize=8)
    axes.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _box_outline(x: float, y: float, yaw: float, size) -> np.ndarray:
    """The box's footprint corners (5 × 2, closed) at (x, y, yaw)."""
    hx, hy = size[0] / 2, size[1] / 2
    corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
    c, s = np.cos(yaw), np.sin(yaw)
    return corners @ np.array([[c, s], [-s, c]]) + [x, y]


def fig4_figure(data: dict, poses: int = 30):
    """Fig. 4(c, d): top-down (x–y) arms (shoulder → elbow → wrist) and box, light to dark in time;
    about `poses` evenly spaced samples per trial, the last one always drawn."""
    trials = data["trials"]
    figure, axes = plt.subplots(1, len(trials), figsize=(5.2 * len(trials), 5.0), squeeze=False)
    for ax, trial, letter in zip(axes[0], trials, "cdefgh", strict=False):
        n = max(len(trial["box"]), 1)
        for k in sorted({*range(0, n, max(1, n // poses)), n - 1}):
            shade = 0.15 + 0.85 * k / max(n - 1, 1)  # light → dark
            for side, colour in ARM_COLOURS.items():
                if k < len(trial["arms"].get(side, [])):
                    line = np.array(trial["arms"][side][k])
                    ax.plot(line[:, 1], line[:, 0], "-o", color=colour, alpha=shade, linewidth=1.0,
                            markersize=2.5)
            if k < len(trial["box"]):
                x, y, yaw = trial["box"][k]
                outline = _box_outline(x, y, yaw, data["box_size"])
                ax.plot(outline[:, 1], outline[:, 0], color="0.2", alpha=shade, linewidth=0.8)
        ax.set_aspect("equal")
        ax.invert_xaxis()  # y to the left, as seen from above, robot at the bottom
        ax.set_xlabel("y (m), robot's left at left")
        ax.set_ylabel("x (m), forward")
        state = "held" if trial["held"] else f"FAILED: {trial['reason']}"
        ax.set_title(f"({letter}) trial {trial['seed']}: {state}", fontsize=9)
        ax.grid(alpha=0.3)
    figure.suptitle("Fig. 4: top-down arm and box trajectories under φ_cg (light → dark in time)",
                    fontsize=10)
    figure.tight_layout()
    return figure


def fig6_figure(data: dict):
    """Fig. 6: MoL under phi_R3 <| phi_wc, (a) one-handed small object, (b) two-handed box."""
    figure, panels = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for axes, key, title in ((panels[0], "one_handed", "(a) small object, one hand"),
                             (panels[1], "two_handed", "(b) box, two hands")):
        series = data[key]
        if series["t"]:
            axes.plot(series["t"], series["mol"], color="black")
        else:
            axes.text(0.5, 0.5, series.get("note", "no data"), ha="center", va="center", wrap=True,
                      fontsize=8, transform=axes.transAxes)
        axes.set_xlabel("time under phi_R3 <| phi_wc (s)")
        axes.set_ylabel("MoL  sqrt(det(G^T G))")
        axes.set_title(title, fontsize=10)
    figure.suptitle("Fig. 6: measure of localizability under phi_R3 <| phi_wc", fontsize=10)
    figure.tight_layout()
    return figure


def success_map_figure(points: list[dict], workspace: dict, title: str, key: str = "held",
                       reach_maps: list[dict] = ()):
    """Top-down map (y across, x up, as seen from above with the robot at the bottom) of box
    placements: each box centre with a tick along its +x axis (its yaw), green where `key` is true,
    red where not; the stated workspace's x–y rectangle dashed; the region out of reach at each
    yaw of `map_yaws` where `reach_maps` (`dexter.workspace.out_of_reach_map` over `map_bounds`)
    gives it. One panel per distinct yaw when there are at most three (a grid), else one panel."""
    yaws = sorted({round(p["yaw"], 6) for p in points})
    panels = [[p for p in points if round(p["yaw"], 6) == yaw] for yaw in yaws] if len(yaws) <= 3 \
        else [points]
    figure, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.6), squeeze=False)
    (x0, x1), (y0, y1) = workspace["x"], workspace["y"]
    for axis, group in zip(axes[0], panels, strict=True):
        for p in group:
            ok = bool(p.get(key))
            colour = "tab:green" if ok else "tab:red"
            axis.plot(p["y"], p["x"], "o" if ok else "x", color=colour, ms=7, mew=2)
            axis.plot([p["y"], p["y"] + 0.015 * np.sin(p["yaw"])],
                      [p["x"], p["x"] + 0.015 * np.cos(p["yaw"])], color=colour, lw=1.5)
        axis.plot([y0, y1, y1, y0, y0], [x0, x0, x1, x1, x0], "k--", lw=1, label="stated workspace")
        panel_yaws = sorted({round(p["yaw"], 6) for p in group})
        wanted = panel_yaws if len(panel_yaws) == 1 else [workspace["yaw"][0], workspace["yaw"][1]]
        for reach in reach_maps:
            if any(abs(reach["yaw"] - yaw) < 1e-6 for yaw in wanted):
                _draw_out_of_reach(axis, reach, filled=len(panel_yaws) == 1)
        axis.set_xlabel("y (m, robot's left +)")
        axis.set_ylabel("x (m, away from the robot)")
        axis.invert_xaxis()
        axis.set_aspect("equal")
        axis.grid(alpha=0.3)
        if len(panels) > 1:
            axis.set_title(f"yaw {group[0]['yaw']:+.2f} rad")
    held = sum(bool(p.get(key)) for p in points)
    figure.suptitle(f"{title}: {held}/{len(points)} {key}")
    figure.tight_layout()
    return figure


def map_bounds(workspace: dict) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x and y ranges (m) a success map shows: the workspace's, 5 cm wider on every side."""
    (x0, x1), (y0, y1) = workspace["x"], workspace["y"]
    return (x0 - 0.05, x1 + 0.05), (y0 - 0.05, y1 + 0.05)


def map_yaws(points: list[dict], workspace: dict) -> list[float]:
    """The yaws whose reach boundary `success_map_figure` draws: each panel's yaw where there are at
    most three, else the workspace's two extreme yaws."""
    yaws = sorted({round(p["yaw"], 6) for p in points})
    return yaws if len(yaws) <= 3 else [workspace["yaw"][0], workspace["yaw"][1]]


def _draw_out_of_reach(axis, reach: dict, filled: bool) -> None:
    """Where no grasp height brings both wrists within reach (`reach`: a
    `dexter.workspace.out_of_reach_map`), shaded (or its boundary only, labelled with the yaw)."""
    x, y, out = (np.array(reach[k], dtype=float) for k in ("x", "y", "out_of_reach"))
    if not out.any():
        return
    if filled:
        axis.contourf(y, x, out, levels=[0.5, 1.5], colors=["0.6"], alpha=0.35)
        axis.contour(y, x, out, levels=[0.5], colors=["0.4"], linewidths=1)
        axis.text(y.min() + 0.005, x.max() - 0.01, "out of reach", fontsize=8, color="0.3", ha="left",
                  va="top")
    else:
        axis.contour(y, x, out, levels=[0.5], colors=["0.4"], linewidths=1, linestyles=":")
        axis.plot([], [], ":", color="0.4", lw=1, label=f"beyond: out of reach at yaw {reach['yaw']:+.2f}")
        axis.legend(loc="lower left", fontsize=7)


def workspace_figure(data: dict, reach_maps: list[dict] = ()):
    """The measured grasp workspace (experiments.workspace): held / failed per grid pose."""
    return success_map_figure(data["poses"], data["workspace"],
                              f"grasp and lift, {data['cg_duration_s']:g} s of phi_cg", reach_maps=reach_maps)


def grasp_map_figure(data: dict):
    """The seeded random grasp map (scripts/measure_grasp_map.py): left, each pose top-down as
    `success_map_figure` draws it (green held, red failed, a tick along the box's +x for its yaw,
    the stated workspace dashed; a failure labelled with its stage); right, each trial's largest
    slip in the palms against its yaw, with the 5 mm line that counts as slipped."""
    points, workspace, summary = data["poses"], data["workspace"], data["summary"]
    figure, (top, slip) = plt.subplots(1, 2, figsize=(10.0, 4.8), gridspec_kw={"width_ratios": [1.0, 1.2]})
    (x0, x1), (y0, y1) = workspace["x"], workspace["y"]
    for p in points:
        ok = bool(p["held"])
        colour = "tab:green" if ok else "tab:red"
        top.plot(p["y"], p["x"], "o" if ok else "x", color=colour, ms=4 if ok else 8, mew=2)
        top.plot([p["y"], p["y"] + 0.012 * np.sin(p["yaw"])], [p["x"], p["x"] + 0.012 * np.cos(p["yaw"])],
                 color=colour, lw=1)
        if not ok:
            top.annotate(p.get("stage") or "?", (p["y"], p["x"]), xytext=(4, 4), textcoords="offset points",
                         fontsize=7, color="tab:red")
    top.plot([y0, y1, y1, y0, y0], [x0, x0, x1, x1, x0], "k--", lw=1)
    top.set_xlabel("y (m, robot's left +)")
    top.set_ylabel("x (m, away from the robot)")
    top.invert_xaxis()
    top.set_aspect("equal")
    top.xaxis.set_major_locator(plt.MaxNLocator(5))
    top.grid(alpha=0.3)
    top.set_title("box poses (tick: the box's +x)", fontsize=9)
    finite = [p for p in points if p["max_slip_m"] is not None and np.isfinite(p["max_slip_m"])]
    for ok, colour, marker in ((True, "tab:green", "o"), (False, "tab:red", "x")):
        group = [p for p in finite if bool(p["held"]) == ok]
        slip.plot([p["yaw"] for p in group], [1e3 * p["max_slip_m"] for p in group], marker, color=colour,
                  ms=4, label="held" if ok else "failed")
    slip.axhline(1e3 * summary["slip_max_m"], color="tab:red", lw=0.8, ls="--", label="slip limit")
    slip.set_xlabel("yaw (rad)")
    slip.set_ylabel("largest slip in the palms under phi_cg (mm)")
    slip.grid(alpha=0.3)
    slip.legend(loc="upper right", fontsize=8)
    low, high = summary["ci95"]
    poses = "given poses (" if data["seed"] is None else f"seeded poses (seed {data['seed']}, "
    figure.suptitle(f"grasp and lift at {summary['trials']} of {data['drawn']} {poses}"
                    f"{data['cg_duration_s']:g} s of phi_cg): "
                    f"{summary['held']}/{summary['trials']} held, 95 % CI {100 * low:.1f}-{100 * high:.1f} %",
                    fontsize=10)
    figure.tight_layout()
    return figure


def grasp_contacts_figure(traces: list[dict]):
    """Each failed grasp run again with its contacts read (`experiments.grasp_contacts`), one row
    per trace: left, each hand's squeeze and the contact force from each hand link against time
    (0 at wrench closure, or at the reach's end for a grasp that did not close; from 0.5 s before);
    right, the box's displacement in each palm since then and, dotted, the net residual moment
    beside φ_wc's bound."""
    figure, axes = plt.subplots(len(traces), 2, figsize=(10.0, 3.0 * len(traces)), squeeze=False)
    for (forces, motion), trace in zip(axes, traces, strict=True):
        trial, samples = trace["trial"], trace["samples"]
        closure = trial["closure_time"]
        t0 = closure if closure is not None and np.isfinite(closure) else trial["reach_time"] or 0.0
        samples = [s for s in samples if s["t"] >= t0 - 0.5]  # from just before closure (or φ_wc)
        t = np.array([s["t"] for s in samples]) - t0
        for side, style in (("left", "-"), ("right", "--")):
            forces.plot(t, [s["squeeze_N"][side] for s in samples], style, color="black", lw=1.5,
                        label=f"{side} squeeze")
        links = sorted({k for s in samples for k in s["links_N"]})
        for link in links:
            forces.plot(t, [s["links_N"].get(link, 0.0) for s in samples], lw=0.8,
                        ls="-" if link.startswith("left") else "--", label=link)
        forces.axvline(0.0, color="grey", lw=0.8)
        forces.set_ylabel("force (N)")
        forces.legend(loc="upper left", fontsize=6, ncol=2)
        start = next((s for s in samples if s["t"] >= t0 - 1e-9), samples[0])
        for side, style in (("left", "-"), ("right", "--")):
            moved = [1e3 * float(np.linalg.norm(np.subtract(s["p_PO"][side], start["p_PO"][side])))
                     for s in samples]
            motion.plot(t, moved, style, color="tab:purple", label=f"box in the {side} palm (mm)")
        motion.plot(t, [10.0 * s.get("residual_Nm", np.nan) for s in samples], ":", color="tab:orange",
                    label="residual moment (N·m × 10)")
        if trace.get("bounds"):
            motion.axhline(10.0 * trace["bounds"][1], color="tab:orange", lw=0.8, ls="--",
                           label="phi_wc's moment bound (× 10)")
        motion.axvline(0.0, color="grey", lw=0.8)
        motion.set_ylim(bottom=0.0)
        motion.legend(loc="upper left", fontsize=7)
        x, y, yaw = trace["pose"]
        forces.set_title(f"x {x:.3f} y {y:+.3f} yaw {yaw:+.3f}: {trial['reason'][:70]}", fontsize=8)
    for axis in axes[-1]:
        axis.set_xlabel("t (s) from wrench closure (or the reach's end)")
    figure.tight_layout()
    return figure


def reach_figure(data: dict):
    """`dexter-drake reach`: κ_m of the task frames, c_rom and each task's error against time."""
    t = np.array(data["t"])
    figure, axes = plt.subplots(3, 1, figsize=(6.4, 6.4), sharex=True)
    axes[0].plot(t, data["mom"], color="tab:blue")
    axes[0].set_ylabel("mean κ_m")
    axes[1].plot(t, data["c_rom"], color="tab:green")
    axes[1].set_ylabel("c_rom")
    for task in data["tasks"]:
        axes[2].semilogy(t, np.maximum(task["errors_m"], 1e-9), label=task["frame"])
    axes[2].axhline(data["tolerance_m"], color="grey", lw=0.8, ls="--", label="tolerance")
    axes[2].set_ylabel("position error (m)")
    axes[2].set_xlabel("t (s)")
    axes[2].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{Path(data['model']).name}: {data['law']}"  # the file, not this machine's path
                      f" — {'converged' if data['converged'] else 'not converged'}")
    figure.tight_layout()
    return figure
