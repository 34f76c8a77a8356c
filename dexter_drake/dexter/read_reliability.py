"""ρ*, the pixels per period a class needs, measured on rendered views by the pixels-only reader.

The decision at the end of Sec. VI-C (perception/decision.py): a read is reliable when the
smallest period spans ρ* pixels, so the robot brings the pattern within Z* = f·T/ρ*. Here ρ* is
measured the way the robot reads: each of the class's patterns is rendered by the station's
camera and renderer (Table I's `LabelCamera`: 640×480, f = 837 px, area-sampled, fronto-parallel
at depth Z, lit as on the box), passed through the NTSC camera model with seeded noise, and read by
`perception.reader.read_barcode` among the class's candidates with no prior. The sweep and the
criterion are `decision.reliable_from_sweep`'s (depths 0.35 … 1.5 m, `trials` seeded reads per
depth, the farthest depth up to which the error rate stays ≤ `max_error`), searched from the far
end (``from_far``: a render costs ~0.3 s, so a failing depth stops at its first wrong read). A
render is deterministic, so each (pattern, depth) is rendered once and only the noise differs
between reads; the whole measurement is too, so its value is kept on disk across processes
(`cache.disk_cached`, keyed by the arguments and a fingerprint of the code and models, and read
back only if it is a value the sweep can give: `check_rho`), as is the synthetic-view ρ* of
`perception.decision` (`synthetic_reliable_px_per_period`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from dexter_drake.cache import disk_cached
from dexter_drake.dexter.label_camera import LabelCamera
from dexter_drake.dexter.vision import DEXTER_CAMERA
from dexter_drake.perception.barcodes import Pattern, candidates
from dexter_drake.perception.camera_model import apply_camera_model
from dexter_drake.perception.decision import (
    DEPTHS_M,
    F_PX,
    reliable_from_sweep,
    reliable_px_per_period,
)
from dexter_drake.perception.reader import read_barcode


def check_rho(value: float, frequency_class: str, f_px: float = F_PX, **_) -> None:
    """ValueError unless `value` is a ρ* the sweep (`reliable_from_sweep`) can give for
    `frequency_class`: +inf (no depth reliable) or f·T/Z for one of the swept depths Z."""
    if value == math.inf:
        return
    period_mm = candidates(frequency_class)[0].period_mm
    possible = [f_px * period_mm / 1000.0 / z for z in DEPTHS_M]
    if not any(math.isclose(value, rho, rel_tol=1e-9) for rho in possible):
        raise ValueError(f"ρ* {value} of class {frequency_class} is none of the sweep's "
                         f"{min(possible):.3g} … {max(possible):.3g} px per period or inf")


@functools.cache
@disk_cached(check=check_rho)
def rendered_reliable_px_per_period(frequency_class: str, max_error: float = 0.1, trials: int = 6,
                                    seed: int = 0) -> float:
    """ρ* of `frequency_class` from rendered views read by the pixels-only reader (module doc)."""
    patterns = candidates(frequency_class)
    cameras: dict[str, LabelCamera] = {}

    @functools.cache
    def render(name: str, depth: float) -> np.ndarray:
        if name not in cameras:
            cameras[name] = LabelCamera(next(p for p in patterns if p.name == name))
        return cameras[name].render(depth)

    def read_correctly(truth: Pattern, depth: float, noise_seed: int) -> bool:
        image = apply_camera_model(render(truth.name, depth), DEXTER_CAMERA, noise_seed)
        return read_barcode(image, patterns).classified_as == truth.name

    return reliable_from_sweep(frequency_class, read_correctly, max_error, trials, seed, from_far=True)


synthetic_reliable_px_per_period = functools.cache(disk_cached(reliable_px_per_period, check=check_rho))
"""`perception.decision.reliable_px_per_period` (ρ* on synthetic views), kept on disk."""
