"""Stereo localization of the one-handed grasp's small object (Sec. VI-A), from rendered images.

The box's localization (`vision.localize_box`) generalised to an object of known size whose yaw
is unknown: the same scene rendered without the object is the background (the images a robot
takes of the empty table), background subtraction gives each view's silhouette (its convex hull
filled, `stereo.blob_centroid`), and the blob centroids are triangulated (`stereo.triangulate`).
The difference is taken on every colour channel (`colour_foreground_mask`): the cube's lit orange
face and the brown table differ by less than the luma threshold but by 40+ DN in red and blue.
The object at the front of the table lies at the edge of the default view, so the head looks
around first (`HEAD_SCAN`, nearest the default posture first): the first posture in which the
object's silhouette is in both views and clear of their borders is the one localized from (the
cameras' poses from the head's own joint angles).
The triangulated centroid lies on the object's visible surface, not at its centre; for a yaw ψ the
centre c(ψ) is the fixed point of c = s − δ(c, ψ), where δ is where the triangulated silhouette
centroids of the known box at (c, ψ) land relative to c (`vision.silhouette_offset`'s correction,
with the box's size and yaw). The yaw is the ψ (on a `YAW_STEP_DEG` grid over a quarter turn: the
cube's faces repeat every 90°) whose projected box, at c(ψ), overlaps both silhouettes best
(intersection over union).

That grid estimate starts `stereo.fit_box_pose` (Levenberg–Marquardt of the known
box's centre and yaw to both silhouettes' hulls, `stereo.silhouette_hull`), whose result is the
estimate; the grid is its initializer. Nothing here reads the plant's pose of
the object except `ObjectFix`'s scoring fields (``*_true``, ``*_error*``).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from dexter_drake.dexter.cameras import CAMERA_NAMES, HEIGHT_PX, WIDTH_PX, intrinsics
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import camera_pose, capture_stereo
from dexter_drake.perception.stereo import (
    blob_centroid,
    fit_box_pose,
    project,
    silhouette_hull,
    triangulate,
)

SMALL_OBJECT_SIZE = (0.07, 0.07, 0.07)  # m, models/small_object.sdf
YAW_STEP_DEG = 1.0
SILHOUETTE_ITERATIONS = 5
COLOUR_THRESHOLD_DN = 25.0
MIN_SILHOUETTE_PX = 200
BORDER_PX = 2
# Head postures (pan, tilt) rad, searched in this order: the default (HEAD_ON_TABLE) first.
HEAD_SCAN = tuple((pan, tilt) for pan in (0.0, 0.15, -0.15, 0.3, -0.3, 0.45, -0.45)
                  for tilt in (0.82, 1.0, 0.65))


def colour_foreground_mask(image: np.ndarray, background: np.ndarray,
                           threshold: float = COLOUR_THRESHOLD_DN, open_px: int = 3) -> np.ndarray:
    """Pixels differing from the background by more than `threshold` DN in any colour channel,
    opened by `open_px` (bool H×W)."""
    difference = np.abs(image[..., :3].astype(float) - background[..., :3].astype(float)).max(axis=-1)
    mask = (difference > threshold).astype(np.uint8)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (open_px, open_px))
    return cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel).astype(bool)


def _clear_of_border(mask: np.ndarray) -> bool:
    if mask.sum() < MIN_SILHOUETTE_PX:
        return False
    rows, cols = np.nonzero(mask)
    h, w = mask.shape
    return (rows.min() >= BORDER_PX and cols.min() >= BORDER_PX and rows.max() < h - BORDER_PX
            and cols.max() < w - BORDER_PX)


def object_corners_W(p_WO: np.ndarray, size, yaw: float) -> np.ndarray:
    """The 8 corners of an upright box of `size` centred at p_WO, yawed `yaw` rad about +z_W."""
    R = RotationMatrix.MakeZRotation(yaw).matrix()
    half = 0.5 * np.asarray(size, dtype=float)
    return np.array([p_WO + R @ (half * s) for s in itertools.product((-1, 1), repeat=3)])


def _hull_px(K: np.ndarray, X_WC: np.ndarray, corners_W: np.ndarray) -> np.ndarray:
    pixels = np.array([project(K, X_WC, p) for p in corners_W], dtype=np.float32)
    return cv2.convexHull(pixels).reshape(-1, 2)


def _area_centroid(hull: np.ndarray) -> np.ndarray:
    x, y = hull[:, 0].astype(float), hull[:, 1].astype(float)
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3.0 * cross.sum())


def _filled_hull(mask: np.ndarray) -> np.ndarray:
    """The largest component of `mask`, its convex hull filled (bool)."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    filled = np.zeros(mask.shape, np.uint8)
    cv2.fillConvexPoly(filled, cv2.convexHull(cv2.findNonZero((labels == largest).astype(np.uint8))), 1)
    return filled.astype(bool)


@dataclass(frozen=True)
class PoseFit:
    p_WO: np.ndarray
    yaw: float
    iou: float  # the grid's: the mean over the views of the projected box's overlap with the silhouette


def fit_pose(silhouettes: list[np.ndarray], pixels: list[np.ndarray], K: np.ndarray,
             X_WCs: list[np.ndarray], size) -> PoseFit:
    """Centre and yaw of the known box `size` from its filled silhouettes and their centroids in
    the two views (module docstring)."""
    surface = triangulate(pixels[0], pixels[1], K, X_WCs[0], X_WCs[1])
    best = None
    for yaw in np.deg2rad(np.arange(-45.0, 45.0, YAW_STEP_DEG)):
        centre = surface.copy()
        for _ in range(SILHOUETTE_ITERATIONS):
            corners = object_corners_W(centre, size, yaw)
            landed = triangulate(*(_area_centroid(_hull_px(K, X, corners)) for X in X_WCs), K, *X_WCs)
            centre = surface - (landed - centre)
        corners = object_corners_W(centre, size, yaw)
        ious = []
        for silhouette, X_WC in zip(silhouettes, X_WCs, strict=True):
            projected = np.zeros(silhouette.shape, np.uint8)
            cv2.fillConvexPoly(projected, np.round(_hull_px(K, X_WC, corners)).astype(np.int32), 1)
            projected = projected.astype(bool)
            ious.append((projected & silhouette).sum() / max((projected | silhouette).sum(), 1))
        fit = PoseFit(centre, float(yaw), float(np.mean(ious)))
        if best is None or fit.iou > best.iou:
            best = fit
    return best


@dataclass(frozen=True)
class ObjectFix:
    """The small object's estimated pose and, for scoring only, its true one."""

    p_WO_estimate: np.ndarray
    yaw_estimate: float  # rad, in [−45°, 45°): the cube's faces repeat every quarter turn
    iou: float
    p_WO_true: np.ndarray
    yaw_true: float
    error_m: float  # |p_estimate − p_true|
    yaw_error_rad: float  # modulo a quarter turn
    head_q: tuple[float, float]  # the head posture it was seen from

    @property
    def X_WO_estimate(self) -> RigidTransform:
        return RigidTransform(RotationMatrix.MakeZRotation(self.yaw_estimate), self.p_WO_estimate)


def localize_small_object(scenario: Scenario, size=SMALL_OBJECT_SIZE) -> ObjectFix:
    """The small object's pose on the table from rendered stereo images (module docstring)."""
    scenario = dataclasses.replace(scenario, cameras=True)
    if not scenario.small_object:
        raise ValueError("localize_small_object: the scenario has no small object")
    rng = np.random.default_rng(scenario.seed)
    station = build_station(scenario)
    background_station = build_station(dataclasses.replace(scenario, small_object=False))
    context, background_context = station.create_context(), background_station.create_context()
    K = intrinsics()
    for head_q in HEAD_SCAN:
        for s, c in ((station, context), (background_station, background_context)):
            s.plant.SetPositions(s.plant.GetMyMutableContextFromRoot(c), s.indices.head, head_q)
        views = capture_stereo(station, context, rng=rng)
        backgrounds = capture_stereo(background_station, background_context, rng=rng)
        masks = [colour_foreground_mask(v, b) for v, b in zip(views, backgrounds, strict=True)]
        if all(_clear_of_border(m) for m in masks):
            break
    else:
        raise ValueError("localization: the small object was not seen whole in both views from any "
                         "head posture of the scan")
    X_WCs = [camera_pose(station, context, n).GetAsMatrix4() for n in CAMERA_NAMES]
    pixels = [blob_centroid(m, convex=True) for m in masks]
    start = fit_pose([_filled_hull(m) for m in masks], pixels, K, X_WCs, size)
    refined = fit_box_pose([silhouette_hull(m) for m in masks], K, X_WCs, size, start.p_WO, start.yaw,
                           (WIDTH_PX, HEIGHT_PX))
    quarter = 0.5 * math.pi
    fit = PoseFit(refined.p_WBo, (refined.yaw + quarter / 2) % quarter - quarter / 2, start.iou)
    plant = station.plant
    X_WO_true = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), station.small_object)
    R = X_WO_true.rotation().matrix()
    yaw_true = math.atan2(R[1, 0], R[0, 0])
    yaw_error = abs((fit.yaw - yaw_true + quarter / 2) % quarter - quarter / 2)
    p_true = X_WO_true.translation().copy()
    return ObjectFix(fit.p_WO, fit.yaw, fit.iou, p_true, yaw_true,
                     float(np.linalg.norm(fit.p_WO - p_true)), float(yaw_error), tuple(head_q))
