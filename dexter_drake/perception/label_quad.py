"""The label's square and the box face's edges, found in pixels (the eyes of dexter.sensors).

The label (labelled_box.py) is a white square with a wide white quiet zone around its bars, on
the box's tan robot-facing face. In a region of interest (from the robot's own estimate of where
the label is — never from the plant's pose):

1. `label_quad`: threshold the smallest colour channel (white is bright in all three, tan is dark
   in blue, the bars are black) with Otsu, take the largest blob's convex hull and reduce it to
   four corners; then refine each side to sub-pixel accuracy: along the side's normal, the
   profile's crossing of the level half-way between the white inside and the face outside, at 15
   places along the side, and a total-least-squares line through them; the corners are the lines'
   intersections. Returned top-left, top-right, bottom-right, bottom-left (image u right, v down).
2. `quad_centre`: the intersection of the diagonals — the image of the square's centre under any
   perspective view (a projective invariant), unlike the corners' mean.
3. `face_edges`: along one image row through the label, where the box face ends on either side:
   scanning outward from the label's edge, the first sub-pixel crossing of half the step between
   the face's own luma (the median of the margin next to the label) and what lies beyond (a palm,
   the side face, the background). Used, in both views of the rectified stereo pair, for the box's
   width along the squeeze axis.

The sampling, the crossings, the line fit and the intersections are the barcode reader's own
(perception.subpixel): one implementation of sub-pixel edges for both.
"""

from __future__ import annotations

import cv2
import numpy as np

from dexter_drake.perception.camera_model import luma
from dexter_drake.perception.subpixel import fit_line, intersect, rising_crossing, sample

SIDE_SAMPLES = 15
PROFILE_HALF_PX = 5.0
PROFILE_STEP_PX = 0.25
FACE_STEP_DN = 20.0  # a luma change of this much ends the face (a palm, the side face, the sky)


def _channel_min(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    return image.astype(np.float32) if image.ndim == 2 else image[..., :3].min(axis=2).astype(np.float32)


def _order_corners(corners: np.ndarray) -> np.ndarray:
    """TL, TR, BR, BL of four points (u right, v down)."""
    c = np.asarray(corners, dtype=float)
    s, d = c.sum(axis=1), c[:, 1] - c[:, 0]
    return np.array([c[np.argmin(s)], c[np.argmin(d)], c[np.argmax(s)], c[np.argmax(d)]])


def _refine_side(signal: np.ndarray, a: np.ndarray, b: np.ndarray, centre: np.ndarray):
    """A line (point, unit direction) through the sub-pixel edge between corners a and b."""
    t = (b - a) / np.linalg.norm(b - a)
    n = np.array([t[1], -t[0]])
    if np.dot(n, 0.5 * (a + b) - centre) < 0:
        n = -n  # outward
    s = np.arange(-PROFILE_HALF_PX, PROFILE_HALF_PX + 1e-9, PROFILE_STEP_PX)
    base = a[None, :] + np.linspace(0.2, 0.8, SIDE_SAMPLES)[:, None] * (b - a)[None, :]
    profiles = sample(signal, base[:, None, :] + s[None, :, None] * n[None, None, :])
    insides, outsides = np.median(profiles[:, s < -3], axis=1), np.median(profiles[:, s > 3], axis=1)
    points = []
    for p0, profile, inside, outside in zip(base, profiles, insides, outsides, strict=True):
        if inside - outside < 20.0:
            continue
        i = rising_crossing(-profile, -0.5 * (inside + outside))  # white inside → face outside
        if i is not None:
            points.append(p0 + (s[0] + i * PROFILE_STEP_PX) * n)
    if len(points) < SIDE_SAMPLES // 2:
        return None
    return fit_line(np.array(points), robust=False)  # total least squares


def label_quad(image: np.ndarray, roi: tuple[float, float, float, float],
               need: tuple[int, ...] = (0, 1, 2, 3)) -> np.ndarray | None:
    """The label square's corners (4 × 2, px, TL TR BR BL) inside `roi` = (u0, v0, u1, v1).

    A corner is NaN when one of its two sides has no edge to refine (the square cut by the image
    border: that side is the border); None when no four-sided bright blob is found there or a
    corner in `need` is NaN.
    """
    height, width = np.asarray(image).shape[:2]
    u0, v0 = max(int(np.floor(roi[0])), 0), max(int(np.floor(roi[1])), 0)
    u1, v1 = min(int(np.ceil(roi[2])), width), min(int(np.ceil(roi[3])), height)
    if u1 - u0 < 8 or v1 - v0 < 8:
        return None
    signal = _channel_min(image)
    crop = np.clip(signal[v0:v1, u0:u1], 0, 255).astype(np.uint8)
    _, mask = cv2.threshold(crop, 0, 1, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if count < 2:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    hull = cv2.convexHull(cv2.findNonZero((labels == largest).astype(np.uint8)))
    perimeter = cv2.arcLength(hull, True)
    approx = None
    for fraction in (0.01, 0.02, 0.04, 0.08):
        candidate = cv2.approxPolyDP(hull, fraction * perimeter, True)
        if len(candidate) == 4:
            approx = candidate
            break
    if approx is None:
        return None
    corners = _order_corners(approx.reshape(4, 2).astype(float) + [u0, v0])
    centre = corners.mean(axis=0)
    lines = [None if _on_border(corners[i], corners[(i + 1) % 4], width, height)
             else _refine_side(signal, corners[i], corners[(i + 1) % 4], centre) for i in range(4)]
    refined = np.full((4, 2), np.nan)
    for i in range(4):  # corner i lies on side i − 1 (from corner i − 1) and side i (to corner i + 1)
        if lines[(i - 1) % 4] is not None and lines[i] is not None:
            refined[i] = intersect(lines[(i - 1) % 4], lines[i])
            if np.linalg.norm(refined[i] - corners[i]) > 4.0:
                refined[i] = np.nan  # the refinement ran off: not a clean corner
    if any(np.isnan(refined[i]).any() for i in need):
        return None
    return refined


def _on_border(a: np.ndarray, b: np.ndarray, width: int, height: int, tolerance: float = 1.5) -> bool:
    """Both ends of a side on the same image border: the border, not an edge of the square."""
    for axis, limit in ((0, width - 1), (1, height - 1)):
        for edge in (0.0, limit):
            if abs(a[axis] - edge) <= tolerance and abs(b[axis] - edge) <= tolerance:
                return True
    return False


def quad_centre(corners: np.ndarray) -> np.ndarray:
    """The intersection of the diagonals TL–BR and TR–BL (px)."""
    c = np.asarray(corners, dtype=float)
    return intersect((c[0], c[2] - c[0]), (c[1], c[3] - c[1]))


def face_edges(image: np.ndarray, corners: np.ndarray, row: float, reach_px: float) -> np.ndarray | None:
    """(u_left, u_right): where the box face ends on `row`, left of the label's left side and
    right of its right side, searching at most `reach_px` beyond them; None if not found."""
    signal = luma(image)
    c = np.asarray(corners, dtype=float)

    def side_u(p, q):  # the label side p–q crossed at `row`
        return p[0] + (row - p[1]) / (q[1] - p[1]) * (q[0] - p[0])

    edges = []
    for start, direction in ((side_u(c[0], c[3]), -1.0), (side_u(c[1], c[2]), 1.0)):
        s = np.arange(3.0, 3.0 + reach_px, PROFILE_STEP_PX)
        profile = sample(signal, np.column_stack((start + direction * s, np.full(s.size, row))))
        face = float(np.median(profile[: max(4, int(2.0 / PROFILE_STEP_PX))]))
        away = np.abs(profile - face)
        beyond = np.nonzero(away > FACE_STEP_DN)[0]
        if beyond.size == 0:
            return None
        k = beyond[0]
        past = min(k + int(2.0 / PROFILE_STEP_PX), away.size - 1)
        i = rising_crossing(away[: past + 1], 0.5 * away[past])  # half-way up the step
        if i is None:
            return None
        edges.append(start + direction * (s[0] + i * PROFILE_STEP_PX))
    return np.array(edges)
