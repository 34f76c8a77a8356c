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

**Prints of unknown ratio and ink spread** (a picture's label, `Pattern.print_known` False).
Code 39 allows any wide:narrow ratio from 2:1 to 3:1 (ISO/IEC 16388), ink spread or a camera's
blur grows every bar and shrinks every space by one amount, and a label photographed off-axis,
curved, or rectified from slightly wrong corners is stretched unevenly along its length while each
element keeps its own width (docs/benchmarks.md measures both on tests/data/real_code39). Step 5
then becomes:

5a. **Ratio and bias from the image** (`estimate_print`): the perceived bars' widths and spaces'
    widths are each split in two (the split of greatest between-class variance, Otsu's in 1-D);
    with the narrow and wide bar (n_b, w_b) and space (n_s, w_s) medians, the narrow element is
    n = (n_b + n_s)/2, the bias β = (n_b − n_s)/(2n) narrow modules and the ratio
    R = 1 + ((w_b − n_b) + (w_s − n_s))/(2n), clamped to 2 … 3. No candidate is consulted.
5b. **Templates of that print**: each candidate's narrow elements 1, wide ones R, bars + β,
    spaces − β (`print_edges`).
5c. **Warped MSE** (`warped_mse`): the step-5 MSE under the best piecewise-linear stretch of the
    template whose knots are its characters' boundaries (each character and its gap one linear
    piece), found by dynamic programming over knot shifts of up to `WARP_SHIFT_MODULES` in steps of
    `WARP_STEP_MODULES`, each character stretched by at most `WARP_STRETCH`; the first bar's start
    and the last bar's end stay put. A character keeps its own structure — only its place and
    scale move — so a wrong text gains little from the freedom.
5d. **Accept** only when the winner's warped MSE is at most `FITTED_MAX_MSE`, the runner-up's
    exceeds it by at least `FITTED_MIN_MARGIN` of the runner-up's, and it is within
    `FITTED_MAX_EXCESS` of the least warped MSE of *any* Code 39 text of its length
    (`free_text_mse`: the same dynamic programme with each character's piece free among the 43
    characters), ``no_match`` otherwise. The last is the open-set test: a candidate that is not
    the printed text is beaten by the printed text whether or not that is among the candidates,
    and it applies to a single candidate as well (a generalised likelihood-ratio test). The first
    two limits are read off the measured distributions of the true text's and the best distractor's
    scores on the real and rendered sets (docs/benchmarks.md, "Classification of real prints";
    scripts/benchmarks/below_decodability.py); the excess limit off those of the true text's and
    a random text's excess (docs/reader_sets.md, scripts/benchmarks/reader_targets.py). A distractor
    that differs from the printed text in one character only has a small excess (about 0.01 on
    zxing's "MOROVIA" read as "MOROVIB"), so each character is tested as well: along the winner's
    best stretch, its worst character's piece cost above the best character's there, in units of
    that character's own MSE, must be at most `FITTED_MAX_CHARACTER_EXCESS`.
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
RATIO_RANGE = (2.0, 3.0)  # Code 39's wide:narrow ratios (ISO/IEC 16388)
MAX_BIAS_MODULES = 0.5  # |bar growth| the estimate is clamped to, in narrow modules
WARP_SHIFT_MODULES = 2.5
WARP_STEP_MODULES = 0.25
WARP_STRETCH = 0.1
# Read off the measured score distributions (docs/benchmarks.md, "Classification of real prints"):
# below every winning distractor's warped MSE, above most true texts'; a margin well beyond the
# largest by which a distractor beat the true text.
FITTED_MAX_MSE = 0.30
FITTED_MIN_MARGIN = 0.15
FITTED_MAX_EXCESS = 0.05  # docs/reader_sets.md: true texts ≤ 0.01 (95 %), random ≥ 0.098
FITTED_MAX_CHARACTER_EXCESS = 0.1  # docs/reader_sets.md: 4 near misses in 216 accepted, no random text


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
    wide_narrow: float = float("nan")  # the print's estimated ratio (unknown prints only)
    bar_bias: float = float("nan")  # its estimated bar growth, narrow modules
    # The winner's warped MSE above the best of any Code 39 text of its length (unknown prints).
    excess: float = float("nan")
    character_excess: float = float("nan")  # and its worst character's (`free_text_mse`)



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


def _otsu_medians(values: np.ndarray) -> tuple[float, float] | None:
    """Medians of the two parts of `values` split where the between-class variance is greatest."""
    v = np.sort(values)
    if len(v) < 4:
        return None
    k = np.arange(1, len(v))
    csum = np.cumsum(v)[:-1]
    low, high = csum / k, (v.sum() - csum) / (len(v) - k)
    split = int(k[np.argmax(k * (len(v) - k) * (high - low) ** 2)])
    return float(np.median(v[:split])), float(np.median(v[split:]))


def estimate_print(perceived: Sequence[tuple[bool, float]]) -> tuple[float, float] | None:
    """(wide:narrow ratio, bar bias in narrow modules) of a Code 39 print from its perceived
    interval string (module docstring, 5a), or None with fewer than four bars or spaces."""
    widths = np.array([w for _, w in perceived])
    is_bar = np.array([b for b, _ in perceived], dtype=bool)
    bars, spaces = _otsu_medians(widths[is_bar]), _otsu_medians(widths[~is_bar])
    if bars is None or spaces is None:
        return None
    (n_bar, w_bar), (n_space, w_space) = bars, spaces
    narrow = 0.5 * (n_bar + n_space)
    ratio = 1.0 + 0.5 * ((w_bar - n_bar) + (w_space - n_space)) / narrow
    bias = 0.5 * (n_bar - n_space) / narrow
    return (float(np.clip(ratio, *RATIO_RANGE)),
            float(np.clip(bias, -MAX_BIAS_MODULES, MAX_BIAS_MODULES)))


def print_edges(pattern: Pattern, ratio: float, bias: float) -> tuple[np.ndarray, float]:
    """`pattern`'s element edges (0 … 1) printed at wide:narrow `ratio` with bars grown by `bias`
    narrow modules (spaces shrunk by as much), and its width in narrow modules (module doc, 5b)."""
    modules = np.array([w for _, w in pattern.intervals]) / pattern.module_mm
    is_bar = np.array([b for b, _ in pattern.intervals], dtype=bool)
    widths = np.where(modules > 2.0, ratio, 1.0) + np.where(is_bar, bias, -bias)
    edges = np.concatenate([[0.0], np.cumsum(widths)])
    return edges / edges[-1], float(edges[-1])


def warped_mse(perceived: Sequence[tuple[bool, float]], pattern: Pattern, ratio: float,
               bias: float) -> float:
    """The interval MSE of `perceived` against `pattern` printed at `ratio` and `bias`, under the
    best piecewise-linear stretch with knots at its characters' boundaries (module doc, 5c).

    Exact: the perceived string's bar measure up to x is piecewise linear between its edges, so a
    stretched template element's disagreement is its length less (a bar) or plus (a space) the
    perceived bar measure it covers."""
    knots, frac, modules = _pattern_pieces(pattern, ratio, bias)
    return _best_stretch(_piece_costs(perceived, knots, frac, modules))


def free_text_mse(perceived: Sequence[tuple[bool, float]], pattern: Pattern, ratio: float,
                  bias: float) -> tuple[float, float]:
    """(the least `warped_mse` of any Code 39 text as long as `pattern`'s, the worst character of
    `pattern`) printed at `ratio` and `bias` (module doc, 5d).

    Every character is 3 wide and 6 narrow elements and a narrow gap, so all texts of one length
    share their knots: each data character's piece is scored against all 43 characters under the
    same stretches, and the best stretch of the best text is one dynamic programme. The worst
    character: along `pattern`'s own best stretch, each of its data characters' piece cost above
    the best character's at the same place and stretch, divided by the piece's share of the width
    (in units of that character's own MSE, so one wrong character of a long text counts as much as
    a wrong text); 0 where every character is the best there."""
    knots, frac, modules = _pattern_pieces(pattern, ratio, bias)
    cost = _piece_costs(perceived, knots, frac, modules)
    inner = len(knots) - 3  # data characters
    if inner <= 0:
        return _best_stretch(cost), 0.0
    table = code39_characters(ratio, bias)
    characters = np.array([e for c, (e, _) in table.items() if c != "*"])
    free = _piece_costs(perceived, knots[1:-1], np.repeat(characters[:, None], inner, 1), modules).min(axis=0)
    best = cost.copy()
    best[1:-1] = free
    piece = np.diff(knots)
    path = _best_path(cost)
    worst = max(float((cost[k, s, j] - free[k - 1, s, j]) / piece[k])
                for k, (s, j) in enumerate(path) if 0 < k < len(piece) - 1)
    return _best_stretch(best), worst


def _pattern_pieces(pattern: Pattern, ratio: float, bias: float) -> tuple[np.ndarray, np.ndarray, float]:
    """`pattern` printed at `ratio` and `bias` as pieces, one character and its gap each: the knots
    (0 … 1), each piece's 11 element edges as fractions of it, and the width in narrow modules."""
    edges, modules = print_edges(pattern, ratio, bias)
    n = len(pattern.intervals)
    first = np.arange(0, n, 10)  # a character is 9 elements and its gap
    knots = np.append(edges[first], 1.0)
    index = np.minimum(first[:, None] + np.arange(11)[None, :], n)  # the last one has no gap
    return knots, (edges[index] - knots[:-1, None]) / np.diff(knots)[:, None], modules


def code39_characters(ratio: float, bias: float) -> dict[str, tuple[np.ndarray, float]]:
    """Every Code 39 character (`*` included) printed at `ratio` and `bias`: the 11 edges of its
    9 elements and gap as fractions 0 … 1 of its piece, and the piece's width in narrow modules
    (python-barcode's module strings; wide elements are 3 modules there)."""
    from barcode.charsets import code39

    table = {}
    for character, modules in [*((c, m) for c, (_, m) in code39.MAP.items()), ("*", code39.EDGE)]:
        runs = [len(r) for r in _runs(modules + "0")]  # the gap, one narrow space
        is_bar = np.arange(10) % 2 == 0
        widths = np.where(np.array(runs) > 2, ratio, 1.0) + np.where(is_bar, bias, -bias)
        edges = np.concatenate([[0.0], np.cumsum(widths)])
        table[character] = (edges / edges[-1], float(edges[-1]))
    return table


def _runs(modules: str) -> list[str]:
    out: list[str] = []
    for symbol in modules:
        if out and out[-1][0] == symbol:
            out[-1] += symbol
        else:
            out.append(symbol)
    return out


def _piece_costs(perceived: Sequence[tuple[bool, float]], knots: np.ndarray, frac: np.ndarray,
                 modules: float) -> np.ndarray:
    """The disagreement of each template piece (its 11 element edges `frac`, ... × K × 11, between
    `knots`) with `perceived` for every start shift and stretch of `warped_mse`'s search:
    ... × K × shifts × stretches, inf where the stretch exceeds `WARP_STRETCH`."""
    seen = np.concatenate([[0.0], np.cumsum([w for _, w in perceived])])
    seen /= seen[-1]
    bar_measure = np.concatenate([[0.0], np.cumsum([w * b for b, w in perceived])]) / seen[-1]
    piece = np.diff(knots)
    half = int(round(WARP_SHIFT_MODULES / WARP_STEP_MODULES))
    size = 2 * half + 1
    shifts = np.arange(-half, half + 1) * WARP_STEP_MODULES / modules
    band = int(np.ceil(WARP_STRETCH * piece.max() / (WARP_STEP_MODULES / modules)))
    ends = np.arange(size)[:, None] + np.arange(-band, band + 1)[None, :]  # start shift → end shift
    valid = (ends >= 0) & (ends < size)
    ends = np.clip(ends, 0, size - 1)
    a = knots[:-1, None, None] + shifts[None, :, None]  # K × size × 1
    length = knots[1:, None, None] + shifts[ends][None] - a  # K × size × band
    x = a[..., None] + frac[..., :, None, None, :] * length[..., None]
    covered = np.diff(np.interp(x, seen, bar_measure), axis=-1)
    is_bar = np.arange(10) % 2 == 0
    cost = np.sum(np.where(is_bar, np.diff(x, axis=-1) - covered, covered), axis=-1)
    stretched = np.abs(length / piece[:, None, None] - 1.0) > WARP_STRETCH
    cost[..., stretched | ~valid[None]] = np.inf
    return cost


def _best_stretch(cost: np.ndarray) -> float:
    """The least total of `_piece_costs` over the knot shifts, the first and last knots unshifted
    (a dynamic programme over the pieces)."""
    size = cost.shape[1]
    band = (cost.shape[2] - 1) // 2
    half = (size - 1) // 2
    best = np.full(size, np.inf)
    best[half] = 0.0
    for k in range(cost.shape[0]):
        total = best[:, None] + cost[k]
        following = np.full(size, np.inf)
        for d in range(-band, band + 1):  # end shift = start shift + d
            lo, hi = max(0, -d), min(size, size - d)
            np.minimum(following[lo + d: hi + d], total[lo:hi, d + band],
                       out=following[lo + d: hi + d])
        best = following
    return float(best[half])


def _best_path(cost: np.ndarray) -> list[tuple[int, int]]:
    """`_best_stretch`'s minimising (start shift, stretch) index of each piece."""
    size, width = cost.shape[1], cost.shape[2]
    band, half = (width - 1) // 2, (size - 1) // 2
    best = np.full(size, np.inf)
    best[half] = 0.0
    back = []
    for k in range(cost.shape[0]):
        total = best[:, None] + cost[k]
        following = np.full(size, np.inf)
        choice = np.zeros((size, 2), int)
        for d in range(-band, band + 1):
            lo, hi = max(0, -d), min(size, size - d)
            better = total[lo:hi, d + band] < following[lo + d: hi + d]
            ends = np.arange(lo + d, hi + d)[better]
            following[ends] = total[lo:hi, d + band][better]
            choice[ends] = np.column_stack([ends - d, np.full(len(ends), d + band)])
        back.append(choice)
        best = following
    path, end = [], half
    for choice in reversed(back):
        start, stretch = choice[end]
        path.append((int(start), int(stretch)))
        end = int(start)
    return path[::-1]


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

    Code 39 candidates of which any has an unknown print (`Pattern.print_known` False) are matched
    by steps 5a-5d, whose limits replace `max_mse`. No `candidates`: "unreadable" with reason
    "no_candidates" and the perceived string."""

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
    if not all(p.print_known for p in candidates) and all(p.text for p in candidates):
        return _match_unknown_print(perceived, candidates, px_per_period)
    mse = {p.name: interval_mse(perceived, p) for p in candidates}
    ranked = sorted(mse, key=mse.get)
    margin = mse[ranked[1]] - mse[ranked[0]] if len(ranked) > 1 else float("inf")
    if mse[ranked[0]] > max_mse:
        return unreadable("no_match", mse=mse, margin=margin, perceived=perceived)
    return Classification(ranked[0], True, "", px_per_period, mse, margin, perceived)


def _match_unknown_print(perceived: tuple[tuple[bool, float], ...], candidates: Sequence[Pattern],
                         px_per_period: float) -> Classification:
    """Steps 5a-5d of the module docstring: Code 39 candidates whose print is not known."""
    ratio, bias = estimate_print(perceived) or (RATIO_RANGE[1], 0.0)
    mse = {p.name: warped_mse(perceived, p, ratio, bias) for p in candidates}
    ranked = sorted(mse, key=mse.get)
    runner_up = mse[ranked[1]] if len(ranked) > 1 else float("inf")
    margin = runner_up - mse[ranked[0]]
    winner = next(p for p in candidates if p.name == ranked[0])
    free, worst = free_text_mse(perceived, winner, ratio, bias)
    excess = mse[ranked[0]] - free
    accepted = (mse[ranked[0]] <= FITTED_MAX_MSE and excess <= FITTED_MAX_EXCESS
                and worst <= FITTED_MAX_CHARACTER_EXCESS and margin >= FITTED_MIN_MARGIN * runner_up)
    return Classification(ranked[0] if accepted else UNREADABLE, accepted,
                          "" if accepted else "no_match", px_per_period, mse, margin, perceived,
                          ratio, bias, excess, worst)
