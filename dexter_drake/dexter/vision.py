"""What Dexter's cameras see in the station: stereo images, the barcode's scanline, the box's position.

The glue between the station's rendered ports (dexter_drake/cameras.py) and the image-side
perception (dexter_drake/perception/): Sec. VI-A (localizing the box by background subtraction and
stereo triangulation) and Sec. VI-C (the scanline across the barcode that the classifier reads).

- `capture_stereo` renders both cameras (supersampled and area-averaged, cameras.py, so each
  pixel integrates over its area) and applies the NTSC camera model (blur, noise, 8 bits).
- The robot reads with `perception.reader.read_barcode`, which sees only pixels;
  `predicted_region` gives it a prior region from a box pose the robot *believes*, and
  `barcode_corners_px` the bars' quadrilateral a reading is scored against (from the true pose) or
  searched near (from a belief). `barcode_scanline` and `classify_label` below use the plant's
  true pose: they are for scoring and for tests of the classifier alone.
- `barcode_scanline` projects the label's corners — known from the box's pose and the label's
  geometry (labelled_box.py) — into a camera; `classify_label` reads the label through
  `classify_barcode`, "unreadable" / "out_of_view" when it is not wholly in the image. Occlusion
  (a hand in front of the label) is not modelled here: the classifier then sees it in the profile.
- `localize_box` is Sec. VI-A on rendered images: the box's centre and yaw (below).

**From the blob centroid to the box centre.** The centroid of each view's foreground blob is the
centroid of the box's *silhouette*, and the two silhouettes' centroids are images of no single
point: triangulated, they land near the visible surface (the front and top faces), not at the
centre. The box is the known inspected box (models/sdf/box.sdf), resting upright with its
robot-facing side toward the robot (yaw 0). For a hypothesised centre c we project its 8 corners
into both cameras, take the area centroids of the two convex silhouettes and triangulate them:
s(c). The offset δ(c) = s(c) − c varies slowly with c, so c ← p̂ − δ(c) from c = p̂ converges in a
few iterations (p̂: the triangulated blob centroids). That estimate assumes yaw 0 and leaves an
error that grows with the yaw; it only starts the fit: `perception.stereo.fit_box_pose` then
moves the box's centre and yaw until the outline of its projected silhouette passes through the
vertices of each observed silhouette's convex hull, in both views at once.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Context

from dexter_drake.dexter.cameras import CAMERA_NAMES, HEIGHT_PX, WIDTH_PX, area_average, intrinsics
from dexter_drake.dexter.labelled_box import X_BQ, barcode_corners_Q, label_corners_W
from dexter_drake.dexter.scenario import BOX_SIZE, TABLE_TOP_Z, Scenario
from dexter_drake.dexter.station import Station, build_station
from dexter_drake.perception.barcodes import Pattern, candidates
from dexter_drake.perception.camera_model import CameraModel, apply_camera_model
from dexter_drake.perception.classifier import (
    UNREADABLE,
    Classification,
    classify_barcode,
    scanline_from_corners,
)
from dexter_drake.perception.stereo import (
    blob_centroid,
    box_corners,
    fit_box_pose,
    foreground_mask,
    project,
    silhouette_hull,
    triangulate,
)

# Drake's VTK render point-samples: the camera model adds the pixel aperture too.
DEXTER_CAMERA = CameraModel()  # renders are area-sampled (cameras.SUPERSAMPLE)
SILHOUETTE_ITERATIONS = 5


def camera_pose(station: Station, context: Context, camera: str) -> RigidTransform:
    """X_WC of the head's camera frame `camera` ("left_camera" or "right_camera")."""
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    frame = plant.GetFrameByName(camera, station.indices.head)
    return plant.CalcRelativeTransform(plant_context, plant.world_frame(), frame)


def render(station: Station, context: Context, camera: str) -> np.ndarray:
    """The ideal (rendered) RGB image of `camera`, H × W × 3 uint8."""
    if camera not in station.cameras:
        raise ValueError(f"station has no camera {camera!r} (scenario.cameras is {station.scenario.cameras})")
    # `context` may be the root of a larger diagram that contains the station.
    image = station.diagram.GetOutputPort(f"{camera}_rgb").Eval(station.diagram.GetMyContextFromRoot(context))
    return area_average(np.array(image.data[..., :3]))


def capture_stereo(
    station: Station,
    context: Context,
    camera_model: CameraModel = DEXTER_CAMERA,
    rng: np.random.Generator | int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(rgb_L, rgb_R): both cameras rendered and passed through `camera_model` (uint8, H × W × 3).

    `rng` seeds the sensor noise; None uses the scenario's seed (same scenario, same images).
    """
    rng = np.random.default_rng(station.scenario.seed if rng is None else rng)
    return tuple(
        apply_camera_model(render(station, context, name), camera_model, rng) for name in CAMERA_NAMES
    )


@dataclass(frozen=True)
class LabelView:
    """Where the barcode label lands in one camera's image (u right, v down, px)."""

    corners_px: np.ndarray  # 4 × 2: top-left, top-right, bottom-right, bottom-left (seen from the robot)
    start_px: np.ndarray  # the square's left edge at mid-height
    end_px: np.ndarray  # its right edge at mid-height
    in_view: bool  # all four corners in front of the camera and inside the image
    depth_m: float  # distance along the optical axis to the label's centre


def barcode_scanline(station: Station, context: Context, camera: str = "left_camera") -> LabelView:
    """Project the box's label into `camera`: the scanline for `classify_barcode` and whether the
    label is wholly in view."""
    if station.box is None or station.label is None:
        raise ValueError("the station has no box")
    plant = station.plant
    X_WB = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), station.box)
    X_WC = camera_pose(station, context, camera)
    p_WCorners = label_corners_W(X_WB, station.label)
    X_CW = X_WC.inverse()
    p_CCorners = np.array([X_CW.multiply(p) for p in p_WCorners])
    in_front = bool(np.all(p_CCorners[:, 2] > 1e-3))
    if in_front:
        corners = np.array([project(intrinsics(), X_WC.GetAsMatrix4(), p) for p in p_WCorners])
    else:
        corners = np.full((4, 2), -1.0)  # behind the camera: nowhere in the image
    inside = bool(np.all((corners >= 0) & (corners <= [WIDTH_PX - 1, HEIGHT_PX - 1])))
    start, end = scanline_from_corners(corners)
    return LabelView(corners, start, end, in_front and inside, float(np.mean(p_CCorners[:, 2])))


def project_points(X_WC: RigidTransform, p_WPoints: np.ndarray) -> np.ndarray | None:
    """Image points (N × 2, px) of world points seen by a camera at X_WC; None when any of them is
    not in front of it."""
    p_CPoints = (X_WC.inverse().GetAsMatrix4() @ np.vstack([np.asarray(p_WPoints, float).T,
                                                             np.ones(len(p_WPoints))]))[:3].T
    if np.any(p_CPoints[:, 2] <= 1e-3):
        return None
    return np.array([project(intrinsics(), X_WC.GetAsMatrix4(), p) for p in p_WPoints])


def barcode_corners_px(X_WC: RigidTransform, X_WB: RigidTransform, pattern: Pattern) -> np.ndarray | None:
    """The bars' quadrilateral (TL, TR, BR, BL, px) of `pattern` on a box at X_WB, seen from X_WC.

    With the plant's X_WB it is the truth a reading is scored against; with the robot's believed
    X_WB it is the prior region the reader searches first."""
    X_WQ = X_WB @ X_BQ
    return project_points(X_WC, np.array([X_WQ.multiply(p) for p in barcode_corners_Q(pattern)]))


def predicted_region(X_WC: RigidTransform, X_WB: RigidTransform, pattern: Pattern
                     ) -> tuple[float, float, float, float] | None:
    """(u_min, v_min, u_max, v_max) of the label square of a box believed at X_WB, or None when
    it is not in front of the camera or wholly outside the image."""
    corners = project_points(X_WC, label_corners_W(X_WB, pattern))
    if corners is None:
        return None
    (u0, v0), (u1, v1) = corners.min(axis=0), corners.max(axis=0)
    if u1 < 0 or v1 < 0 or u0 > WIDTH_PX - 1 or v0 > HEIGHT_PX - 1:
        return None
    return float(u0), float(v0), float(u1), float(v1)


def classify_label(
    station: Station, context: Context, image: np.ndarray, camera: str = "left_camera",
    frequency_class: str | None = None, pool: tuple[Pattern, ...] | None = None,
) -> Classification:
    """Classify the label in `image` (from `camera`) among the candidates of its (known) class.

    The class is the label's own unless given; `pool` overrides the candidates; a custom label
    without a pool is read against itself alone.
    Not wholly in view: "unreadable" with reason "out_of_view", never a guess.
    """
    view = barcode_scanline(station, context, camera)
    label: Pattern = station.label
    cls = frequency_class or label.frequency_class
    if pool is None:
        pool = candidates(cls) if cls in ("low", "medium", "high") else (label,)
    if not view.in_view:
        return Classification(UNREADABLE, False, "out_of_view", float("nan"))
    rectified, start_px, end_px = rectify_label(image, view.corners_px)
    return classify_barcode(rectified, pool, start_px, end_px)


RECTIFY_MARGIN_PX = 6


def rectify_label(image: np.ndarray, corners_px: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The label square warped fronto-parallel (a homography from its four projected corners), at
    the image's own mean resolution across it, and the mid-height scanline's endpoints in it.

    A label seen obliquely is foreshortened unevenly: equal steps along an image scanline are
    unequal steps along the label, and over a 111-module pattern the drift reaches a module —
    enough to misalign every interval after it. Sampling in label coordinates removes it; the
    warp's bilinear resampling at the same mean scale adds only sub-pixel smoothing.
    """
    c = np.asarray(corners_px, dtype=np.float32)  # TL, TR, BR, BL
    width = int(round(0.5 * (np.linalg.norm(c[1] - c[0]) + np.linalg.norm(c[2] - c[3]))))
    height = int(round(0.5 * (np.linalg.norm(c[3] - c[0]) + np.linalg.norm(c[2] - c[1]))))
    m = RECTIFY_MARGIN_PX  # keep some of the box face around the square, as in the image
    lo, right, bottom = m - 0.5, m + width - 0.5, m + height - 0.5
    target = np.array([[lo, lo], [right, lo], [right, bottom], [lo, bottom]], dtype=np.float32)
    H = cv2.getPerspectiveTransform(c, target)
    rectified = cv2.warpPerspective(image, H, (width + 2 * m, height + 2 * m), flags=cv2.INTER_LINEAR,
                                    borderMode=cv2.BORDER_REPLICATE)
    mid = m + 0.5 * (height - 1)
    return rectified, np.array([lo, mid]), np.array([right, mid])


def _silhouette_centroid(K: np.ndarray, X_WC: np.ndarray, p_WCorners: np.ndarray) -> np.ndarray:
    """Area centroid (u, v) of the convex image of a box's corners."""
    pixels = np.array([project(K, X_WC, p) for p in p_WCorners], dtype=np.float32)
    hull = cv2.convexHull(pixels).reshape(-1, 2).astype(float)
    x, y = hull[:, 0], hull[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


def box_corners_W(p_WBo: np.ndarray, size=BOX_SIZE, yaw: float = 0.0) -> np.ndarray:
    """The 8 corners of an upright box of `size` centred at p_WBo, turned by `yaw` about z."""
    return box_corners(p_WBo, yaw, size)


def silhouette_offset(p_WBo: np.ndarray, K: np.ndarray, X_WL: np.ndarray, X_WR: np.ndarray) -> np.ndarray:
    """δ = s(c) − c: where the triangulated silhouette centroids of a box centred at c land."""
    corners = box_corners_W(p_WBo)
    s = triangulate(_silhouette_centroid(K, X_WL, corners), _silhouette_centroid(K, X_WR, corners),
                    K, X_WL, X_WR)
    return s - p_WBo


@dataclass(frozen=True)
class BoxFix:
    """The box's estimated pose and what it came from (Sec. VI-A). Only `p_WBo_estimate` and
    `yaw_estimate` are the robot's; the true pose is here to score them."""

    p_WBo_estimate: np.ndarray  # the silhouette fit's centre
    yaw_estimate: float  # rad about the vertical, the silhouette fit's
    p_WBo_surface: np.ndarray  # the triangulated blob centroids (before any correction)
    p_WBo_true: np.ndarray
    yaw_true: float
    error_m: float  # |estimate − true|
    yaw_error_rad: float  # |yaw estimate − true yaw| (mod π)
    images: dict  # "left", "right", "background_left", "background_right": uint8 H × W × 3
    pixel_L: np.ndarray | None
    pixel_R: np.ndarray | None
    views: tuple[str, ...] = ("left", "right")  # the views whose silhouettes the fit used
    rms_px: float = float("nan")  # the fit's RMS residual

    @property
    def X_WB_estimate(self) -> RigidTransform:
        """The estimated pose: upright, turned by the estimated yaw."""
        return RigidTransform(RotationMatrix.MakeZRotation(self.yaw_estimate), self.p_WBo_estimate)


YAW_STARTS = (0.0, -0.3, 0.3)  # rad: the fit starts from each and keeps the best


def _yaw(X: RigidTransform) -> float:
    R = X.rotation().matrix()
    return math.atan2(R[1, 0], R[0, 0])


def localize_box(scenario: Scenario | None = None, camera_model: CameraModel = DEXTER_CAMERA) -> BoxFix:
    """Localize the box on the table from rendered stereo images (Sec. VI-A): position and yaw.

    Background: the same scene (same posture, same lights) built without the box — the images a
    robot takes of the empty table before the box is put there — with its own noise draw. Then
    background subtraction in each view and the largest blob; the blob centroids, triangulated and
    corrected for where an unyawed box's silhouette centroids land (module docstring), start
    `stereo.fit_box_pose`, which fits the known box's centre and yaw to both silhouettes. A view
    that sees nothing of the box is left out (the other one's blob, on the plane of a box resting
    on the table, starts the fit); none at all is a ValueError.
    """
    scenario = dataclasses.replace(scenario or Scenario(), cameras=True)
    empty = dataclasses.replace(scenario, box=False)
    rng = np.random.default_rng(scenario.seed)
    station, background_station = build_station(scenario), build_station(empty)
    context, background_context = station.create_context(), background_station.create_context()
    left, right = capture_stereo(station, context, camera_model, rng=rng)
    background_left, background_right = capture_stereo(background_station, background_context,
                                                       camera_model, rng=rng)
    K = intrinsics()
    X_WL, X_WR = (camera_pose(station, context, n).GetAsMatrix4() for n in CAMERA_NAMES)
    masks = [foreground_mask(image, background) for image, background in
             ((left, background_left), (right, background_right))]
    hulls = [silhouette_hull(mask) for mask in masks]
    pixels = [blob_centroid(mask, convex=True) for mask in masks]
    views = tuple(name for name, hull in zip(("left", "right"), hulls, strict=True) if hull is not None)
    if not views:
        raise ValueError("localization: nothing in view against the background in either camera")
    if len(views) == 2:
        surface = triangulate(pixels[0], pixels[1], K, X_WL, X_WR)
        start = surface.copy()
        for _ in range(SILHOUETTE_ITERATIONS):
            start = surface - silhouette_offset(start, K, X_WL, X_WR)
    else:
        k = 0 if views == ("left",) else 1
        surface = _on_resting_plane(pixels[k], K, (X_WL, X_WR)[k])
        start = surface
    used = [k for k, hull in enumerate(hulls) if hull is not None]
    fits = [fit_box_pose([hulls[k] for k in used], K, [(X_WL, X_WR)[k] for k in used], BOX_SIZE,
                         start, yaw0, (WIDTH_PX, HEIGHT_PX)) for yaw0 in YAW_STARTS]
    fit = min(fits, key=lambda f: f.rms_px)
    plant = station.plant
    X_WB_true = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), station.box)
    p_true, yaw_true = X_WB_true.translation().copy(), _yaw(X_WB_true)
    yaw_error = abs((fit.yaw - yaw_true + math.pi / 2) % math.pi - math.pi / 2)
    images = {"left": left, "right": right, "background_left": background_left,
              "background_right": background_right}
    return BoxFix(fit.p_WBo, fit.yaw, surface, p_true, yaw_true, float(np.linalg.norm(fit.p_WBo - p_true)),
                  float(yaw_error), images, pixels[0], pixels[1], views, fit.rms_px)


def _on_resting_plane(pixel: np.ndarray, K: np.ndarray, X_WC: np.ndarray) -> np.ndarray:
    """Where the ray through `pixel` meets the plane of the centre of a box resting on the table."""
    z = TABLE_TOP_Z + BOX_SIZE[2] / 2
    X_WC = np.asarray(X_WC, dtype=float)
    ray_W = X_WC[:3, :3] @ np.linalg.solve(K, np.array([pixel[0], pixel[1], 1.0]))
    p_WC = X_WC[:3, 3]
    return p_WC + (z - p_WC[2]) / ray_W[2] * ray_W
