"""Exact pinhole views of a fronto-parallel barcode, for tests without Drake (Sec. VI-C, Table I).

A pattern's square sits at depth Z facing the camera; one millimetre covers f/Z/1000 pixels
(Table I: pixels per period = f·T/Z). Each pixel's value is the exact area average of the scene
over the pixel's square (pixel u spans [u - 1/2, u + 1/2], Drake's convention that pixel centres
are at integers and the principal point of a 640×480 camera is (319.5, 239.5)); the camera model
then adds blur, noise and quantisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dexter_drake.perception.barcodes import BAR_HEIGHT_FRACTION, Pattern
from dexter_drake.perception.camera_model import CameraModel, apply_camera_model

WHITE_DN = 230.0  # paper white under the lab's lights
BLACK_DN = 15.0  # printed bars
BACKGROUND_DN = 110.0  # the box face around the square
DEFAULT_CAMERA = CameraModel()


@dataclass(frozen=True)
class SyntheticView:
    """An image with where the pattern's square landed in it (u right, v down, in px)."""

    image: np.ndarray  # H×W×3 uint8
    corners_px: np.ndarray  # 4×2: top-left, top-right, bottom-right, bottom-left of the square
    scanline_px: tuple[np.ndarray, np.ndarray]  # left and right edge of the square at mid-height
    px_per_mm: float


def _coverage(lo: np.ndarray, hi: np.ndarray, edges: np.ndarray, inside: np.ndarray) -> np.ndarray:
    """Fraction of each [lo, hi] covered by the intervals between `edges` flagged `inside`."""
    lengths = np.diff(edges) * inside
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    return (np.interp(hi, edges, cumulative) - np.interp(lo, edges, cumulative)) / (hi - lo)


def synthesize_view(
    pattern: Pattern,
    depth_m: float,
    f_px: float = 837.0,
    size: tuple[int, int] = (480, 640),
    center_px: tuple[float, float] | None = None,
    camera: CameraModel | None = DEFAULT_CAMERA,
    rng: np.random.Generator | int | None = 0,
) -> SyntheticView:
    """Render `pattern` fronto-parallel at `depth_m`, centred on `center_px` (default: the axis).

    `camera=None` returns the ideal area-sampled image (rounded to uint8) without blur or noise.
    """
    height, width = size
    u_c, v_c = center_px if center_px is not None else ((width - 1) / 2, (height - 1) / 2)
    px_per_mm = f_px / depth_m / 1000.0
    half = 0.5 * pattern.size_mm * px_per_mm
    u = np.arange(width, dtype=float)
    v = np.arange(height, dtype=float)

    square_x = _coverage(u - 0.5, u + 0.5, np.array([u_c - half, u_c + half]), np.array([1.0]))
    square_y = _coverage(v - 0.5, v + 0.5, np.array([v_c - half, v_c + half]), np.array([1.0]))
    bar_half = BAR_HEIGHT_FRACTION * half
    band = np.array([v_c - bar_half, v_c + bar_half])
    band_y = _coverage(v - 0.5, v + 0.5, band, np.array([1.0]))
    edges = u_c - half + (pattern.quiet_zone_mm + pattern.edges_mm()) * px_per_mm
    is_bar = np.array([bar for bar, _ in pattern.intervals], dtype=float)
    bar_x = _coverage(u - 0.5, u + 0.5, edges, is_bar)

    square = np.outer(square_y, square_x)
    bars = np.outer(band_y, bar_x)
    ideal = BACKGROUND_DN * (1 - square) + WHITE_DN * (square - bars) + BLACK_DN * bars
    rgb = np.repeat(ideal[:, :, None], 3, axis=2)
    if camera is None:
        image = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
    else:
        image = apply_camera_model(rgb, camera, rng)
    corners = np.array(
        [[u_c - half, v_c - half], [u_c + half, v_c - half],
         [u_c + half, v_c + half], [u_c - half, v_c + half]]
    )
    scanline = (np.array([u_c - half, v_c]), np.array([u_c + half, v_c]))
    return SyntheticView(image, corners, scanline, px_per_mm)
