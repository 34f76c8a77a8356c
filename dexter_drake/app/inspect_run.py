"""`dexter-drake inspect`: one inspection run with its artefacts (report, playback, pictures).

Everything is written into a fresh temporary folder inside DIR and moved into place only when the
run has finished, so an interrupted or failed run leaves nothing half-written in DIR.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import cv2

from dexter_drake.perception.barcodes import candidate_pool


def run_inspect(pattern: str, candidates: list[str] | None, seed: int, out: Path,
                playback: bool = True, progress=None, scenario=None, fixed=frozenset(),
                workspace: bool = False) -> dict:
    """Run the inspection and write report.json, playback.html and PNGs into `out`; the report."""
    from dexter_drake.app.playback import Recorder, start_meshcat
    from dexter_drake.app.plots import inspection_figure, save_atomically
    from dexter_drake.phases.inspection import Inspection

    pool = candidate_pool(pattern, candidates)
    staging = Path(tempfile.mkdtemp(prefix=".inspect-", dir=out))
    try:
        start = time.perf_counter()
        meshcat = start_meshcat() if playback else None
        inspection = Inspection(pattern, pool, seed, meshcat=meshcat, on_progress=progress,
                                stop_when_reliable=True, scenario=scenario, fixed=fixed,
                                workspace=workspace, fusion=True)
        recorder = None
        if meshcat is not None:
            recorder = Recorder(meshcat, inspection.station.visualizer)
            recorder.start()
        report = inspection.run()
        if recorder is not None:
            recorder.save(staging / "playback.html")
        for stage, image in inspection.images.items():
            cv2.imwrite(str(staging / f"left_camera_{stage}.png"), image[..., ::-1])
        save_atomically(inspection_figure(report.to_dict()), staging / "conditioning.png")
        report.wall_s = time.perf_counter() - start
        data = report.to_dict()
        (staging / "report.json").write_text(json.dumps(data, indent=2) + "\n")
        for path in staging.iterdir():
            path.replace(out / path.name)
        return data
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def print_summary(report: dict, file=sys.stdout) -> None:
    print(f"pattern {report['pattern']} ({report['frequency_class']}), candidates "
          f"{', '.join(report['candidates'])}, seed {report['seed']}", file=file)
    loc = report["localization_error_m"]
    print(f"stereo localization error of the box centre: {1e3 * loc:.1f} mm" if loc is not None
          else "stereo localization: not run", file=file)
    g = report["grasp"]
    slip = g.get("max_slip_m")
    if not g["attempted"]:
        print("grasp: not needed (the read on the table was reliable)", file=file)
    else:
        print(f"grasp held: {g['held']}" + (f", max slip {1e3 * slip:.2f} mm" if slip is not None else ""),
              file=file)
    print(f"  {'stage':12s} {'dist m':>7s} {'kappa_m':>8s} {'MoL':>7s} {'px/T':>6s} {'classified':>15s} "
          f"{'correct':>7s} {'zxing':>8s} {'found':>5s} {'corner px':>9s} {'belief mm':>9s}", file=file)
    for s in report["stages"]:
        px = s["px_per_period"] if s["px_per_period"] is not None else s["px_per_period_pinhole"]
        label = s["classified_as"] if s["readable"] else f"({s['reason']})"
        corner = s.get("corner_error_px")
        belief = s.get("label_position_error_m")
        print(f"  {s['name']:12s} {s['distance_m']:7.3f} {s['mom_mean']:8.4f} {s['mol']:7.3f} {px:6.2f} "
              f"{label:>15s} {str(s['correct']):>7s} {str(s['decoded']):>8s} {str(s.get('found')):>5s} "
              f"{'-' if corner is None else f'{corner:.2f}':>9s} "
              f"{'-' if belief is None else f'{1e3 * belief:.2f}':>9s}", file=file)
    print("  (corner px: the found barcode corners' largest distance to the true projection; belief mm:"
          " where the robot believes the label is vs where it is)", file=file)
    if report["failure"]:
        print(f"FAILED: {report['failure']}", file=file)
    elif report["stages"] and report["stages"][-1]["reliable"]:
        print(f"the read was reliable at the {report['stopped_after']} stage: the robot went no closer",
              file=file)
    else:
        print("no stage gave a reliable read", file=file)
    print_fusion(report.get("fusion") or {}, file)
    print(f"wall time {report['wall_s']:.1f} s", file=file)


def print_fusion(fusion: dict, file=sys.stdout) -> None:
    """The eyes-and-hands block of the report (experiments.fusion_observer), one line per stage."""
    if not fusion.get("stages"):
        if fusion.get("reason"):
            print(f"eyes-and-hands fusion not run: {fusion['reason']}", file=file)
        return

    def mm(value):
        return "   n/a" if value is None else f"{1e3 * value:6.2f}"
    print("eyes-and-hands estimate of M (label's right-side midpoint), error mm (sigma mm):", file=file)
    for s in fusion["stages"]:
        print(f"  {s['name']:12s} eyes {mm(s['error_visual_m'])} ({mm(s['sigma_visual_m'])})  hands "
              f"{mm(s['error_kinematic_m'])} ({mm(s['sigma_kinematic_m'])})  fused {mm(s['error_fused_m'])} "
              f"({mm(s['sigma_fused_m'])})", file=file)
    size = fusion["size"]
    if size.get("estimate_m") is not None:
        print(f"  box width along the squeeze axis: {mm(size['estimate_m'])} +- {mm(size['sigma_m'])} mm "
              f"(true {mm(size['true_m'])})", file=file)
