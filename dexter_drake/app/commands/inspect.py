"""`dexter-drake inspect`: one inspection run (localize, grasp, condition, read the barcode) with
its artefacts in --out: report.json, playback.html, the left camera's image at each stage and
conditioning.png.

Everything is written into a fresh staging folder (``.inspect-*``) inside DIR and moved into place
only when the run has finished, so an interrupted or failed run leaves nothing half-written in
DIR; the artefacts of an earlier run that this one does not write (a stage's image, playback.html)
are removed then, so DIR never mixes two runs. The run holds DIR's lock (`common.out_lock`): a
second run into the same DIR is refused while the first lasts, and staging folders left by a run
that was killed are removed when the next run takes the lock.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

from dexter_drake.app.commands.common import CommandError, out_lock, output_dir, seed_of

STAGING_PREFIX = ".inspect-"
ARTEFACTS = ("report.json", "playback.html", "conditioning.png", "left_camera_*.png")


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
    staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
    try:
        start = time.perf_counter()
        meshcat = start_meshcat() if playback else None
        inspection = Inspection(pattern, pool, seed, meshcat=meshcat, on_progress=progress,
                                stop_when_reliable=True, scenario=scenario, fixed=fixed,
                                workspace=workspace, fusion=True, fusion_at_reads_only=True)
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
        move_into_place(staging, out)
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
    out = output_dir(args.out, ARTEFACTS[:3])

    def progress(message: str) -> None:
        print(f"[inspect] {message}", file=sys.stderr, flush=True)

    with out_lock(out, "inspect"):
        remove_stale_staging(out, progress)
        report = run_inspect(pattern, candidates, seed, out, playback=not args.no_playback,
                             progress=progress, scenario=base, fixed=fixed,
                             workspace=args.seed is not None)
    print_summary(report)
    for path in written_artefacts(out):
        print(f"wrote {path}")


def written_artefacts(out: Path) -> list[Path]:
    """The run's files in `out` once `move_into_place` has put them there (it removed an earlier
    run's others): report.json, playback.html, conditioning.png and each left_camera_<stage>.png."""
    return [path for pattern in ARTEFACTS for path in sorted(out.glob(pattern)) if path.is_file()]


def move_into_place(staging: Path, out: Path) -> None:
    """Move the files of `staging` into `out`, first removing an earlier run's artefacts
    (`ARTEFACTS`) that they do not replace, so that `out` holds one run's files."""
    written = {path.name for path in staging.iterdir()}
    for pattern in ARTEFACTS:
        for old in out.glob(pattern):
            if old.name not in written and old.is_file():
                old.unlink()
    for path in staging.iterdir():
        path.replace(out / path.name)


def remove_stale_staging(out: Path, progress=None) -> list[Path]:
    """Remove the staging folders in `out` left by inspect runs that were killed; the caller holds
    `out`'s lock, so no running inspection owns one. The folders removed."""
    stale = sorted(p for p in out.glob(f"{STAGING_PREFIX}*") if p.is_dir() and not p.is_symlink())
    for folder in stale:
        shutil.rmtree(folder, ignore_errors=True)
        if progress is not None:
            progress(f"removed {folder}, the staging folder of an interrupted run")
    return stale
