"""Time the Sec. VI-C classifier and zxing-cpp's Code 39 decode on 640×480 synthetic frames.

    PYTHONPATH=. python scripts/benchmarks/classifier.py [--frames 50] [--sweep]

Prints the median milliseconds per frame for each class at Table I's depths (target ≤ 5 ms for the
classifier); with --sweep, also zxing's read rate for the high patterns against depth.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from dexter_drake.perception.barcodes import FREQUENCY_CLASSES, candidates
from dexter_drake.perception.classifier import classify_barcode
from dexter_drake.perception.decoder import decode_code39
from dexter_drake.perception.synthetic import synthesize_view

TABLE_ONE_DEPTHS_M = (1.0, 0.75, 0.5)


def median_ms(call, frames: int) -> float:
    times = []
    for _ in range(frames):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def timing_table(frames: int) -> None:
    print(f"{'class':8} {'depth m':>7} {'px/T':>6} {'result':>12} {'classify ms':>12}"
          f" {'zxing full ms':>14} {'zxing crop ms':>14} {'decoded':>8}")
    for frequency_class in FREQUENCY_CLASSES:
        patterns = candidates(frequency_class)
        for depth in TABLE_ONE_DEPTHS_M:
            view = synthesize_view(patterns[-1], depth)
            box = (*view.corners_px.min(axis=0), *view.corners_px.max(axis=0))
            result = classify_barcode(view.image, patterns, *view.scanline_px)
            t_classify = median_ms(
                lambda v=view, p=patterns: classify_barcode(v.image, p, *v.scanline_px), frames
            )
            t_full = median_ms(lambda v=view: decode_code39(v.image), frames)
            t_crop = median_ms(lambda v=view, b=box: decode_code39(v.image, b), frames)
            decoded = decode_code39(view.image)
            print(f"{frequency_class:8} {depth:7.2f} {result.px_per_period:6.2f}"
                  f" {result.classified_as:>12} {t_classify:12.2f} {t_full:14.2f}"
                  f" {t_crop:14.2f} {str(decoded):>8}")


def decode_sweep(seeds: int = 10) -> None:
    print("\nzxing-cpp reads of the high patterns (default camera model), per depth:")
    patterns = candidates("high")
    print(f"{'depth m':>7} {'px/module':>9} " + " ".join(f"{p.name:>8}" for p in patterns))
    for depth in np.arange(0.40, 0.561, 0.01):
        reads = [sum(decode_code39(synthesize_view(p, depth, rng=s).image) == p.text
                     for s in range(seeds)) for p in patterns]
        print(f"{depth:7.2f} {837e-3 / depth:9.2f} " + " ".join(f"{r:>5}/{seeds}" for r in reads))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--sweep", action="store_true")
    args = parser.parse_args()
    timing_table(args.frames)
    if args.sweep:
        decode_sweep()


if __name__ == "__main__":
    main()
