"""A barcode reader that sees only pixels: find the symbol, rectify it, classify it (Sec. VI-C), decode it.

`read_barcode(image, candidates=None, prior=None)` takes an RGB (or gray) image and nothing about
the scene — no station, plant or pose — and returns a `Reading` (plain data):

1. **Find.** Dark pixels are those below the midpoint of the local maximum and minimum over a
   `window` (where the local swing is at least `MIN_CONTRAST_DN`: flat regions, the box face and
   the label's white, are never dark), at two window sizes (`WINDOWS_PX`) so that bars of one
   pixel and bars of 70 pixels are both separated from their spaces. Each connected dark component
   whose minimum-area rectangle is elongated and well filled is a bar candidate. Bars are grouped
   (union-find) when they are parallel, of similar length, side by side (their centres offset
   along the bar axis by little, across it by less than a bar's length) and the group's bars end
   in light pixels. Every group of at least `MIN_BARS` bars whose quadrilateral (step 2) is
   plausible is a symbol (`find_barcodes`, the most bars first; bars of one group share one axis
   sign, so bars near horizontal, a symbol turned 90°, are grouped as well as vertical ones); none
   is "not found", never a guess. Where no group qualifies, the search is repeated on the image
   framed by a band of its own white, so that bars running into the image's border end in light
   there. The reading is of the first symbol that decodes clear of the image's border, else the
   first that decodes, else the one with the most bars. With a `prior` region (u_min, v_min,
   u_max, v_max), e.g. predicted from the robot's own estimate of where the label is, the search
   runs there first and in the whole image only when the prior region holds no barcode.
2. **Corners (sub-pixel).** Profiles along every grouped bar through both of its ends give the
   top and bottom edge points (the sub-pixel crossing of the midpoint between the bar's dark and
   the light beyond its end). The group may miss bars (a thin outer bar too faint for the mask,
   neighbours merged into one blob), so the left and right edges come from `SCANLINES` scanlines
   between the group's outermost bars, each followed outward through any further bar (light runs
   shorter than the symbol's own widest gap; the quiet zone is wider) with the profile divided by
   its local white, so a shadow moves no threshold (`_outer_edge`). Robust (Huber) line fits to
   the four point sets meet in the corners TL, TR, BR, BL — the quadrilateral of the bars from the
   first bar to the last, top to bottom. Under a pinhole camera a planar label's straight edges
   stay straight, so this holds in perspective. "Left" is the image's −u side and "top" its −v
   side for bars nearer vertical than horizontal (in-plane rotations up to 45°); for bars nearer
   horizontal "top" is the −u side and "left" the +v side (the quadrilateral turned with them).
3. **Rectify.** A homography maps the quadrilateral onto a rectangle at the image's own mean
   resolution (the label read fronto-parallel: foreshortening no longer drifts the intervals);
   the profile is the mean of the middle `PROFILE_ROWS_FRACTION` of its rows.
4. **Pixels per period.** The printed width in pixels W (mean of the top and bottom edges). A
   candidate c of printed width W_c and smallest period T_c predicts ρ_c = W·T_c/W_c px/period
   (Table I's quantity). Without candidates ρ is from the decoded text's modules, else unknown.
5. **Classify** by the interval MSE of Sec. VI-C (`classifier.match_intervals`) among the
   candidates, the profile read both ways (a symbol upside down is read right to left); for
   candidates whose print is unknown (`Pattern.print_known` False: a picture's label) with the
   print's wide:narrow ratio and ink spread estimated and the templates stretched character by
   character (`classifier` module docstring, 5a-5d). The sampling theorem gates it: unreadable
   ("below_nyquist") when no candidate predicts ρ_c ≥ 2 (an unknown print counted at 2:1, its
   densest), and when the winner's own ρ_c is under 2 (at the estimated ratio); "out_of_view" when
   the rows read (the middle of the bars, first bar to last) leave the image.
6. **Decode** with zxing-cpp (Code 39) on the found region, then on the rectified symbol, then on
   that with its shading flattened (divided by the local white), then on the symbol rectified at
   twice the resolution with cubic interpolation, then on the whole image (a symbol whose centre
   lies inside the quadrilateral).

**Without a known print** (no candidates, or candidates whose print is unknown: a picture's, as
`dexter-drake read` gives them) the reader answers as a zxing-cpp or zbar user expects — never
confidently wrong, "nothing" when there is nothing (`_read_open`):

- zxing-cpp reads the whole image first; the finder then searches each symbol it read in that
  symbol's own region (`_around`: its scanlines grown along and across, one mask window sized by
  the text's modules), and the whole image only when no symbol was read clear of the border. A
  symbol that zxing-cpp read and the finder did not find is reported from zxing-cpp's own
  quadrilateral (`searched` "zxing"). The contrast threshold is `relative_contrast`, a fraction of
  the image's range.
- A group is a symbol only if it decodes, has Code 39's structure (`structure.code39_structure`)
  or is classified among the candidates; bars too fine to judge are "unresolved", not a barcode.
- A text read only from resampled pixels (the rectified symbol, flattened, upsampled) must be read
  by two of those attempts (`_decode_checked`).
- Where nothing decodes, an occluder that joins the bars into one blob is cut out of the mask and
  the bars' pieces are found beside it (`occluded_symbols`).
- With candidates a decoded text settles the class (the candidate it is, else "no_match"), and
  the classifier's open-set test (`classifier` step 5d) decides the rest.

Candidates that are all known prints (the robot's own labels: the inspection, Fig. 10, Table I)
take the steps above unchanged.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from dexter_drake.perception.barcodes import Pattern, code39_modules
from dexter_drake.perception.camera_model import luma
from dexter_drake.perception.classifier import (
    NYQUIST_PX_PER_PERIOD,
    RATIO_RANGE,
    UNREADABLE,
    local_midpoint_threshold,
    match_intervals,
    perceived_intervals,
    print_edges,
)
from dexter_drake.perception.decoder import (
    decode_code39,
    decode_code39_quads,
    decode_code39_symbols,
    full_ascii_text,
)
from dexter_drake.perception.structure import CODE39, UNRESOLVED, code39_structure
from dexter_drake.perception.subpixel import fit_line as _fit_line
from dexter_drake.perception.subpixel import intersect as _intersect
from dexter_drake.perception.subpixel import rising_crossing as _crossing
from dexter_drake.perception.subpixel import sample as _sample

NOT_FOUND = "not_found"
WINDOWS_PX = (15, 61)
MIN_CONTRAST_DN = 25.0
MIN_BARS = 3
MIN_BAR_LENGTH_PX = 8.0
MIN_ASPECT = 1.5
MIN_FILL = 0.55
MAX_ANGLE_DEG = 8.0
MAX_LENGTH_RATIO = 1.35
PRIOR_MARGIN = 0.25  # the prior region is searched grown by this fraction of its size on each side
PROFILE_ROWS_FRACTION = 0.6
DECODE_MARGIN = 0.15  # the decoder's crop: the quadrilateral grown by this fraction of its size
MAX_GROUPS = 6  # plausible symbols kept per image, the most bars first
UPSAMPLE = 2  # the decoder's finer rectification, × the image's own resolution
MAX_UPSAMPLED_PX = 4_000_000  # and its largest size
BORDER_PX = 12  # the light frame of the second search, for bars that run into the image's border
CONTRAST_FRACTION = 0.125  # of the image's range: the least swing of a bar (relative_contrast)
MIN_CONTRAST_FLOOR_DN = 6.0
ZXING_GROW = 0.4  # zxing-cpp's symbol region grown across by this fraction of its length (_around)
QUIET_MODULES = 12  # and along by this many narrow modules
WINDOW_MODULES = 8  # the mask window there, in narrow modules


@dataclass
class Reading:
    """What `read_barcode` saw. Image points are (u right, v down) px; corners TL, TR, BR, BL."""

    found: bool
    corners_px: np.ndarray | None = None  # 4 × 2, the bars' quadrilateral
    printed_width_px: float = float("nan")  # first bar to last bar, mean of top and bottom edges
    bar_height_px: float = float("nan")  # mean of the left and right edges
    px_per_period: float = float("nan")
    px_per_period_source: str = ""  # "candidate" (the classified one's), "candidates_mean", "decoded"
    classified_as: str | None = None  # None without candidates
    decoded: str | None = None
    readable: bool = False
    reason: str = NOT_FOUND
    bars: int = 0
    reversed: bool = False  # the interval string matched read right to left
    searched: str = ""  # "prior" or "image": where the barcode was found
    mse: dict[str, float] = field(default_factory=dict)
    margin: float = float("nan")
    wide_narrow: float = float("nan")  # the print's ratio the classifier estimated (unknown prints)
    bar_bias: float = float("nan")  # and its bar growth, narrow modules
    excess: float = float("nan")  # the winner's warped MSE above the best text of its length
    character_excess: float = float("nan")  # and its worst character's, in that character's MSE
    structure: str = ""  # "code39", "unresolved" or "other" (code39_structure); "" not judged

    def to_dict(self) -> dict:
        """The JSON fields of `dexter-drake read` plus the diagnostics."""
        return {
            "found": self.found,
            "corners_px": None if self.corners_px is None else self.corners_px.tolist(),
            "px_per_period": self.px_per_period,
            "classified_as": self.classified_as,
            "decoded": self.decoded,
            "readable": self.readable,
            "reason": self.reason,
            "printed_width_px": self.printed_width_px,
            "bar_height_px": self.bar_height_px,
            "px_per_period_source": self.px_per_period_source,
            "bars": self.bars,
            "reversed": self.reversed,
            "searched": self.searched,
            "mse": dict(self.mse),
            "wide_narrow": self.wide_narrow,
            "bar_bias": self.bar_bias,
            "excess": self.excess,
            "character_excess": self.character_excess,
            "structure": self.structure,
        }


@dataclass(frozen=True)
class _Bar:
    centre: np.ndarray  # (u, v)
    axis: np.ndarray  # unit vector along the bar, v-positive
    length: float
    width: float


# 1. Find ---------------------------------------------------------------------------------------
def dark_mask(gray: np.ndarray, window: int, min_contrast: float = MIN_CONTRAST_DN) -> np.ndarray:
    """Pixels below the midpoint of the local max and min over `window`, where the local swing is
    at least `min_contrast` (uint8 0/255)."""
    kernel = np.ones((window, window), np.uint8)
    high = cv2.dilate(gray, kernel, borderType=cv2.BORDER_REPLICATE)
    low = cv2.erode(gray, kernel, borderType=cv2.BORDER_REPLICATE)
    dark = (gray < 0.5 * (high + low)) & ((high - low) >= min_contrast)
    return dark.astype(np.uint8) * 255


def bar_candidates(mask: np.ndarray) -> list[_Bar]:
    """Elongated, well-filled dark components of `mask` as bars."""
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    bars = []
    for contour, (_, _, _, parent) in zip(contours, hierarchy[0] if len(contours) else (), strict=True):
        # A hole's boundary is not a component's; and a boundary walk of 8-connected steps (each at
        # most √2 px) out along a component and back needs ≥ √2·L points to span L px.
        if parent >= 0 or len(contour) < max(4.0, np.sqrt(2.0) * MIN_BAR_LENGTH_PX):
            continue
        (cu, cv_), (w, h), angle = cv2.minAreaRect(contour)
        length, width = max(w, h), max(min(w, h), 1.0)
        if length < MIN_BAR_LENGTH_PX or length < MIN_ASPECT * width:
            continue
        area = cv2.contourArea(contour) + 0.5 * cv2.arcLength(contour, True)  # pixel area, roughly
        if area < MIN_FILL * (length + 1) * (width + 1):
            continue
        theta = np.deg2rad(angle if w >= h else angle + 90.0)
        axis = np.array([np.cos(theta), np.sin(theta)])
        if axis[1] < 0 or (axis[1] == 0 and axis[0] < 0):
            axis = -axis
        bars.append(_Bar(np.array([cu, cv_]), axis, float(length), float(width)))
    return bars


def _aligned(group: Sequence[_Bar]) -> list[_Bar]:
    """The group's bars with one consistent axis sign: that of the first bar, each bar's flipped to
    agree with it, then the group's mean made v-positive where the bars are nearer vertical than
    horizontal and u-positive otherwise (bars within a few degrees of horizontal would otherwise
    keep the signs that making each one v-positive gave them, and their mean would vanish)."""
    reference = group[0].axis
    bars = [b if float(b.axis @ reference) >= 0 else _Bar(b.centre, -b.axis, b.length, b.width)
            for b in group]
    mean = np.sum([b.axis for b in bars], axis=0)
    sign = mean[1] if abs(mean[1]) >= abs(mean[0]) else mean[0]
    if sign < 0:
        bars = [_Bar(b.centre, -b.axis, b.length, b.width) for b in bars]
    return bars


def _compatible(a: _Bar, b: _Bar) -> bool:
    if abs(float(a.axis @ b.axis)) < np.cos(np.deg2rad(MAX_ANGLE_DEG)):
        return False
    if max(a.length, b.length) > MAX_LENGTH_RATIO * min(a.length, b.length):
        return False
    axis = a.axis + b.axis * np.sign(a.axis @ b.axis)
    axis /= np.linalg.norm(axis)
    d = b.centre - a.centre
    along, across = abs(float(d @ axis)), abs(float(d @ np.array([-axis[1], axis[0]])))
    length = 0.5 * (a.length + b.length)
    return along < 0.2 * length and across < 0.9 * length


def _compatible_with(centre: np.ndarray, axis: np.ndarray, length: float, centres: np.ndarray,
                     axes: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """`_compatible` of one bar with each of several (their centres, axes and lengths as rows)."""
    dot = axes @ axis
    mean_axis = axis + axes * np.sign(dot)[:, None]
    mean_axis /= np.maximum(np.linalg.norm(mean_axis, axis=1), 1e-12)[:, None]
    d = centres - centre
    along = np.abs(np.sum(d * mean_axis, axis=1))
    across = np.abs(d[:, 1] * mean_axis[:, 0] - d[:, 0] * mean_axis[:, 1])
    half = 0.5 * (length + lengths)
    return ((np.abs(dot) >= np.cos(np.deg2rad(MAX_ANGLE_DEG)))
            & (np.maximum(length, lengths) <= MAX_LENGTH_RATIO * np.minimum(length, lengths))
            & (along < 0.2 * half) & (across < 0.9 * half))


def group_bars(bars: Sequence[_Bar]) -> list[list[_Bar]]:
    """Connected groups of pairwise-compatible bars (union-find), largest first."""
    parent = list(range(len(bars)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if not bars:
        return []
    centres = np.array([b.centre for b in bars])
    axes = np.array([b.axis for b in bars])
    lengths = np.array([b.length for b in bars])
    order = np.argsort(centres[:, 0])
    for n, i in enumerate(order):
        following = order[n + 1:]
        # The bars to the right of bar i up to the first one farther than either's length.
        beyond = centres[following, 0] - centres[i, 0] > np.maximum(lengths[i], lengths[following])
        js = following[: int(np.argmax(beyond)) if beyond.any() else len(following)]
        for j in js[_compatible_with(centres[i], axes[i], lengths[i], centres[js], axes[js], lengths[js])]:
            parent[root(i)] = root(int(j))
    groups: dict[int, list[_Bar]] = {}
    for i, bar in enumerate(bars):
        groups.setdefault(root(i), []).append(bar)
    return sorted(groups.values(), key=len, reverse=True)


# 2. Corners ------------------------------------------------------------------------------------
def _edge_points(gray: np.ndarray, starts: np.ndarray, directions: np.ndarray, reaches: np.ndarray,
                 step: float = 0.25, min_contrast: float = MIN_CONTRAST_DN) -> np.ndarray:
    """Sub-pixel dark → light edge points from each of `starts` (inside a bar) along its row of
    `directions` up to its `reaches` (px): the crossing of the midpoint of the darkest sample
    behind and the lightest ahead. All profiles are sampled at once."""
    lengths = [len(np.arange(0.0, r + step, step)) for r in reaches]
    t = np.arange(max(lengths)) * step
    profiles = _sample(gray, starts[:, None, :] + t[None, :, None] * directions[:, None, :])
    found = []
    for k, n in enumerate(lengths):
        profile = profiles[k, :n]
        darkest = int(np.argmin(profile[: max(2, n // 3)]))
        light = float(profile[darkest:].max())
        level = 0.5 * (float(profile[darkest]) + light)
        if light - profile[darkest] < min_contrast:
            continue
        s = _crossing(profile[darkest:], level)
        if s is not None:
            found.append(starts[k] + (darkest + s) * step * directions[k])
    return np.array(found).reshape(-1, 2)


def bar_quadrilateral(gray: np.ndarray, group: Sequence[_Bar], min_contrast: float = MIN_CONTRAST_DN,
                      scanlines: int | None = None, occluded: bool = False) -> np.ndarray | None:
    """Sub-pixel corners TL, TR, BR, BL of a bar group (module docstring, step 2), or None.

    The top and bottom lines are fitted to the bars' end points. The group may miss bars (thin
    outer bars too faint for the mask, neighbours merged into one blob), so the left and right
    edges are found on `SCANLINES` scanlines between the group's outermost bars, each followed
    outward through any further bar until a light run longer than the symbol's own widest gap
    (the quiet zone is wider) — see `_outer_edge`."""
    group = _aligned(group)
    axis = np.mean([b.axis for b in group], axis=0)
    axis /= np.linalg.norm(axis)
    across = np.array([axis[1], -axis[0]])  # left to right in the image for v-positive bars
    bars = sorted(group, key=lambda b: float(b.centre @ across))
    centres = np.array([b.centre for b in bars])
    axes = np.array([b.axis for b in bars])
    lengths = np.array([b.length for b in bars])
    top, bottom = (_fit_line(_edge_points(gray, centres + sign * 0.3 * lengths[:, None] * axes, sign * axes,
                                          0.2 * lengths + 6.0, min_contrast=min_contrast))
                   for sign in (-1.0, 1.0))
    if occluded:  # bars that end in an occluder: their own ends there, where no edge to light is
        top = top or _fit_line(centres - 0.5 * lengths[:, None] * axes)
        bottom = bottom or _fit_line(centres + 0.5 * lengths[:, None] * axes)
    if top is None or bottom is None:
        return None
    offsets = [float((b.centre - a.centre) @ across) - 0.5 * (a.width + b.width)
               for a, b in zip(bars, bars[1:], strict=False)]
    gap_limit = 1.15 * max(offsets + [1.0]) + 1.0
    widest_bar = 1.5 * max(b.width for b in bars) + 2.0
    try:
        rails = [(_intersect(top, (b.centre, b.axis)), _intersect(bottom, (b.centre, b.axis)))
                 for b in (bars[0], bars[-1])]
    except np.linalg.LinAlgError:
        return None
    left_points, right_points = [], []
    for f in np.linspace(0.15, 0.85, scanlines or SCANLINES):
        first = (1 - f) * rails[0][0] + f * rails[0][1]
        last = (1 - f) * rails[1][0] + f * rails[1][1]
        for point, other, points in ((first, last, left_points), (last, first, right_points)):
            edge = _outer_edge(gray, point, other, gap_limit, widest_bar, min_contrast)
            if edge is not None:
                points.append(edge)
    left, right = _fit_line(np.array(left_points)), _fit_line(np.array(right_points))
    if left is None or right is None:
        return None
    try:
        return np.array([_intersect(top, left), _intersect(top, right),
                         _intersect(bottom, right), _intersect(bottom, left)])
    except np.linalg.LinAlgError:
        return None


SCANLINES = 15
OCCLUDER_PX = 15  # the square an occluder holds and a symbol's bars and spaces do not (occluded_symbols)
OPEN_SCANLINES = 7  # where no candidate is a known print: fewer, for speed (docs/reader_sets.md)
STEP_PX = 0.25
# A bar narrower than the blur (σ ≈ 0.93 px, camera_model.py) keeps little of its contrast; at the
# sensitive threshold its dark run is at most about this wide.
FAINT_BAR_MAX_PX = 4.0


def _outer_edge(gray: np.ndarray, bar_point: np.ndarray, other_point: np.ndarray,
                gap_limit: float, widest_bar: float, min_contrast: float = MIN_CONTRAST_DN
                ) -> np.ndarray | None:
    """The symbol's outer edge beyond `bar_point` (on an outermost bar of the group) on the
    scanline through `other_point` (on the opposite outermost bar).

    Outward from the bar, any dark run that follows a light run shorter than `gap_limit`, is no
    wider than `widest_bar` and is either at least half as dark as the symbol's bars or thin
    (`FAINT_BAR_MAX_PX`: a bar narrower than the optics' blur, smeared to grey) is a further bar
    of the symbol; a faint wide band (the box face or the background beyond the label) is not.
    Dark is below a sensitive threshold,
    30 % of the way from the light level to the dark level, so that a narrow bar blurred to grey
    is still seen; the edge is then placed at the midpoint between the light level and that
    outermost bar's own darkest sample, unbiased for a blurred edge of a resolved bar."""
    span = float(np.linalg.norm(other_point - bar_point))
    if span < 1.0:
        return None
    outward = (bar_point - other_point) / span  # away from the symbol
    reach = gap_limit + widest_bar + 12.0
    t = np.arange(-span, reach + STEP_PX, STEP_PX)
    raw = _sample(gray, bar_point + t[:, None] * outward)
    # Divided by the local white (the running maximum over a window that always holds a space or
    # the quiet zone), so a shadow across the label moves no threshold.
    window = int(np.ceil((gap_limit + widest_bar + 2.0) / STEP_PX)) | 1
    white = cv2.dilate(raw.astype(np.float32)[None, :], np.ones((1, window), np.uint8),
                       borderType=cv2.BORDER_REPLICATE)[0]
    if float(np.max(white - raw)) < min_contrast:
        return None
    profile = raw / np.maximum(white, 1.0)
    inside = t <= 0
    dark = float(np.percentile(profile[inside], 5))
    light = 1.0
    is_dark = profile < light - 0.3 * (light - dark)
    # Hysteresis: a light run that never comes near white (sensor noise on a grey band right at
    # the threshold) separates nothing — it belongs to the dark around it.
    flips = np.flatnonzero(np.diff(is_dark.astype(np.int8))) + 1
    starts, stops = np.concatenate([[0], flips]), np.concatenate([flips, [len(is_dark)]])
    near_white = light - 0.15 * (light - dark)
    grey = ((~is_dark[starts]) & (starts > 0) & (stops < len(is_dark))
            & (np.maximum.reduceat(profile, starts) < near_white))
    is_dark |= np.repeat(grey, stops - starts)
    k0 = int(np.flatnonzero(inside)[-1])
    near = max(k0 - int(2 / STEP_PX), 0)
    dark_near = np.flatnonzero(is_dark[near: k0 + int(2 / STEP_PX)])
    if not len(dark_near):
        return None  # the scanline misses the bar (its end or a gap in the mask)
    last_dark = near + int(dark_near[-1])
    # Where each run of is_dark ends: run_end(i) is the first index past i's run.
    ends = np.append(np.flatnonzero(is_dark[1:] != is_dark[:-1]) + 1, len(t))

    def run_end(i: int) -> int:
        return int(ends[np.searchsorted(ends, i, side="right")])

    i = last_dark + 1
    while i < len(t):
        run_start = run_end(i) if not is_dark[i] else i
        light_run, i = run_start - i, run_start
        if i >= len(t) or light_run * STEP_PX > gap_limit:
            break
        i = run_end(i)
        width = (i - run_start) * STEP_PX
        strong = 1.0 - float(profile[run_start:i].min()) >= 0.5 * (1.0 - dark)
        if i >= len(t) or width > widest_bar or not (strong or width <= FAINT_BAR_MAX_PX):
            break  # not a bar: the image's end, something wider, or a faint wide band (a border)
        last_dark = i - 1
    lo = max(last_dark - int(2 / STEP_PX), 0)
    bar_min = float(profile[lo: last_dark + 1].min())
    level = 0.5 * (bar_min + light)
    k = last_dark
    while k > lo and profile[k] >= level:
        k -= 1
    tail = profile[k:]
    s = _crossing(tail, level)
    if s is None:
        return None
    return bar_point + (t[k] + s * STEP_PX) * outward


def find_barcode(gray: np.ndarray, region: tuple[float, float, float, float] | None = None
                 ) -> tuple[np.ndarray, int, float] | None:
    """(corners TL, TR, BR, BL in image px, number of bars grouped, the widest one's width px) of
    the barcode in `gray` — searched only inside `region` (u_min, v_min, u_max, v_max) when given —
    or None: the first of `find_barcodes`."""
    found = find_barcodes(gray, region)
    return found[0] if found else None


def find_barcodes(gray: np.ndarray, region: tuple[float, float, float, float] | None = None,
                  limit: int = MAX_GROUPS) -> list[tuple[np.ndarray, int, float]]:
    """Every plausible barcode in `gray` (up to `limit`), as `find_barcode`'s triples, the one with
    the most bars first (`iter_barcodes`)."""
    return list(itertools.islice(iter_barcodes(gray, region), limit))


def iter_barcodes(gray: np.ndarray, region: tuple[float, float, float, float] | None = None,
                  every: bool = False, min_contrast: float = MIN_CONTRAST_DN,
                  windows: Sequence[int] = WINDOWS_PX, scanlines: int | None = None
                  ) -> Iterator[tuple[np.ndarray, int, float]]:
    """The plausible barcodes in `gray` as `find_barcode`'s triples, the one with the most bars
    first, each found only when asked for.

    Each bar group of at least `MIN_BARS` bars that ends in light, at either window size, is tried
    in order of its number of bars; those whose quadrilateral is plausible are symbols, one per
    symbol (a group centred inside a symbol already given is that symbol seen at the other window
    size). Where there is none, the search is repeated on the image framed by `BORDER_PX` of its
    own white (its 95th percentile): bars that run into the image's border then end in light
    there, and the border is their top or bottom edge. With `every`, the framed search runs
    after the symbols found without it as well, giving the symbols that run into the border."""
    height, width = gray.shape
    u0, v0, u1, v1 = (0, 0, width, height) if region is None else (
        max(int(np.floor(region[0])), 0), max(int(np.floor(region[1])), 0),
        min(int(np.ceil(region[2])) + 1, width), min(int(np.ceil(region[3])) + 1, height))
    if u1 - u0 < MIN_BAR_LENGTH_PX or v1 - v0 < MIN_BAR_LENGTH_PX:
        return
    crop = np.ascontiguousarray(gray[v0:v1, u0:u1])
    given = []
    for corners, n, w in _symbols_in(crop, region is not None, 0, min_contrast, windows, scanlines):
        given.append(corners.astype(np.float32).reshape(-1, 1, 2))
        yield corners + [u0, v0], n, w
    if not given or every:
        white = float(np.percentile(crop, 95))
        framed = cv2.copyMakeBorder(crop, *(BORDER_PX,) * 4, cv2.BORDER_CONSTANT, value=white)
        for corners, n, w in _symbols_in(framed, region is not None, BORDER_PX, min_contrast, windows,
                                         scanlines):
            corners = corners - BORDER_PX
            centre = tuple(float(x) for x in corners.mean(axis=0))
            if not any(cv2.pointPolygonTest(c, centre, False) >= 0 for c in given):
                yield corners + [u0, v0], n, w


def _symbols_in(crop: np.ndarray, in_region: bool, border: int = 0, min_contrast: float = MIN_CONTRAST_DN,
                windows: Sequence[int] = WINDOWS_PX, scanlines: int | None = None
                ) -> Iterator[tuple[np.ndarray, int, float]]:
    groups = []
    for window in windows:
        groups.extend(g for g in group_bars(bar_candidates(dark_mask(crop, window, min_contrast)))
                      if len(g) >= MIN_BARS)
    groups.sort(key=len, reverse=True)  # stable: the smaller window first among equals
    given: list[np.ndarray] = []
    for group in groups:
        centre = np.mean([b.centre for b in group], axis=0)
        if any(cv2.pointPolygonTest(c, (float(centre[0]), float(centre[1])), False) >= 0 for c in given):
            continue
        if not _ends_in_light(crop, group, min_contrast):
            continue
        corners = bar_quadrilateral(crop, group, min_contrast, scanlines)
        if corners is None or not _plausible(corners, group):
            continue
        if in_region and not _inside(corners - border, (crop.shape[0] - 2 * border,
                                                        crop.shape[1] - 2 * border)):
            continue  # an edge walked out of the region searched: not the symbol found in it
        given.append(corners.astype(np.float32).reshape(-1, 1, 2))
        yield corners, len(group), max(b.width for b in group)


def occluded_symbols(gray: np.ndarray, min_contrast: float = MIN_CONTRAST_DN
                     ) -> Iterator[tuple[np.ndarray, int, float]]:
    """Symbols whose bars an occluder touches (a thumb across them): as `iter_barcodes`' triples.

    Where a dark occluder touches the bars, the dark mask joins them into one blob that is no bar.
    The occluder is the dark (below the midpoint over the larger window, `WINDOWS_PX`[-1]) that
    holds an `OCCLUDER_PX` square — bars and the spaces between them hold none — and is cut out of
    the dark mask (grown by 2 px); the bars' pieces outside it are grouped as bars are, and a bar
    may end in light or in the occluder. Where no edge to light bounds the group on a side, the
    bars' own ends are that side (the quadrilateral is of the bars' visible part)."""
    dark = dark_mask(gray, WINDOWS_PX[-1], min_contrast)
    occluder = cv2.morphologyEx(dark, cv2.MORPH_OPEN, np.ones((OCCLUDER_PX, OCCLUDER_PX), np.uint8))
    if not occluder.any():
        return
    blocked = cv2.dilate(occluder, np.ones((5, 5), np.uint8))
    pieces = dark_mask(gray, WINDOWS_PX[0], min_contrast) & ~blocked
    given: list[np.ndarray] = []
    for group in (g for g in group_bars(bar_candidates(pieces)) if len(g) >= MIN_BARS):
        centre = np.mean([b.centre for b in group], axis=0)
        if any(_holds(c, centre) for c in given) or not _ends_in_light(gray, group, min_contrast, blocked):
            continue
        corners = bar_quadrilateral(gray, group, min_contrast, OPEN_SCANLINES, occluded=True)
        if corners is None or not _plausible(corners, group):
            continue
        given.append(corners)
        yield corners, len(group), max(b.width for b in group)


def _inside(corners: np.ndarray, shape: tuple[int, int]) -> bool:
    """Every corner within the image of `shape` (rows, columns)."""
    return bool(np.all(corners >= -1.0) and np.all(corners <= np.array(shape[::-1]) + 1.0))


def _clear_of_border(corners: np.ndarray, shape: tuple[int, int], margin_px: float = 1.0) -> bool:
    """Every corner at least `margin_px` inside the image of `shape` (rows, columns)."""
    return bool(np.all(corners >= margin_px) and np.all(corners <= np.array(shape[::-1]) - 1.0 - margin_px))


def _ends_in_light(gray: np.ndarray, group: Sequence[_Bar], min_contrast: float = MIN_CONTRAST_DN,
                   blocked: np.ndarray | None = None) -> bool:
    """Most bars of a barcode end in light (the label's white above and below the bars), or in the
    `blocked` mask's occluder where one is given."""
    light = 0
    for bar in group:
        ends = np.array([bar.centre + s * (0.5 * bar.length + 3.0) * bar.axis for s in (-1, 1)])
        middle = float(_sample(gray, bar.centre[None, :])[0])
        bright = _sample(gray, ends) > middle + min_contrast
        if blocked is not None:
            bright |= _sample(blocked, ends) > 127
        light += bool(np.all(bright))
    return light >= 0.5 * len(group)


def _plausible(corners: np.ndarray, group: Sequence[_Bar]) -> bool:
    """A convex quadrilateral whose height is about the bars' length."""
    if not cv2.isContourConvex(corners.astype(np.float32).reshape(-1, 1, 2)):
        return False
    height = 0.5 * (np.linalg.norm(corners[3] - corners[0]) + np.linalg.norm(corners[2] - corners[1]))
    length = float(np.median([b.length for b in group]))
    return 0.7 * length < height < 1.4 * length + 4.0


# 3.-6. Rectify, measure, classify, decode --------------------------------------------------------
def rectify(gray: np.ndarray, corners_px: np.ndarray, margin_px: int = 4
            ) -> tuple[np.ndarray, float, float]:
    """The quadrilateral warped onto a rectangle of its mean width × height plus `margin_px` each
    side: (image, width, height)."""
    c = np.asarray(corners_px, dtype=np.float32)
    width = 0.5 * float(np.linalg.norm(c[1] - c[0]) + np.linalg.norm(c[2] - c[3]))
    height = 0.5 * float(np.linalg.norm(c[3] - c[0]) + np.linalg.norm(c[2] - c[1]))
    m = float(margin_px)
    target = np.array([[m, m], [m + width, m], [m + width, m + height], [m, m + height]], np.float32)
    H = cv2.getPerspectiveTransform(c, target)
    size = (int(np.ceil(width + 2 * m)) + 1, int(np.ceil(height + 2 * m)) + 1)
    warped = cv2.warpPerspective(gray, H, size, flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return warped, width, height


def _profile(rectified: np.ndarray, width: float, height: float, margin_px: int,
             samples_per_px: int = 4) -> tuple[np.ndarray, float]:
    """The mean of the middle rows' profiles, from 1.5 px before the first bar to 1.5 px after the
    last: (profile, sample spacing in px)."""
    m = float(margin_px)
    half_rows = 0.5 * PROFILE_ROWS_FRACTION * height
    rows = m + 0.5 * height + np.linspace(-half_rows, half_rows, max(3, int(2 * half_rows) + 1))
    n = int(np.ceil((width + 3.0) * samples_per_px)) + 1
    u = np.linspace(m - 1.5, m + width + 1.5, n)
    points = np.stack(np.broadcast_arrays(u[None, :], rows[:, None]), axis=-1)
    return _sample(rectified, points).mean(axis=0), (width + 3.0) / (n - 1)


def read_barcode(image: np.ndarray, candidates: Sequence[Pattern] | None = None,
                 prior: tuple[float, float, float, float] | None = None) -> Reading:
    """Find, rectify, measure, classify and decode the barcode in `image` (module docstring)."""
    return _read(image, candidates, prior, every=False)[0]


def read_barcodes(image: np.ndarray, candidates: Sequence[Pattern] | None = None,
                  prior: tuple[float, float, float, float] | None = None) -> list[Reading]:
    """Every symbol in `image` (up to `MAX_GROUPS`), each read as `read_barcode` reads one: first
    the one `read_barcode` returns, then the others, the most bars first; [] where none is found."""
    readings = _read(image, candidates, prior, every=True)
    return [r for r in readings if r.found]


def _read(image: np.ndarray, candidates: Sequence[Pattern] | None,
          prior: tuple[float, float, float, float] | None, every: bool) -> list[Reading]:
    gray = np.ascontiguousarray(luma(image))
    if not candidates or not all(p.print_known for p in candidates):
        return _read_open(image, gray, candidates, prior, every)
    symbols, searched, first = iter(()), "", None
    if prior is not None:
        u0, v0, u1, v1 = prior
        du, dv = PRIOR_MARGIN * (u1 - u0) + 10, PRIOR_MARGIN * (v1 - v0) + 10
        symbols, searched = iter_barcodes(gray, (u0 - du, v0 - dv, u1 + du, v1 + dv), every), "prior"
        first = next(symbols, None)
    if first is None:
        symbols, searched = iter_barcodes(gray, every=every), "image"
        first = next(symbols, None)
    if first is None:
        return [Reading(False, classified_as=UNREADABLE if candidates else None)]
    found = itertools.islice(itertools.chain([first], symbols), MAX_GROUPS)
    margin = 4
    tried, whole = [], {}
    for corners, n_bars, widest_px in found:
        rectified, printed_px, bar_px = rectify(gray, corners, margin)
        decoded = _decode(image, corners, rectified, widest_px, whole)
        tried.append((corners, n_bars, rectified, printed_px, bar_px, decoded))
        if not every and decoded is not None and _clear_of_border(corners, gray.shape):
            break
    # The first symbol decoded clear of the image's border, else the first decoded, else the one
    # with the most bars.
    decoded_ones = [k for k, t in enumerate(tried) if t[-1] is not None]
    clear = [k for k in decoded_ones if _clear_of_border(tried[k][0], gray.shape)]
    best = (clear + decoded_ones + [0])[0]
    order = [best] + ([k for k in range(len(tried)) if k != best] if every else [])
    return [_reading(*tried[k], searched, margin, candidates, gray.shape) for k in order]


def relative_contrast(gray: np.ndarray) -> float:
    """The least swing (DN) that separates a bar from a space in `gray`: `CONTRAST_FRACTION` of
    its range (1st to 99th percentile), between `MIN_CONTRAST_FLOOR_DN` and `MIN_CONTRAST_DN` — a
    print of 20 grey levels is found, a full-range one is searched as before."""
    step = max(1, int(np.sqrt(gray.size / 20_000)))  # the percentiles of a subsample
    low, high = np.percentile(gray[::step, ::step], (1, 99))
    return float(np.clip(CONTRAST_FRACTION * (high - low), MIN_CONTRAST_FLOOR_DN, MIN_CONTRAST_DN))


def _around(text: str, quad: np.ndarray, shape: tuple[int, int]
            ) -> tuple[tuple[float, float, float, float], tuple[int, ...]]:
    """Where to look for the bars of the symbol zxing-cpp read as `text` on the scanlines of
    `quad`, and at which mask window: the region reaching `QUIET_MODULES` narrow modules beyond
    both ends and `ZXING_GROW` of its length above and below the scanlines (the bars' height is
    not in `quad`), and a window of `WINDOW_MODULES` modules (wide elements are 2-3)."""
    tl, tr, br, bl = np.asarray(quad, float)
    length = max(float(np.linalg.norm(tr - tl)), 1.0)
    try:
        module = length / len(code39_modules(text))
    except ValueError:
        module = length / 100.0
    along = (tr - tl) / length
    across = np.array([-along[1], along[0]])
    reach_along = QUIET_MODULES * module + 10.0
    reach_across = ZXING_GROW * length + 10.0
    points = np.array([c + a * reach_along * along + b * reach_across * across
                       for c in (tl, tr, br, bl) for a in (-1, 1) for b in (-1, 1)])
    lo, hi = points.min(axis=0), points.max(axis=0)
    window = int(np.clip(WINDOW_MODULES * module, WINDOWS_PX[0], WINDOWS_PX[-1])) | 1
    return ((max(lo[0], 0.0), max(lo[1], 0.0), min(hi[0], shape[1] - 1.0), min(hi[1], shape[0] - 1.0)),
            (window,))


def _read_open(image: np.ndarray, gray: np.ndarray, candidates: Sequence[Pattern] | None,
               prior: tuple[float, float, float, float] | None, every: bool) -> list[Reading]:
    """`read_barcodes` where no candidate is a known print (module docstring, "found"): zxing-cpp
    on the whole image first; our finder where the prior, else zxing-cpp's symbols, lie, then in
    the whole image; a group is a symbol only where it decodes, has Code 39's structure
    (`structure.code39_structure`) or is classified; zxing-cpp's symbols that no group holds are
    read from its own quadrilateral."""
    min_contrast = relative_contrast(gray)
    zxing = decode_code39_quads(image if np.ndim(image) == 2 else gray)
    whole = {"symbols": [(text, quad.mean(axis=0)) for text, quad in zxing]}
    searches = []  # (region, where, the zxing-cpp symbol centre the group must hold)
    if prior is not None:
        u0, v0, u1, v1 = prior
        du, dv = PRIOR_MARGIN * (u1 - u0) + 10, PRIOR_MARGIN * (v1 - v0) + 10
        searches.append(((u0 - du, v0 - dv, u1 + du, v1 + dv), WINDOWS_PX, "prior", None))
    else:
        searches += [(*_around(text, quad, gray.shape), "image", quad.mean(axis=0)) for text, quad in zxing]
    readings: list[Reading] = []
    unresolved: list[Reading] = []
    for region, windows, searched, centre in searches + [(None, WINDOWS_PX, "image", None)]:
        if region is None and not every and any(
                r.decoded is not None and _clear_of_border(r.corners_px, gray.shape) for r in readings):
            break  # zxing-cpp's symbols were all found where it read them
        for corners, n_bars, widest_px in itertools.islice(
                iter_barcodes(gray, region, every, min_contrast, windows, OPEN_SCANLINES), MAX_GROUPS):
            if centre is not None and not _holds(corners, centre):
                continue  # not the symbol zxing-cpp read here
            if any(_holds(r.corners_px, corners.mean(axis=0)) for r in readings):
                continue  # a symbol read already
            reading = _read_group(image, gray, corners, n_bars, widest_px, whole, candidates,
                                  min_contrast)
            reading.searched = searched
            if reading.decoded is None and reading.structure != CODE39 and not reading.readable:
                unresolved += [reading] if reading.structure == UNRESOLVED else []
                continue  # not shown to be a Code 39 symbol
            readings.append(reading)
            if centre is not None or (not every and reading.decoded is not None
                                      and _clear_of_border(corners, gray.shape)):
                break
    if not any(r.decoded is not None for r in readings):  # an occluder may have joined the bars
        for corners, n_bars, widest_px in itertools.islice(occluded_symbols(gray, min_contrast), MAX_GROUPS):
            reading = _read_group(image, gray, corners, n_bars, widest_px, whole, candidates, min_contrast)
            reading.searched = "occluded"
            if reading.decoded is not None or reading.readable:
                readings.append(reading)
                break
    for text, quad in zxing:
        if not any(_holds(r.corners_px, quad.mean(axis=0)) for r in readings if r.decoded is not None):
            readings.append(_zxing_reading(text, quad, candidates))
    if not readings:
        none = Reading(False, classified_as=UNREADABLE if candidates else None)
        if unresolved:  # bars, but too fine to tell whether they are Code 39
            none.corners_px, none.bars, none.reason = unresolved[0].corners_px, unresolved[0].bars, UNRESOLVED
            none.structure = UNRESOLVED
        return [none]
    # The first decoded clear of the image's border, else the first decoded, else the most bars.
    readings.sort(key=lambda r: (r.decoded is None, not _clear_of_border(r.corners_px, gray.shape), -r.bars))
    return readings if every else readings[:1]


def _read_group(image: np.ndarray, gray: np.ndarray, corners: np.ndarray, n_bars: int, widest_px: float,
                whole: dict, candidates: Sequence[Pattern] | None, min_contrast: float) -> Reading:
    """One found group read: rectified, decoded, its structure judged, classified (if candidates)."""
    margin = 4
    rectified, printed_px, bar_px = rectify(gray, corners, margin)
    decoded = _decode_checked(image, corners, rectified, widest_px, whole)
    reading = Reading(True, corners, printed_px, bar_px, bars=n_bars, reason="", decoded=decoded)
    profile, spacing = _profile(rectified, printed_px, bar_px, margin)
    window = max(3, int(round(widest_px / spacing)))
    perceived = perceived_intervals(profile, local_midpoint_threshold(profile, window, min_contrast))
    reading.structure = code39_structure(perceived, printed_px)[0]
    if candidates:
        _classify(reading, profile, spacing, candidates, _profile_in_view(corners, gray.shape), min_contrast)
        _decoded_decides(reading, candidates)
    else:
        _measure_without_candidates(reading)
        reading.readable = decoded is not None
        reading.reason = "" if reading.readable else "not_decoded"
    return reading


def _holds(corners: np.ndarray, point: np.ndarray) -> bool:
    """`point` lies in the quadrilateral `corners` (or on its edge)."""
    outline = np.asarray(corners, np.float32).reshape(-1, 1, 2)
    return cv2.pointPolygonTest(outline, (float(point[0]), float(point[1])), False) >= 0


def _zxing_reading(text: str, quad: np.ndarray, candidates: Sequence[Pattern] | None) -> Reading:
    """The reading of a symbol only zxing-cpp found: its quadrilateral as the corners."""
    width = 0.5 * float(np.linalg.norm(quad[1] - quad[0]) + np.linalg.norm(quad[2] - quad[3]))
    reading = Reading(True, np.asarray(quad, float), width, bars=0, searched="zxing", reason="",
                      decoded=text, readable=True, structure=CODE39)
    if candidates:
        reading.classified_as = UNREADABLE
        _decoded_decides(reading, candidates)
    else:
        _measure_without_candidates(reading)
    return reading


def _decoded_decides(reading: Reading, candidates: Sequence[Pattern]) -> None:
    """A decoded text settles the class: the candidate it is (by its symbol characters or their
    full-ASCII reading), else none ("no_match") — whatever the interval match said."""
    if reading.decoded is None:
        return
    readings = {reading.decoded, full_ascii_text(reading.decoded)}
    named = [p for p in candidates if p.name in readings or p.text in readings]
    if named:
        reading.classified_as, reading.readable, reading.reason = named[0].name, True, ""
        if not np.isfinite(reading.px_per_period) or reading.px_per_period_source != "candidate":
            reading.px_per_period = reading.printed_width_px / _periods(named[0], reading.wide_narrow
                                                                        if np.isfinite(reading.wide_narrow)
                                                                        else RATIO_RANGE[1])
            reading.px_per_period_source = "candidate"
    else:
        reading.classified_as, reading.readable, reading.reason = UNREADABLE, False, "no_match"


def _reading(corners: np.ndarray, n_bars: int, rectified: np.ndarray, printed_px: float, bar_px: float,
             decoded: str | None, searched: str, margin: int, candidates: Sequence[Pattern] | None,
             shape: tuple[int, int]) -> Reading:
    """The reading of one found symbol: measured, classified among `candidates` (if any)."""
    height, width = shape
    reading = Reading(True, corners, printed_px, bar_px, bars=n_bars, searched=searched, reason="")
    reading.decoded = decoded
    profile, spacing = _profile(rectified, printed_px, bar_px, margin)
    inside = _profile_in_view(corners, shape)
    if candidates:
        _classify(reading, profile, spacing, candidates, inside)
    else:
        _measure_without_candidates(reading)
        reading.readable = reading.decoded is not None
        reading.reason = "" if reading.readable else "not_decoded"
    return reading


def _profile_in_view(corners: np.ndarray, shape: tuple[int, int], margin_px: float = 0.0) -> bool:
    """The rows `_profile` reads — the middle `PROFILE_ROWS_FRACTION` of the bars' height, from
    `margin_px` before the first bar to as far past the last — lie wholly in the image of `shape`
    (rows, columns); bars cut off above or below them do not matter, nor a symbol whose first or
    last bar is the image's edge."""
    tl, tr, br, bl = np.asarray(corners, float)
    points = []
    for f in (0.5 - 0.5 * PROFILE_ROWS_FRACTION, 0.5 + 0.5 * PROFILE_ROWS_FRACTION):
        left, right = tl + f * (bl - tl), tr + f * (br - tr)
        outward = (right - left) / max(float(np.linalg.norm(right - left)), 1e-9)
        points += [left - margin_px * outward, right + margin_px * outward]
    points = np.array(points)
    return bool(np.all((points >= -1.0) & (points <= [shape[1], shape[0]])))  # ½ px beyond the edge


def _periods(pattern: Pattern, ratio: float | None = None) -> float:
    """Narrow periods (bar + space) in `pattern`'s printed width: at its own print, or — a print of
    unknown ratio — at the wide:narrow `ratio` (2:1 gives the most, the densest reading)."""
    if pattern.print_known or ratio is None or not pattern.text:
        return pattern.printed_width_mm / pattern.period_mm
    return 0.5 * print_edges(pattern, ratio, 0.0)[1]


def _classify(reading: Reading, profile: np.ndarray, spacing: float, candidates: Sequence[Pattern],
              inside: bool, min_contrast: float = MIN_CONTRAST_DN) -> None:
    # ρ_c per candidate; a print of unknown ratio is gated at the 2:1 that resolves it best, and its
    # winner measured at the ratio the classifier estimates.
    rho = {p.name: reading.printed_width_px / _periods(p, RATIO_RANGE[0]) for p in candidates}
    reading.classified_as = UNREADABLE
    if not inside:
        reading.reason = "out_of_view"
        reading.px_per_period, reading.px_per_period_source = _mean_rho(rho)
        return
    if max(rho.values()) < NYQUIST_PX_PER_PERIOD:
        reading.reason = "below_nyquist"
        reading.px_per_period, reading.px_per_period_source = _mean_rho(rho)
        return
    window_px = float(np.mean(list(rho.values())))
    results = [match_intervals(p, spacing, candidates, window_px, min_contrast)
               for p in (profile, profile[::-1])]
    best = min((0, 1), key=lambda k: min(results[k].mse.values(), default=np.inf))
    result = results[best]
    reading.mse, reading.margin, reading.reversed = result.mse, result.margin, bool(best)
    reading.wide_narrow, reading.bar_bias = result.wide_narrow, result.bar_bias
    reading.excess, reading.character_excess = result.excess, result.character_excess
    if np.isfinite(result.wide_narrow):
        rho = {p.name: reading.printed_width_px / _periods(p, result.wide_narrow) for p in candidates}
    if result.readable and rho[result.classified_as] < NYQUIST_PX_PER_PERIOD:
        reading.reason = "below_nyquist"
        reading.px_per_period = rho[result.classified_as]
        return
    reading.classified_as, reading.readable, reading.reason = (
        result.classified_as, result.readable, result.reason)
    if result.readable:
        reading.px_per_period, reading.px_per_period_source = rho[result.classified_as], "candidate"
    else:
        reading.px_per_period, reading.px_per_period_source = _mean_rho(rho)


def _mean_rho(rho: dict[str, float]) -> tuple[float, str]:
    return float(np.mean(list(rho.values()))), "candidates_mean"


def _measure_without_candidates(reading: Reading) -> None:
    """ρ from the decoded text's module count (2 modules per period); unknown (nan) otherwise —
    the narrow elements' widths are no measure of it near and below Nyquist, where they merge."""
    if reading.decoded is None:
        return
    try:
        modules = len(code39_modules(reading.decoded))
    except ValueError:
        return
    reading.px_per_period = 2.0 * reading.printed_width_px / modules
    reading.px_per_period_source = "decoded"


def flatten_shading(gray: np.ndarray, widest_px: float) -> np.ndarray:
    """`gray` divided by its local white — the maximum over a window wider than the widest bar,
    smoothed — scaled to 255: a shadow across the symbol no longer moves a global threshold."""
    window = int(2 * widest_px + 5) | 1
    white = cv2.GaussianBlur(cv2.dilate(gray, np.ones((window, window), np.uint8)), (0, 0), 0.5 * window)
    return np.clip(255.0 * gray / np.maximum(white, 1.0), 0, 255).astype(np.float32)


def _decode(image: np.ndarray, corners: np.ndarray, rectified: np.ndarray, widest_px: float,
            whole: dict) -> str | None:
    """zxing-cpp on the found region, then on the rectified symbol given a quiet zone, then on
    that with its shading flattened, then on the symbol rectified at `UPSAMPLE`× with cubic
    interpolation (thin bars that linear resampling softened), then on the whole image, keeping
    only a symbol whose centre lies inside the quadrilateral (the whole image's symbols are kept
    in `whole` for the next quadrilateral of the same image)."""
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    grow = DECODE_MARGIN * (hi - lo) + 10.0
    text = decode_code39(image, (*(lo - grow), *(hi + grow)))
    if text is None:
        text = _decode_padded(rectified, widest_px)
    if text is None:
        fine = _upsampled(image, corners)
        if fine is not None:
            text = _decode_padded(fine, UPSAMPLE * widest_px)
    if text is None:
        outline = np.asarray(corners, np.float32).reshape(-1, 1, 2)
        if "symbols" not in whole:
            whole["symbols"] = decode_code39_symbols(image)
        for symbol, centre in whole["symbols"]:
            if cv2.pointPolygonTest(outline, (float(centre[0]), float(centre[1])), False) >= 0:
                return symbol
    return text


def _decode_checked(image: np.ndarray, corners: np.ndarray, rectified: np.ndarray, widest_px: float,
                    whole: dict) -> str | None:
    """`_decode`'s attempts where a text must be confirmed: zxing-cpp's reading of the image's own
    pixels (the whole image's symbol inside the quadrilateral, or the found region) stands alone;
    a text read only from resampled pixels (the rectified symbol, flattened, at `UPSAMPLE`×) must
    be read by two of them — one alone, from a blurred symbol, has spelled a wrong text."""
    for symbol, centre in whole["symbols"]:
        if _holds(corners, centre):
            return symbol
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    grow = DECODE_MARGIN * (hi - lo) + 10.0
    text = decode_code39(image, (*(lo - grow), *(hi + grow)))
    if text is not None:
        return text
    texts = _decodes_padded(rectified, widest_px)
    fine = _upsampled(image, corners)
    if fine is not None:
        texts += _decodes_padded(fine, UPSAMPLE * widest_px)
    read = [t for t in texts if t is not None]
    confirmed = [t for t in read if read.count(t) >= 2]
    return confirmed[0] if confirmed else None


def _upsampled(image: np.ndarray, corners: np.ndarray) -> np.ndarray | None:
    """The symbol rectified at `UPSAMPLE`× with cubic interpolation, or None beyond `MAX_UPSAMPLED_PX`."""
    gray = np.ascontiguousarray(luma(image))
    c = np.asarray(corners, np.float32)
    width = UPSAMPLE * 0.5 * float(np.linalg.norm(c[1] - c[0]) + np.linalg.norm(c[2] - c[3]))
    height = UPSAMPLE * 0.5 * float(np.linalg.norm(c[3] - c[0]) + np.linalg.norm(c[2] - c[1]))
    if width * height > MAX_UPSAMPLED_PX:
        return None
    target = np.array([[0, 0], [width, 0], [width, height], [0, height]], np.float32)
    H = cv2.getPerspectiveTransform(c, target)
    return cv2.warpPerspective(gray, H, (int(np.ceil(width)) + 1, int(np.ceil(height)) + 1),
                               flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)


def _decode_padded(rectified: np.ndarray, widest_px: float) -> str | None:
    """zxing-cpp on a rectified symbol given a quiet zone, then on that with its shading flattened."""
    return next((t for t in _decodes_padded(rectified, widest_px, lazy=True) if t is not None), None)


def _decodes_padded(rectified: np.ndarray, widest_px: float, lazy: bool = False):
    """zxing-cpp's texts (None where it reads none) of a rectified symbol given a quiet zone, and
    of that with its shading flattened: a list, or with `lazy` a generator that decodes each only
    when asked for."""
    quiet = max(10, int(0.1 * rectified.shape[1]))
    padded = cv2.copyMakeBorder(rectified, quiet, quiet, quiet, quiet, cv2.BORDER_REPLICATE)
    texts = (decode_code39(padded if k == 0 else flatten_shading(padded, widest_px)) for k in range(2))
    return texts if lazy else list(texts)
