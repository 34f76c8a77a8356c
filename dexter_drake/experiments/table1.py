"""Table I: pixels per period of the barcode patterns and the MoL at three depths (Sec. VI-C).

"Table I shows the width of the smallest period T of each barcode pattern, as well as their
expected pixel resolution on the robot's cameras and the MoL metric at three different depths x_d.
These values were calculated for the 640x480 images using a pinhole camera model with a focal
length of 837 mm" (read as 837 pixels: f·T/Z then reproduces the table).

**Measured** pixels per period come from rendered images: a small diagram holds one camera (the
head's: 640×480, f = 837 px, the station's renderer and lights, dexter_drake/cameras.py) looking
along +x_W and one label quad straight ahead at depth Z, fronto-parallel, oriented as on the box.
The pixels-only reader (`perception.reader`, no knowledge of where the label is) finds the bars'
quadrilateral with sub-pixel corners; its mean width — first bar to last bar, the printed width in
pixels — over the pattern's number of periods (printed width / T) is the measurement. Aliasing
moves single bars but not the printed width. Each cell is the mean over `SUBPIXEL_SHIFTS` renders
with the label shifted by fractions of a pixel, which averages the pixel grid's quantisation of the
two end edges.
The patterns: high "ROBOT" (T = 2 mm), medium "A" (T = 6 mm), low "LOW-1" (T = 30 mm).

**Pinhole**: f·T/Z. **Paper**: Table I as printed. The paper's 75 cm column is internally
inconsistent (f·T/Z gives 2.23 and 6.70 where it prints 2.32 and 6.97; also 50.22 vs 50.02 at 50 cm):
`differences` names every cell where the paper's value is not f·T/Z rounded to two decimals.

**MoL** is the 2-D measure of localizability (docs/design.md), MoL = sqrt(det(Gᵀ G)) with
G = ∂γ/∂r the bearings' Jacobian in the pan plane (conditioning.localizability_2d), for a feature
straight ahead at depth Z from two cameras 0.24 m apart. Reported three ways: ``mol_rad2_per_m2``
(absolute), ``mol_relative`` (divided by its value at 1.00 m) and ``mol`` = mol_relative × 1.05,
the paper's value at 1.00 m — the paper's units and normalisation are not stated, so only the
ratios between depths are comparable.
"""

from __future__ import annotations

import copy
import functools

import numpy as np

from dexter_drake.control.fields.localizability import localizability_2d
from dexter_drake.dexter.cameras import FOCAL_PX
from dexter_drake.dexter.label_camera import LabelCamera
from dexter_drake.perception.barcodes import Pattern, pattern_by_name
from dexter_drake.perception.reader import read_barcode

DEPTHS_M = (1.00, 0.75, 0.50)
PATTERNS = {2.0: "ROBOT", 6.0: "A", 30.0: "LOW-1"}  # period T (mm) → the pattern rendered
PAPER_PX_PER_PERIOD = {  # Table I, (T mm, Z m) → px per period
    (2.0, 1.00): 1.67, (2.0, 0.75): 2.32, (2.0, 0.50): 3.35,
    (6.0, 1.00): 5.02, (6.0, 0.75): 6.97, (6.0, 0.50): 10.04,
    (30.0, 1.00): 25.11, (30.0, 0.75): 33.48, (30.0, 0.50): 50.02,
}
PAPER_MOL = {1.00: 1.05, 0.75: 2.32, 0.50: 7.31}
BASELINE_M = 0.24  # models/sdf/head.sdf
SUBPIXEL_SHIFTS = 4






def printed_width_px(image: np.ndarray, pattern: Pattern) -> float:
    """Pixels from the first bar's leading edge to the last bar's trailing edge, as the
    pixels-only reader (`perception.reader`) finds them (the mean of its quadrilateral's top and
    bottom edges); ValueError when it finds no barcode. The reader is told the print (`pattern`,
    the robot's own label): bars too fine to decode are still the label's, where a reader told
    nothing reports them unresolved."""
    reading = read_barcode(image, (pattern,))
    if not reading.found:
        raise ValueError(f"the reader found no barcode ({reading.reason})")
    return reading.printed_width_px


def measure_px_per_period(
    view: LabelCamera, pattern: Pattern, depth_m: float, shifts: int = SUBPIXEL_SHIFTS
) -> float:
    """Rendered printed width / number of periods, averaged over sub-pixel shifts of the label."""
    m_per_px = depth_m / FOCAL_PX
    widths = [printed_width_px(view.render(depth_m, (k / shifts) * m_per_px), pattern) for k in range(shifts)]
    periods = pattern.printed_width_mm / pattern.period_mm
    return float(np.mean(widths) / periods)


def mol_2d(depth_m: float, baseline_m: float = BASELINE_M) -> float:
    """2-D MoL of a feature straight ahead at `depth_m` (rad²/m²)."""
    cameras = np.array([[-baseline_m / 2, 0.0], [baseline_m / 2, 0.0]])
    return localizability_2d(np.array([0.0, depth_m]), cameras)


def table1(depths_m=DEPTHS_M, shifts: int = SUBPIXEL_SHIFTS) -> dict:
    """Table I as plain data: {"rows": [...], "mol": [...]} (module docstring).

    The renders are deterministic, so a process computes each table once (a fresh copy each call).
    """
    return copy.deepcopy(_table1(tuple(depths_m), shifts))


@functools.cache
def _table1(depths_m: tuple[float, ...], shifts: int) -> dict:
    rows = []
    for period_mm, name in PATTERNS.items():
        pattern = pattern_by_name(name)
        view = LabelCamera(pattern)
        for depth in depths_m:
            rows.append({
                "depth_m": depth,
                "period_mm": period_mm,
                "pattern": name,
                "px_per_period_measured": measure_px_per_period(view, pattern, depth, shifts),
                "px_per_period_pinhole": FOCAL_PX * period_mm / 1000.0 / depth,
                "px_per_period_paper": PAPER_PX_PER_PERIOD.get((period_mm, depth)),
            })
    reference = mol_2d(1.00)
    mol = [{
        "depth_m": depth,
        "mol": PAPER_MOL[1.00] * mol_2d(depth) / reference,
        "mol_relative": mol_2d(depth) / reference,
        "mol_rad2_per_m2": mol_2d(depth),
        "mol_paper": PAPER_MOL.get(depth),
    } for depth in depths_m]
    return {"rows": rows, "mol": mol, "differences": differences(rows)}


def differences(rows: list[dict]) -> list[str]:
    """Cells where the paper's printed pixels per period are not its own pinhole model f·T/Z
    rounded to the two decimals it prints."""
    notes = []
    for row in rows:
        paper, pinhole = row["px_per_period_paper"], row["px_per_period_pinhole"]
        if paper is not None and abs(paper - round(pinhole, 2)) > 0.005:
            notes.append(f"T = {row['period_mm']:g} mm at {100 * row['depth_m']:.0f} cm: the paper prints "
                         f"{paper:.2f}, f*T/Z = {pinhole:.2f} ({100 * (paper / pinhole - 1):+.1f} %)")
    return notes
