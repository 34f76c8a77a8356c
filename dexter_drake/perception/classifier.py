"""Barcode classification by interval strings, Sec. VI-C.

"The barcode was converted to a string of intervals based on color and bar width. Classification
was then performed by finding the lowest mean-squared error match between the perceived test pattern
and the three patterns in the same (known) frequency class."

Steps, for a scanline across the pattern's square:

1. **Sample.** The caller gives the image points of the square's left and right edges at one
   height (`scanline_from_corners` makes them from the projected corners). The profile is sampled
   bilinearly at `samples_per_px` points per pixel along that segment and averaged over `rows`
   parallel lines `row_spacing_px` apart.
2. **Gate.** The pattern is unreadable, and no class is guessed, when any sample lies outside the
   image (``out_of_view``), when the pixels per period f·T/Z measured along the segment are below 2
   (``below_nyquist``: the sampling theorem, Table I), when the profile's range is under
   `min_contrast_dn` (``low_contrast``), when fewer than half the bars of the sparsest candidate are
   found (``too_few_transitions``), or when no candidate comes within `max_mse` (``no_match``).
3. **Binarise.** Dark where the profile is below the midpoint of its local minimum and maximum over
   a window of one period T, the narrowest bar-space pair, so a narrow element whose blurred swing
   no longer reaches the full black-to-white range still gets its own threshold. Where the local
   swing is under `min_contrast_dn` (inside a wide element, the quiet zones) it is no element edge
   and the scanline's global midpoint is used. Edges are placed at the sub-sample crossing of that
   threshold, which is unbiased for a symmetric blur.
4. **Interval string.** (colour, width) from the first bar's leading edge to the last bar's trailing
   edge, widths normalised by that printed width — so the scale, distance and length of the symbol
   are divided out and only its internal structure is compared.
5. **Match.** Strings of different lengths are compared through their occupancy functions
   b(u) ∈ {0, 1} on u ∈ [0, 1] of the printed width: MSE = ∫ (b_seen - b_candidate)² du,
   evaluated on `MSE_GRID` midpoints. For two interval strings this is the measure of where they
   disagree about bar versus space, a mean-squared error that needs no correspondence between
   elements (a merged or missing narrow element costs its width, not a whole misalignment).
   The class is the candidate of least MSE; `margin` is the runner-up's MSE minus the winner's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from dexter_drake.perception.barcodes import Pattern
from dexter_drake.perception.camera_model import luma

UNREADABLE = "unreadable"
NYQUIST_PX_PER_PERIOD = 2.0
MSE_GRID = 4096
THRESHOLD_WINDOW_PERIODS = 1.0


@dataclass(frozen=True)
class Classification:
    """The result of `classify_barcode`: a candidate's name, or "unreadable" with the reason."""

    classified_as: str
    readable: bool
    reason: str  # "" when readable
    px_per_period: float
    mse: dict[str, float] = field(default_factory=dict)
    margin: float = float("nan")
    perceived: tuple[tuple[bool, float], ...] = ()  # normalised (is_bar, width) string



def scanline_from_corners(corners_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mid-height scanline from the square's corners (TL, TR, BR, BL, as image points)."""
    c = np.asarray(corners_px, dtype=float)
    return 0.5 * (c[0] + c[3]), 0.5 * (c[1] + c[2])


def sample_scanline(
    gray: np.ndarray,
    start_px: np.ndarray,
    end_px: np.ndarray,
    rows: int = 5,
    row_spacing_px: float = 1.0,
    samples_per_px: int = 4,
) -> tuple[np.ndarray, float] | None:
    """Bilinear profile along start→end averaged over parallel rows: (profile, sample spacing px).

    None when any sample falls outside the image.
    """
    start, end = np.asarray(start_px, float), np.asarray(end_px, float)
    length = float(np.linalg.norm(end - start))
    n = max(int(np.ceil(length * samples_per_px)) + 1, 2)
    direction = (end - start) / max(length, 1e-12)
    normal = np.array([-direction[1], direction[0]])
    t = np.linspace(0.0, 1.0, n)
    offsets = (np.arange(rows) - 0.5 * (rows - 1)) * row_spacing_px
    points = start + t[None, :, None] * (end - start) + offsets[:, None, None] * normal
    height, width = gray.shape
    u, v = points[..., 0], points[..., 1]
    if u.min() < 0 or v.min() < 0 or u.max() > width - 1 or v.max() > height - 1:
        return None
    samples = cv2.remap(
        gray, u.astype(np.float32), v.astype(np.float32), cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )
    return samples.mean(axis=0), length / (n - 1)


def local_midpoint_threshold(
    profile: np.ndarray, window: int, min_swing: float
) -> np.ndarray:
    """Midpoint of the running min and max over `window` samples; the global one where the
    running range is under `min_swing`."""
    window = max(3, window | 1)
    row = profile.astype(np.float32)[None, :]
    kernel = np.ones((1, window), np.uint8)
    high = cv2.dilate(row, kernel, borderType=cv2.BORDER_REPLICATE)[0]
    low = cv2.erode(row, kernel, borderType=cv2.BORDER_REPLICATE)[0]
    local = 0.5 * (high + low)
    global_mid = 0.5 * (float(profile.max()) + float(profile.min()))
    flat = (high - low) < min_swing
    return np.where(flat, global_mid, local)


def perceived_intervals(
    profile: np.ndarray, threshold: np.ndarray
) -> tuple[tuple[bool, float], ...]:
    """Normalised (is_bar, width) string from the first bar's start to the last bar's end."""
    signal = threshold - profile  # > 0 on a (dark) bar
    dark = signal > 0
    flips = np.flatnonzero(dark[1:] != dark[:-1])
    if len(flips) < 2:
        return ()
    a, b = signal[flips], signal[flips + 1]
    edges = flips + a / (a - b)  # sub-sample zero crossing
    if not dark[flips[0] + 1]:  # the first flip enters white: skip to the first bar
        edges = edges[1:]
    if len(edges) % 2:  # ends inside a bar: drop the unterminated one
        edges = edges[:-1]
    if len(edges) < 2:
        return ()
    widths = np.diff(edges) / (edges[-1] - edges[0])
    return tuple((i % 2 == 0, float(w)) for i, w in enumerate(widths))


def _occupancy(intervals: Sequence[tuple[bool, float]], u: np.ndarray) -> np.ndarray:
    edges = np.concatenate([[0.0], np.cumsum([w for _, w in intervals])])
    edges /= edges[-1]
    index = np.clip(np.searchsorted(edges, u, side="right") - 1, 0, len(intervals) - 1)
    return np.array([bar for bar, _ in intervals], dtype=float)[index]


def interval_mse(perceived: Sequence[tuple[bool, float]], pattern: Pattern) -> float:
    """∫ (b_perceived - b_pattern)² du over the normalised printed width (module doc, step 5)."""
    u = (np.arange(MSE_GRID) + 0.5) / MSE_GRID
    return float(np.mean((_occupancy(perceived, u) - pattern.bar_function(u)) ** 2))


def classify_barcode(
    image: np.ndarray,
    candidates: Sequence[Pattern],
    start_px: np.ndarray,
    end_px: np.ndarray,
    rows: int = 5,
    row_spacing_px: float = 1.0,
    min_contrast_dn: float = 25.0,
    max_mse: float = 0.25,
) -> Classification:
    """Classify the pattern seen between `start_px` and `end_px` among one class's `candidates`.

    `start_px`, `end_px` are image points (u right, v down, px) of the left and right edges of the
    pattern's square at one height. `max_mse = 0.25` is halfway between a perfect match (0) and two
    unrelated half-dark patterns (0.5).
    """
    sizes = {p.size_mm for p in candidates}
    if len(sizes) != 1:
        raise ValueError(f"candidates of one class share one square size, got {sorted(sizes)}")
    period_mm = min(p.period_mm for p in candidates)
    length_px = float(np.linalg.norm(np.asarray(end_px, float) - np.asarray(start_px, float)))
    px_per_period = length_px / sizes.pop() * period_mm

    def unreadable(reason: str, **extra) -> Classification:
        return Classification(UNREADABLE, False, reason, px_per_period, **extra)

    sampled = sample_scanline(luma(image), start_px, end_px, rows, row_spacing_px)
    if sampled is None:
        return unreadable("out_of_view")
    if px_per_period < NYQUIST_PX_PER_PERIOD:
        return unreadable("below_nyquist")
    profile, spacing_px = sampled
    inset = int(np.ceil(1.5 / spacing_px))  # keep the box face beyond the square's edge out
    profile = profile[inset : len(profile) - inset]
    return match_intervals(profile, spacing_px, candidates, px_per_period, min_contrast_dn, max_mse)


def match_intervals(
    profile: np.ndarray,
    spacing_px: float,
    candidates: Sequence[Pattern],
    px_per_period: float,
    min_contrast_dn: float = 25.0,
    max_mse: float = 0.25,
) -> Classification:
    """Steps 3-5 of the module docstring on a sampled `profile` (`spacing_px` between samples,
    `px_per_period` sets the threshold window): binarise, interval string, least-MSE candidate.

    No `candidates`: "unreadable" with reason "no_candidates" and the perceived string."""

    def unreadable(reason: str, **extra) -> Classification:
        return Classification(UNREADABLE, False, reason, px_per_period, **extra)

    if float(profile.max() - profile.min()) < min_contrast_dn:
        return unreadable("low_contrast")
    window = int(round(THRESHOLD_WINDOW_PERIODS * px_per_period / spacing_px))
    perceived = perceived_intervals(
        profile, local_midpoint_threshold(profile, window, min_contrast_dn)
    )
    if not candidates:
        return unreadable("no_candidates", perceived=perceived)
    n_bars = sum(is_bar for is_bar, _ in perceived)
    fewest = min(sum(is_bar for is_bar, _ in p.intervals) for p in candidates)
    if n_bars < max(2.0, 0.5 * fewest):
        return unreadable("too_few_transitions", perceived=perceived)
    mse = {p.name: interval_mse(perceived, p) for p in candidates}
    ranked = sorted(mse, key=mse.get)
    margin = mse[ranked[1]] - mse[ranked[0]] if len(ranked) > 1 else float("inf")
    if mse[ranked[0]] > max_mse:
        return unreadable("no_match", mse=mse, margin=margin, perceived=perceived)
    return Classification(ranked[0], True, "", px_per_period, mse, margin, perceived)
