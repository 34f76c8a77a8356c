"""Stereo localization of the object, Sec. VI-A: background subtraction and triangulation.

Cameras are pinholes with intrinsics K (pixels; Dexter's: f = 837, principal point (319.5, 239.5)
for 640×480, DESIGN §6) and poses X_WC (4×4, camera C in world W) in Drake's camera convention:
+z_C forward along the optical axis, +x_C right, +y_C down, so pixel (u, v) ~ K p_CP / z.
"""

from __future__ import annotations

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
