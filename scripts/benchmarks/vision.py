"""Time Dexter's stereo render and the Sec. VI-C classifier on rendered 640×480 frames.

    PYTHONPATH=. python scripts/benchmarks/vision.py [--frames 30]

Prints medians: ms per stereo render (both cameras, RenderEngineVtk; the head is nudged by 1 µrad
between frames so the sensors' cached images are invalidated and really re-rendered), ms per
`capture_stereo` (render + the NTSC camera model on both images), and ms per classifier frame
(`classify_label` on the rendered left image) for a pattern of each class on the table.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import capture_stereo, classify_label, render


def median_ms(call, frames: int) -> float:
    times = []
    for k in range(frames):
        start = time.perf_counter()
        call(k)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    args = parser.parse_args()

    station = build_station(Scenario(cameras=True))
    context = station.create_context()
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    q0 = plant.GetPositions(plant_context, station.indices.head).copy()

    def nudge(k: int) -> None:
        plant.SetPositions(plant_context, station.indices.head, q0 + [1e-6 * (k % 2), 0.0])

    def stereo_render(k: int) -> None:
        nudge(k)
        render(station, context, "left_camera")
        render(station, context, "right_camera")

    def stereo_capture(k: int) -> None:
        nudge(k)
        capture_stereo(station, context, rng=k)

    stereo_render(1)  # warm up the renderer
    print(f"stereo render (2 x 640x480, VTK):       {median_ms(stereo_render, args.frames):7.2f} ms")
    print(f"capture_stereo (render + camera model): {median_ms(stereo_capture, args.frames):7.2f} ms")
    for name in ("LOW-1", "A", "ROBOT"):
        labelled = build_station(Scenario(cameras=True, barcode=name))
        labelled_context = labelled.create_context()
        left, _ = capture_stereo(labelled, labelled_context)
        result = classify_label(labelled, labelled_context, left)
        ms = median_ms(lambda _, s=labelled, c=labelled_context, im=left: classify_label(s, c, im),
                       args.frames)
        outcome = result.classified_as + (f" ({result.reason})" if result.reason else "")
        print(f"classifier, {name:6s} on the table:       {ms:7.2f} ms  -> {outcome}, "
              f"{result.px_per_period:.2f} px/period")


if __name__ == "__main__":
    main()
