"""How close to bring the object: the decision the paper proposes at the end of Sec. VI-C.

"If the spatial frequency of the test patterns is known, the robot can actively decide which
action needs to be taken — how close the robot needs to bring the object to its cameras — to
accurately perform classification." A read is reliable when the smallest period spans enough
pixels: f·T/Z ≥ ρ*, so the robot must bring the pattern within Z* = f·T/ρ*.

ρ* is not assumed: `reliable_px_per_period` measures it for a frequency class by classifying
seeded synthetic views (the camera model included) over a sweep of depths (0.35 … 1.5 m, where
the label fits the image) and returning f·T/Z* for the farthest depth Z* at which the error rate,
there and at every closer depth swept, is at most `max_error` (so Z* is capped at 1.5 m).
`choose_stage` then picks the first stage of the policy (table → manipulable → acute) whose
camera distance is within Z*. The measurement is seeded and deterministic; this module keeps no
cache of its own (`dexter.read_reliability` keeps both measurements of ρ* on disk).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from dexter_drake.perception.barcodes import Pattern, candidates
from dexter_drake.perception.classifier import classify_barcode
from dexter_drake.perception.synthetic import synthesize_view

F_PX = 837.0


@dataclass(frozen=True)
class StageChoice:
    stage: str | None  # None: no stage of the policy brings the pattern close enough
    required_distance_m: float
    reliable_px_per_period: float


DEPTHS_M = tuple(float(z) for z in np.arange(0.35, 1.5001, 0.05))


def reliable_from_sweep(frequency_class: str, read_correctly: Callable[[Pattern, float, int], bool],
                        max_error: float = 0.1, trials: int = 6, seed: int = 0, f_px: float = F_PX,
                        depths_m: Sequence[float] = DEPTHS_M, from_far: bool = False) -> float:
    """ρ* = f·T/Z* for the farthest swept depth Z* at which the error rate, there and at every
    closer depth, is at most `max_error`; `read_correctly(truth, depth, noise_seed)` reads one
    view of the seeded `truth` at `depth` (m). Near to far, the sweep stops at the first depth
    that fails. `from_far` (for expensive reads) searches from the farthest depth inward, a depth
    failing at its first wrong read, and takes the first that passes as Z* once the nearest depth
    passes too — assuming, as the pixels per period grow, that the error rate does not rise in
    between."""
    patterns = candidates(frequency_class)
    period_mm = patterns[0].period_mm
    rng = np.random.default_rng(seed)

    def passes(depth: float, stop_early: bool) -> bool:
        wrong = 0
        for _ in range(trials):
            truth = patterns[rng.integers(len(patterns))]
            wrong += not read_correctly(truth, float(depth), int(rng.integers(2**31)))
            if stop_early and wrong > max_error * trials:
                return False
        return wrong <= max_error * trials

    reliable_depth = None
    if from_far:
        reliable_depth = next((float(z) for z in reversed(depths_m) if passes(z, True)), None)
        if reliable_depth is not None and not passes(depths_m[0], True):
            reliable_depth = None
    else:
        for depth in depths_m:
            if not passes(depth, False):
                break
            reliable_depth = float(depth)
    if reliable_depth is None:
        return float("inf")
    return f_px * period_mm / 1000.0 / reliable_depth


def reliable_px_per_period(frequency_class: str, max_error: float = 0.1, trials: int = 6,
                           seed: int = 0, f_px: float = F_PX) -> float:
    """Smallest ρ = f·T/Z from which classification of `frequency_class` errs ≤ max_error, on
    clean synthetic views (`synthesize_view`, the camera model included) read by
    `classify_barcode` through the known square. The inspection uses the rendered-view,
    pixels-only counterpart (dexter.read_reliability)."""
    patterns = candidates(frequency_class)

    def read_correctly(truth: Pattern, depth: float, noise_seed: int) -> bool:
        view = synthesize_view(truth, depth, f_px=f_px, rng=noise_seed)
        return classify_barcode(view.image, patterns, *view.scanline_px).classified_as == truth.name

    return reliable_from_sweep(frequency_class, read_correctly, max_error, trials, seed, f_px)


def required_distance(frequency_class: str, rho: float, f_px: float = F_PX) -> float:
    """Z* = f·T/ρ*: the farthest camera-to-pattern distance (m) at which the read is reliable, for
    the class's ρ* = `rho` (px per period, e.g. `reliable_px_per_period`'s)."""
    period_mm = candidates(frequency_class)[0].period_mm
    return f_px * period_mm / 1000.0 / rho


def choose_stage(frequency_class: str, stage_distances: Mapping[str, float], rho: float,
                 order: Sequence[str] = ("table", "manipulable", "acute")) -> StageChoice:
    """The first stage in `order` whose camera distance (m) is within the required distance for
    ρ* = `rho` (px per period)."""
    z_star = required_distance(frequency_class, rho)
    for stage in order:
        if stage in stage_distances and stage_distances[stage] <= z_star:
            return StageChoice(stage, z_star, rho)
    return StageChoice(None, z_star, rho)
