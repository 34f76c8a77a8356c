"""Sub-pixel edge primitives shared by the barcode reader and the eyes' label detector.

Both find straight edges of a planar label to a fraction of a pixel: the reader the bars'
quadrilateral (perception.reader, step 2), the eyes the white label square (perception.label_quad).
Each samples intensity profiles across an edge, takes the sub-pixel crossing of a level between
the two sides, fits a line to the crossings and intersects lines into corners. One implementation
of each step lives here:

- `sample`: bilinear samples of a float image at arbitrary (u, v) points, replicating the border;
- `rising_crossing`: the first linear-interpolated crossing of a level from below (dark → light);
- `fit_line`: an orthogonal line fit, robust (Huber) or exact least squares;
- `intersect`: where two such lines meet.

Image points are (u right, v down) px, pixel centres at integers.
"""

from __future__ import annotations

import cv2
import numpy as np

REMAP_COLUMNS = 1024  # cv2.remap's maps are limited to 32767 columns: sample in rows of this many


def sample(image: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear samples of a float32 (or uint8) `image` at `points` (... × 2), replicating beyond
    the border; the result has the points' shape less its last axis."""
    points = np.asarray(points)
    flat = points.reshape(-1, 2).astype(np.float32)
    n, cols = len(flat), REMAP_COLUMNS
    padded = np.zeros((-(-n // cols) * cols, 2), np.float32)
    padded[:n] = flat
    grid = padded.reshape(-1, cols, 2)
    values = cv2.remap(image, grid[..., 0], grid[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return values.reshape(-1)[:n].reshape(points.shape[:-1])


def rising_crossing(profile: np.ndarray, level: float) -> float | None:
    """Sub-sample index of the first rise of `profile` through `level` (dark → light), or None.
    A fall through `level` is the rise of −profile through −level."""
    above = profile >= level
    rises = np.flatnonzero(~above[:-1] & above[1:])
    if len(rises) == 0:
        return None
    i = rises[0]
    a, b = profile[i] - level, profile[i + 1] - level
    return float(i + a / (a - b))


def fit_line(points: np.ndarray, robust: bool = True) -> tuple[np.ndarray, np.ndarray] | None:
    """(a point on it, its unit direction): the line fitted to `points` (N × 2) by orthogonal
    distance — Huber-weighted (iterated to 0.01 px and 0.01 rad, the reader's bars), or with
    `robust` False the exact total least squares (the eyes' label sides, where 0.01 rad over a
    100 px side would be half a pixel); None for fewer than two points."""
    if len(points) < 2:
        return None
    distance = cv2.DIST_HUBER if robust else cv2.DIST_L2
    vx, vy, x0, y0 = cv2.fitLine(np.asarray(points, np.float32), distance, 0, 0.01, 0.01).ravel()
    return np.array([x0, y0], float), np.array([vx, vy], float)


def intersect(l1, l2) -> np.ndarray:
    """The intersection of two (point, direction) lines; LinAlgError if they are parallel."""
    (p, d), (q, e) = l1, l2
    s = np.linalg.solve(np.column_stack([d, -e]), q - p)
    return p + s[0] * d
