"""Stereo localization of the object, Sec. VI-A: background subtraction and triangulation.

Two estimates: `localize` triangulates the two foreground blobs' centroids (a point, any object);
`fit_box_pose` fits a box of known size — position and yaw about the vertical — to both views'
silhouettes (their convex hulls), for the inspected box whose yaw the reach needs.

Cameras are pinholes with intrinsics K (pixels; Dexter's: f = 837, principal point (319.5, 239.5)
for 640×480) and poses X_WC (4×4, camera C in world W) in Drake's camera convention:
+z_C forward along the optical axis, +x_C right, +y_C down, so pixel (u, v) ~ K p_CP / z.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from dexter_drake.perception.camera_model import luma

DEXTER_K = np.array([[837.0, 0.0, 319.5], [0.0, 837.0, 239.5], [0.0, 0.0, 1.0]])


def foreground_mask(
    image: np.ndarray, background: np.ndarray, threshold: float = 25.0, open_px: int = 3
) -> np.ndarray:
    """Pixels whose luma differs from the background by more than `threshold` DN (bool H×W).

    A morphological opening of `open_px` removes isolated noise pixels.
    """
    difference = np.abs(luma(image) - luma(background))
    mask = (difference > threshold).astype(np.uint8)
    if open_px > 1:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (open_px, open_px))
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    return mask.astype(bool)


def blob_centroid(mask: np.ndarray, convex: bool = False) -> np.ndarray | None:
    """Centroid (u, v) in px of the largest 8-connected component of `mask`; None if empty.

    With `convex` the component's convex hull is filled first: for a convex object (the box) its
    silhouette is convex, and pixels inside it that happen to match the background (a grey bar of
    the label against a grey table) are restored.
    """
    labels_count, labels, stats, centroids = cv2.connectedComponentsWithStats(
        np.asarray(mask, dtype=np.uint8), connectivity=8
    )
    if labels_count < 2:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if not convex:
        return centroids[largest].astype(float)
    points = cv2.findNonZero((labels == largest).astype(np.uint8))
    filled = np.zeros(labels.shape, np.uint8)
    cv2.fillConvexPoly(filled, cv2.convexHull(points), 1)
    moments = cv2.moments(filled, binaryImage=True)
    return np.array([moments["m10"], moments["m01"]]) / moments["m00"]


def projection_matrix(K: np.ndarray, X_WC: np.ndarray) -> np.ndarray:
    """3×4 P = K [R_CW | p_CWo_C], so that (u, v, 1) ~ P (p_WP, 1)."""
    X_CW = np.linalg.inv(np.asarray(X_WC, dtype=float))
    return np.asarray(K, dtype=float) @ X_CW[:3, :]


def project(K: np.ndarray, X_WC: np.ndarray, p_WP: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of world point p_WP in camera C."""
    uvw = projection_matrix(K, X_WC) @ np.append(np.asarray(p_WP, dtype=float), 1.0)
    return uvw[:2] / uvw[2]


def triangulate(
    pixel_L: np.ndarray, pixel_R: np.ndarray, K: np.ndarray, X_WL: np.ndarray, X_WR: np.ndarray
) -> np.ndarray:
    """p_WP from its pixels in the left and right cameras: linear triangulation (DLT).

    Each view gives two rows u·P₃ - P₁ and v·P₃ - P₂ of A (p, 1) = 0; p is A's least singular vector
    (Hartley & Zisserman, Multiple View Geometry §12.2). Exact pixels give the exact point.
    """
    rows = []
    for (u, v), X_WC in ((pixel_L, X_WL), (pixel_R, X_WR)):
        P = projection_matrix(K, X_WC)
        rows += [u * P[2] - P[0], v * P[2] - P[1]]
    A = np.array(rows)
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    homogeneous = np.linalg.svd(A)[2][-1]
    return homogeneous[:3] / homogeneous[3]


@dataclass(frozen=True)
class StereoFix:
    """A triangulated point and the blob centroids it came from."""

    p_WP: np.ndarray
    pixel_L: np.ndarray
    pixel_R: np.ndarray


def localize(
    image_L: np.ndarray,
    image_R: np.ndarray,
    background_L: np.ndarray,
    background_R: np.ndarray,
    K: np.ndarray,
    X_WL: np.ndarray,
    X_WR: np.ndarray,
    threshold: float = 25.0,
    convex: bool = False,
) -> StereoFix:
    """Background-subtract both views, take each foreground blob's centroid and triangulate it.

    `convex`: the object is convex, fill each blob's convex hull (`blob_centroid`). Raises
    ValueError when either view has no foreground.
    """
    pixel_L = blob_centroid(foreground_mask(image_L, background_L, threshold), convex)
    pixel_R = blob_centroid(foreground_mask(image_R, background_R, threshold), convex)
    missing = [name for name, px in (("left", pixel_L), ("right", pixel_R)) if px is None]
    if missing:
        views = " and ".join(missing)
        raise ValueError(f"nothing in view against the background in the {views} image")
    return StereoFix(triangulate(pixel_L, pixel_R, K, X_WL, X_WR), pixel_L, pixel_R)


def silhouette_hull(mask: np.ndarray) -> np.ndarray | None:
    """Convex hull (N × 2, u v in px) of the largest 8-connected component of `mask`, or None when
    the mask is empty. Its vertices are pixel centres: along a straight edge the outermost centres
    lie within a fraction of a pixel of the edge (pixel squares would overshoot it by up to 0.7 px,
    a ~5 mm bias in depth at 1 m)."""
    labels_count, labels, stats, _ = cv2.connectedComponentsWithStats(
        np.asarray(mask, dtype=np.uint8), connectivity=8)
    if labels_count < 2:
        return None
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    points = cv2.findNonZero((labels == largest).astype(np.uint8))
    return cv2.convexHull(points).reshape(-1, 2).astype(float)


def box_corners(p_WBo: np.ndarray, yaw: float, size) -> np.ndarray:
    """The 8 corners (8 × 3, m) of an upright box of `size` (x, y, z) centred at p_WBo, turned by
    `yaw` (rad) about the vertical."""
    c, s = math.cos(yaw), math.sin(yaw)
    R_WB = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    half = 0.5 * np.asarray(size, dtype=float)
    return np.array([np.asarray(p_WBo, dtype=float) + R_WB @ (half * np.array(signs))
                     for signs in itertools.product((-1, 1), repeat=3)])


def projected_silhouette(K: np.ndarray, X_WC: np.ndarray, p_WCorners: np.ndarray,
                         image_size: tuple[int, int]) -> np.ndarray | None:
    """The convex image (N × 2, px) of the corners in camera C, clipped to the image (width,
    height); None when a corner is behind the camera or nothing is left."""
    P = projection_matrix(K, X_WC)
    uvw = P @ np.vstack([p_WCorners.T, np.ones(len(p_WCorners))])
    if np.any(uvw[2] <= 1e-6):
        return None
    pixels = (uvw[:2] / uvw[2]).T.astype(np.float32)
    hull = cv2.convexHull(pixels)
    w, h = image_size
    image = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]], np.float32)
    area, clipped = cv2.intersectConvexConvex(hull, image.reshape(-1, 1, 2))
    if area <= 0 or clipped is None:
        return None
    return clipped.reshape(-1, 2).astype(float)


def _silhouette_residuals(params, hulls, K, X_WCs, size, image_size) -> np.ndarray:
    """Signed distances (px) of each observed hull vertex to the predicted silhouette's outline."""
    p, yaw = params[:3], params[3]
    corners = box_corners(p, yaw, size)
    out = []
    for hull, X_WC in zip(hulls, X_WCs, strict=True):
        predicted = projected_silhouette(K, X_WC, corners, image_size)
        if predicted is None:
            out.append(np.full(len(hull), 1e3))
            continue
        contour = predicted.astype(np.float32).reshape(-1, 1, 2)
        out.append([cv2.pointPolygonTest(contour, (float(u), float(v)), True) for u, v in hull])
    return np.concatenate(out)


@dataclass(frozen=True)
class BoxPoseFit:
    """A box pose fitted to silhouettes: centre p_WBo (m), yaw (rad), RMS residual (px)."""

    p_WBo: np.ndarray
    yaw: float
    rms_px: float
    iterations: int


def fit_box_pose(hulls: list[np.ndarray], K: np.ndarray, X_WCs: list[np.ndarray], size,
                 p0: np.ndarray, yaw0: float = 0.0, image_size: tuple[int, int] = (640, 480),
                 iterations: int = 30) -> BoxPoseFit:
    """Centre and yaw of an upright box of known `size` whose silhouettes are `hulls` in the
    cameras X_WCs (one or more views): Levenberg–Marquardt on the signed distances of the observed
    hull vertices to the outline of the box's projected, image-clipped silhouette, from (p0, yaw0).

    The outline is the convex image of the 8 corners, so the fit uses every visible edge: the top
    face's and the side faces' (a yawed box shows one ±y side). A view whose silhouette is cut by
    the image border still constrains the fit through its clipped outline. Yaw is in (−π/2, π/2]:
    a box's silhouette repeats every π.
    """
    x = np.array([*np.asarray(p0, dtype=float), float(yaw0)])
    steps = np.array([2e-4, 2e-4, 2e-4, 1e-3])  # central-difference steps: m, m, m, rad

    def residuals(params):
        return _silhouette_residuals(params, hulls, K, X_WCs, size, image_size)

    r = residuals(x)
    cost, damping, k = float(r @ r), 1e-3, 0
    for k in range(1, iterations + 1):  # noqa: B007
        J = np.column_stack([(residuals(x + dx) - residuals(x - dx)) / (2 * dx[i])
                             for i, dx in enumerate(np.diag(steps))])
        A, g = J.T @ J, J.T @ r
        improved = False
        while damping < 1e8:
            delta = -np.linalg.solve(A + damping * np.diag(np.diag(A) + 1e-12), g)
            trial = x + delta
            r_trial = residuals(trial)
            if float(r_trial @ r_trial) < cost:
                x, r, cost, improved = trial, r_trial, float(r_trial @ r_trial), True
                damping = max(damping / 3, 1e-7)
                break
            damping *= 4
        if not improved or np.all(np.abs(delta) < [1e-5, 1e-5, 1e-5, 1e-5]):
            break
    yaw = (x[3] + math.pi / 2) % math.pi - math.pi / 2
    return BoxPoseFit(x[:3].copy(), float(yaw), float(math.sqrt(cost / max(1, len(r)))), k)
