"""Sec. VI-A stereo localization: background subtraction, blob centroids, DLT triangulation."""

import numpy as np
import pytest

from dexter_drake.perception.camera_model import CameraModel, apply_camera_model
from dexter_drake.perception.stereo import (
    DEXTER_K,
    blob_centroid,
    foreground_mask,
    localize,
    project,
    triangulate,
)

# Drake camera axes in a world with +x forward, +y left, +z up: z_C = +x_W, x_C = -y_W, y_C = -z_W.
R_WC = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def camera_pose(p_WC, tilt_down=0.3, toe_in=0.0):
    """X_WC of a camera at p_WC looking forward, tilted down and turned about its own y."""
    ct, st, cy, sy = np.cos(tilt_down), np.sin(tilt_down), np.cos(toe_in), np.sin(toe_in)
    tilt = np.array([[1, 0, 0], [0, ct, st], [0, -st, ct]])  # about x_C: z_C dips toward +y_C
    turn = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])  # about y_C
    X = np.eye(4)
    X[:3, :3] = R_WC @ tilt @ turn
    X[:3, 3] = p_WC
    return X


X_WL = camera_pose([0.0, 0.125, 1.3], toe_in=0.06)
X_WR = camera_pose([0.0, -0.125, 1.3], toe_in=-0.06)
p_WO = np.array([0.95, 0.04, 0.95])  # the box on the table, ~1 m from the head


def test_exact_pixels_triangulate_exactly():
    pixel_L, pixel_R = project(DEXTER_K, X_WL, p_WO), project(DEXTER_K, X_WR, p_WO)
    assert 0 < pixel_L[0] < 640 and 0 < pixel_R[1] < 480
    assert np.linalg.norm(triangulate(pixel_L, pixel_R, DEXTER_K, X_WL, X_WR) - p_WO) < 1e-6


def test_triangulation_degrades_gracefully_with_pixel_noise():
    rng = np.random.default_rng(1)
    pixel_L = project(DEXTER_K, X_WL, p_WO) + rng.normal(0, 0.25, 2)
    pixel_R = project(DEXTER_K, X_WR, p_WO) + rng.normal(0, 0.25, 2)
    assert np.linalg.norm(triangulate(pixel_L, pixel_R, DEXTER_K, X_WL, X_WR) - p_WO) < 5e-3


def render_sphere(X_WC, background, p_W, radius, colour=(200, 40, 40)):
    """Exact silhouette of a sphere: pixels whose ray passes within `radius` of its centre."""
    height, width = background.shape[:2]
    u, v = np.meshgrid(np.arange(width), np.arange(height))
    rays_C = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(DEXTER_K).T
    rays_C /= np.linalg.norm(rays_C, axis=-1, keepdims=True)
    X_CW = np.linalg.inv(X_WC)
    p_C = X_CW[:3, :3] @ p_W + X_CW[:3, 3]
    along = rays_C @ p_C
    miss = np.linalg.norm(rays_C * along[..., None] - p_C, axis=-1)
    image = background.copy()
    image[(miss < radius) & (along > 0)] = colour
    return image


def test_background_subtraction_finds_the_blob_centre():
    rng = np.random.default_rng(0)
    ramp = np.linspace(0, 60, 640)[None, :, None]
    backgrounds = [(90 + 40 * rng.random((480, 640, 1)) + ramp).repeat(3, 2) for _ in range(2)]
    poses = (X_WL, X_WR)
    images = [render_sphere(X, bg, p_WO, 0.05) for X, bg in zip(poses, backgrounds, strict=True)]
    camera = CameraModel()
    seen = [apply_camera_model(im, camera, s) for s, im in enumerate(images)]
    empty = [apply_camera_model(bg, camera, 10 + s) for s, bg in enumerate(backgrounds)]
    fix = localize(*seen, *empty, DEXTER_K, X_WL, X_WR)
    assert np.linalg.norm(fix.p_WP - p_WO) < 0.01
    assert np.linalg.norm(fix.pixel_L - project(DEXTER_K, X_WL, p_WO)) < 2.0
    with pytest.raises(ValueError, match="right"):
        localize(seen[0], empty[1], *empty, DEXTER_K, X_WL, X_WR)


def test_blob_centroid_takes_the_largest_component():
    mask = np.zeros((50, 60), bool)
    mask[10:20, 10:20] = True  # area 100, centroid (14.5, 14.5)
    mask[40:43, 50:53] = True
    assert np.allclose(blob_centroid(mask), [14.5, 14.5])
    assert blob_centroid(np.zeros((5, 5), bool)) is None
    same = np.full((8, 8, 3), 77, np.uint8)
    assert not foreground_mask(same, same).any()


def _mask(K, X_WC, corners, shape=(480, 640)):
    """The pixels whose centres lie inside the box's projected (convex) silhouette."""
    from dexter_drake.perception.stereo import projected_silhouette

    polygon = projected_silhouette(K, X_WC, corners, (shape[1], shape[0]))
    v, u = np.mgrid[0:shape[0], 0:shape[1]]
    inside = np.ones(shape, bool)
    x, y = polygon[:, 0], polygon[:, 1]
    signed_area = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0])
        inside &= np.sign(signed_area) * cross >= 0
    return inside.astype(np.uint8)


@pytest.mark.parametrize("yaw", [-0.35, 0.0, 0.2])
def test_box_pose_fit_recovers_centre_and_yaw_from_two_silhouettes(yaw):
    from dexter_drake.perception.stereo import box_corners, fit_box_pose, silhouette_hull

    size = (0.12, 0.20, 0.20)
    corners = box_corners(p_WO, yaw, size)
    hulls = [silhouette_hull(_mask(DEXTER_K, X, corners)) for X in (X_WL, X_WR)]
    fit = fit_box_pose(hulls, DEXTER_K, [X_WL, X_WR], size, p_WO + [0.02, -0.015, 0.01], 0.0)
    assert np.linalg.norm(fit.p_WBo - p_WO) < 3e-3
    assert abs(fit.yaw - yaw) < np.radians(1.0)
    assert fit.rms_px < 1.0


def test_box_pose_fit_with_the_box_cut_by_one_image_border():
    from dexter_drake.perception.stereo import box_corners, fit_box_pose, silhouette_hull

    size, yaw = (0.12, 0.20, 0.20), 0.15
    p = p_WO + [0.0, -0.30, 0.0]  # far right: the left camera's image cuts the box
    corners = box_corners(p, yaw, size)
    masks = [_mask(DEXTER_K, X, corners) for X in (X_WL, X_WR)]
    assert masks[0][:, -1].any() and not masks[1][:, -1].any()
    fit = fit_box_pose([silhouette_hull(m) for m in masks], DEXTER_K, [X_WL, X_WR], size,
                       p + [0.02, 0.02, 0.0], 0.0)
    assert np.linalg.norm(fit.p_WBo - p) < 5e-3
    assert abs(fit.yaw - yaw) < np.radians(2.0)
