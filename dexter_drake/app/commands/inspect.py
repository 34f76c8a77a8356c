"""`dexter-drake inspect`: one inspection run (localize, grasp, condition, read the barcode) with
its artefacts in --out: report.json, playback.html, the left camera's image at each stage and
conditioning.png.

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

from dexter_drake.app.commands.common import CommandError, output_dir, seed_of


def run_inspect(pattern: str, candidates: list[str] | None, seed: int, out: Path,
                playback: bool = True, progress=None, scenario=None, fixed=frozenset(),
                workspace: bool = False) -> dict:
    """Run the inspection and write report.json, playback.html and PNGs into `out`; the report."""
    import cv2

    from dexter_drake.app.playback import Recorder, start_meshcat
    from dexter_drake.app.plots import inspection_figure, save_atomically
    from dexter_drake.perception.barcodes import candidate_pool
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


def run(args) -> None:
    from dexter_drake.app.report import print_summary
    from dexter_drake.dexter.scenario import load_scenario_and_fields
    from dexter_drake.perception.barcodes import candidate_pool

    base, fixed = load_scenario_and_fields(args.scenario) if args.scenario else (None, frozenset())
    pattern = args.pattern or (base.barcode if base is not None else "ROBOT")
    seed = seed_of(args, base.seed if base is not None and "seed" in fixed else 0)
    try:
        candidates = args.candidates.split(",") if args.candidates else None
        candidate_pool(pattern, candidates)
    except ValueError as e:
        raise CommandError(str(e)) from None
    out = output_dir(args.out)

    def progress(message: str) -> None:
        print(f"[inspect] {message}", file=sys.stderr, flush=True)

    report = run_inspect(pattern, candidates, seed, out, playback=not args.no_playback,
                         progress=progress, scenario=base, fixed=fixed, workspace=args.seed is not None)
    print_summary(report)
    print(f"wrote {out / 'report.json'}" + ("" if args.no_playback else f", {out / 'playback.html'}"))
