"""Eyes and hands as sensors of the held box, each with the covariance of its conditioning ellipsoid.

The point estimated is M, the midpoint of the label's right side (fixed in the box; see
`EyeSensor` for why not the label's centre, which φ_vc conditions, 85 mm from it).

**Eyes** (`EyeSensor`, Eq. 3). Both cameras are rendered (the station's area-sampled RgbdSensors)
and the label's square is found in pixels (`perception.label_quad`) inside a region of interest
projected from the robot's own estimate — never from the plant's pose. The corners are
triangulated (DLT) and the covariance is Σ_v = J_v Σ_γ J_vᵀ, J_v = G⁺ with G = ∂(u_L, v_L, u_R,
v_R)/∂p_W the image-angle Jacobian of Eq. 3 (`conditioning.image_angle_jacobian`) —
the G whose sqrt(det(GᵀG)) is the MoL. Σ_γ is **measured** at every visual sample: the camera model
(perception.camera_model: blur, read and shot noise, 8 bits) is the only random part of an image,
so `noise_draws` further seeded draws of it on the same render go through the same detector, and
the scatter of the detected corners (pixels, mapped to angles by ∂atan(x/f)/∂x) is Σ_γ's noise
part. The detector's systematic error, which no draw shows, is measured once on a calibration
target of known pose (dexter.calibration): its mean is subtracted from every detection and
the covariance of what remains (8 × 8, correlated across corners and views) is Σ_γ's bias part.

**Hands** (`HandSensor`, Eq. 1). The joint readings the estimator sees are the plant's arm angles
plus seeded Gaussian encoder noise σ_q (`ENCODER_SIGMA_RAD`, per joint, independent per sample
and joint; the head's two angles are taken as read exactly). When the grasp closes, the estimate
of M at that moment is recorded in each palm's frame (from the readings then); afterwards each
palm carries it by forward kinematics, and the measurement is the mean of the two palms'
predictions, Σ_k = ¼ Σ_arms J_a Σ_q J_aᵀ with J_a the 3 × 7 translational Jacobian of the point
fixed in palm a w.r.t. arm a's joints (the position rows of Eq. 1's J). The recorded offset's own
error is common to every later sample — a bias, which the filter carries as a state
(estimation.fusion). The width along the squeeze axis (hands): the palms' separation along the
left palm's approach axis less the two palms' contact offsets (their own geometry), s = n·(p_r −
p_l) − 2δ, σ² = σ_q² Σ_a |∂s/∂q_a|² (the left palm's turn moves n too).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from dexter_drake.control.fields.localizability import image_angle_jacobian
from dexter_drake.dexter.cameras import CAMERA_NAMES, CENTER_PX, FOCAL_PX, HEIGHT_PX, WIDTH_PX, intrinsics
from dexter_drake.dexter.labelled_box import X_BQ, label_corners_Q
from dexter_drake.dexter.vision import DEXTER_CAMERA, camera_pose, render
from dexter_drake.perception.camera_model import apply_camera_model
from dexter_drake.perception.label_quad import face_edges, label_quad, quad_centre
from dexter_drake.perception.stereo import project, triangulate

ENCODER_SIGMA_RAD = 1e-3  # encoder reading plus cable-drive compliance, per joint (an assumption)
NOISE_DRAWS = 16  # camera-model draws per visual sample that measure Σ_γ
ROI_SCALE = 1.4  # the region searched: the predicted label square scaled about its centre
CROP_MARGIN_PX = 12  # beyond the region, so the blur sees real neighbours (4σ ≈ 4 px)
FACE_REACH = 0.35  # search for the face's edge up to this fraction of the label's width beyond it
WRONG_MATCH_PX = 2.0  # corners this far from where they should be found something else


@dataclass(frozen=True)
class PointFix:
    """A measured point p_W with its covariance R (3 × 3, m²)."""

    p_W: np.ndarray
    R: np.ndarray


@dataclass(frozen=True)
class SizeFix:
    """A measured width (m) with its standard deviation; `sigma_bias_m` of it is systematic
    (shared by every reading, so averaging readings does not reduce it)."""

    value_m: float
    sigma_m: float
    sigma_bias_m: float = 0.0


@dataclass(frozen=True)
class VisualFix:
    point: PointFix  # M
    size: SizeFix | None  # the box's width (left view)
    pixels: dict  # camera → (u_TR, v_TR, u_BR, v_BR), px
    pixel_cov: dict  # camera → 4 × 4 measured covariance of it (px², the noise draws)
    corners: dict  # camera → 4 × 2 label corners (px)
    R_noise: np.ndarray  # the part of point.R from the noise draws (white from fix to fix)
    R_bias: np.ndarray  # the part from the calibrated detector bias (shared by nearby fixes)


def _roi(K, X_WC, p_WF, half_size_m) -> tuple[float, float, float, float] | None:
    """The search box (u0, v0, u1, v1): the predicted label square, scaled by ROI_SCALE."""
    p_CF = np.linalg.inv(X_WC)[:3] @ np.append(p_WF, 1.0)
    if p_CF[2] <= 0.05:
        return None
    centre = project(K, X_WC, p_WF)
    half_px = ROI_SCALE * FOCAL_PX * half_size_m / p_CF[2]
    u0, v0 = centre - half_px
    u1, v1 = centre + half_px
    if u1 < 0 or v1 < 0 or u0 > WIDTH_PX - 1 or v0 > HEIGHT_PX - 1:
        return None
    return float(u0), float(v0), float(u1), float(v1)


def _angle_scale(pixel: np.ndarray) -> np.ndarray:
    """diag(∂γ/∂pixel): γ = atan((u − c)/f) → f / (f² + (u − c)²), per axis."""
    d = np.asarray(pixel, dtype=float) - np.asarray(CENTER_PX)
    return FOCAL_PX / (FOCAL_PX**2 + d**2)


def tracked_point_in_box(label) -> np.ndarray:
    """p_BM: the midpoint of the label's right side (as the robot sees it) in the box frame."""
    h = float(np.max(label_corners_Q(label)[:, 0]))
    return X_BQ @ np.array([h, 0.0, 0.0])


# The corners each view must find: the left view all four (the width needs the square), the
# right view the right side's two (TR, BR); px vectors per view are (u_TR, v_TR, u_BR, v_BR).
_NEED = {"left_camera": (0, 1, 2, 3), "right_camera": (1, 2)}
# Where each view's px vector sits in γ = (γ_T; γ_B), γ_X = (u_L, v_L, u_R, v_R) of corner X.
_GAMMA_INDEX = {"left_camera": [0, 1, 4, 5], "right_camera": [2, 3, 6, 7]}


def stereo_midpoint(px: dict, px_cov: dict, X: dict, K: np.ndarray) -> PointFix:
    """M = (T + B)/2 from the corners' pixels in both views, px[camera] = (u_TR, v_TR, u_BR, v_BR),
    and Σ_v = ¼ [J_T J_B] Σ_γ [J_T J_B]ᵀ with J_X = G(X)⁺ (Eq. 3) and Σ_γ the pixel covariances
    px_cov[camera] (4 × 4) mapped to image angles — and px_cov[(left, right)], the 4 × 4 cross
    covariance of the two views, where there is one (zero if absent: independent noise);
    X[camera] = X_WC (4 × 4)."""
    left, right = CAMERA_NAMES
    T = triangulate(px[left][0:2], px[right][0:2], K, X[left], X[right])
    B = triangulate(px[left][2:4], px[right][2:4], K, X[left], X[right])
    poses = [(X[n][:3, :3], X[n][:3, 3]) for n in CAMERA_NAMES]
    J = np.hstack([np.linalg.pinv(image_angle_jacobian(P, poses)) for P in (T, B)])  # 3 × 8, Eq. 3
    D = {n: np.diag(np.concatenate([_angle_scale(px[n][0:2]), _angle_scale(px[n][2:4])]))
         for n in CAMERA_NAMES}
    Sigma_gamma = np.zeros((8, 8))
    for name in CAMERA_NAMES:
        i = _GAMMA_INDEX[name]
        Sigma_gamma[np.ix_(i, i)] = D[name] @ px_cov[name] @ D[name]
    if (left, right) in px_cov:
        cross = D[left] @ px_cov[(left, right)] @ D[right]
        Sigma_gamma[np.ix_(_GAMMA_INDEX[left], _GAMMA_INDEX[right])] = cross
        Sigma_gamma[np.ix_(_GAMMA_INDEX[right], _GAMMA_INDEX[left])] = cross.T
    return PointFix(0.5 * (T + B), 0.25 * J @ Sigma_gamma @ J.T)


class EyeSensor:
    """The stereo head as a sensor of M (the label's right-side midpoint) and of the box's width.

    Why M and not the label's centre: φ_track centres the label in the LEFT image, and at the
    acute distance (disparity f·b/Z ≈ 400 px at 0.5 m) the label's left half is outside the right
    image; its right side stays in both. M = (T + B)/2 from the triangulated top-right and
    bottom-right corners, Σ_v = ¼ [J_T J_B] Σ_γ [J_T J_B]ᵀ (J_X = G(X)⁺, Eq. 3, per corner; Σ_γ
    the 8 × 8 measured covariance of the four angle pairs, zero across the two cameras, whose noise
    is independent).

    The width (eyes): in the left view the label is a known square (its size is printed on it):
    the homography from its four corners to the label's own metric coordinates maps the box face's
    two edges on the row through the label's centre onto the face; the width is their distance
    along the label's x axis (the squeeze axis). Its σ is the scatter over the same noise draws.
    """

    def __init__(self, station, seed: int, calibration, noise_draws: int = NOISE_DRAWS):
        """`calibration`: the detector's systematic error for this label
        (`dexter.calibration.detector_calibration`), its mean subtracted from every fix and its
        covariance added to Σ_γ; None for the raw detections and the noise alone."""
        self.station = station
        self.calibration = calibration
        self.rng = np.random.default_rng([seed, 12])
        self.noise_draws = noise_draws
        corners_Q = label_corners_Q(station.label)
        self.half_label_m = float(np.max(np.abs(corners_Q[:, :2])))
        self.corners_Q = corners_Q[:, :2].astype(np.float32)
        self.K = intrinsics()

    def camera_poses(self, context) -> dict[str, np.ndarray]:
        return {name: camera_pose(self.station, context, name).GetAsMatrix4() for name in CAMERA_NAMES}

    def measure(self, context, p_WM_prior: np.ndarray, p_WQo_prior: np.ndarray) -> VisualFix | None:
        """One stereo fix of M; the search regions come from the prior estimates of M and of the
        label's centre Qo. None if either view misses what it must find."""
        X = self.camera_poses(context)
        px, px_cov, corners, width = {}, {}, {}, None
        for name in CAMERA_NAMES:
            roi = self.roi(X[name], p_WQo_prior)
            if roi is None:
                return None
            ideal = render(self.station, context, name)
            found = self.detect(ideal, roi, name, with_width=name == "left_camera")
            if found is None:
                return None
            px[name], px_cov[name], corners[name], w = found
            if self.calibration is not None:  # the calibrated mean error, subtracted
                px[name] = px[name] - self.calibration.bias_px[name]
                if w is not None:
                    bias = self.calibration.sigma_width_bias_m
                    value = w.value_m - self.calibration.width_bias_m
                    w = SizeFix(value, float(np.hypot(w.sigma_m, bias)), bias)
            width = width if w is None else w
        noise = stereo_midpoint(px, px_cov, X, self.K)
        if self.calibration is None:
            R_bias = np.zeros((3, 3))
        else:
            R_bias = stereo_midpoint(px, self.calibration.bias_cov_blocks(), X, self.K).R
        return VisualFix(PointFix(noise.p_W, noise.R + R_bias), width, px, px_cov, corners, noise.R, R_bias)

    def roi(self, X_WC: np.ndarray, p_WQo: np.ndarray):
        """The search region around the label's predicted image (label centre p_WQo)."""
        return _roi(self.K, X_WC, p_WQo, self.half_label_m)

    def detect(self, ideal: np.ndarray, roi, camera: str, with_width: bool):
        """(u_TR, v_TR, u_BR, v_BR), its measured 4 × 4 covariance (px²), the corners and — for the
        left view — the width, from 1 + noise_draws camera-model draws on one render's crop."""
        u0 = max(int(np.floor(roi[0])) - CROP_MARGIN_PX, 0)
        v0 = max(int(np.floor(roi[1])) - CROP_MARGIN_PX, 0)
        u1 = min(int(np.ceil(roi[2])) + CROP_MARGIN_PX, WIDTH_PX)
        v1 = min(int(np.ceil(roi[3])) + CROP_MARGIN_PX, HEIGHT_PX)
        crop = ideal[v0:v1, u0:u1]
        offset = np.array([u0, v0], dtype=float)
        local_roi = (roi[0] - u0, roi[1] - v0, roi[2] - u0, roi[3] - v0)
        vectors, widths, first = [], [], None
        for draw in range(1 + self.noise_draws):
            image = apply_camera_model(crop, DEXTER_CAMERA, self.rng)
            quad = label_quad(image, local_roi, _NEED[camera])
            if quad is None:
                if draw == 0:
                    return None
                continue
            vector = np.concatenate((quad[1], quad[2])) + np.tile(offset, 2)
            width = self._width(image, quad) if with_width else None
            if draw == 0:
                first = (vector, quad + offset, width)
            else:
                vectors.append(vector)
                widths.append(np.nan if width is None else width)
        # A draw whose corners are WRONG_MATCH_PX from the draws' median found something else:
        # a wrong match (the filter's gate handles those), not noise to scale Σ_γ by.
        vectors, widths = np.array(vectors).reshape(-1, 4), np.array(widths)
        if len(vectors):
            keep = np.all(np.abs(vectors - np.median(vectors, axis=0)) <= WRONG_MATCH_PX, axis=1)
            vectors, widths = vectors[keep], widths[keep]
        widths = widths[np.isfinite(widths)]
        if len(vectors) < max(4, self.noise_draws // 2):
            return None
        size = None
        if with_width and first[2] is not None and len(widths) >= 4:
            size = SizeFix(first[2], float(np.std(widths, ddof=1)))
        return first[0], np.cov(vectors.T), first[1], size

    def _width(self, image: np.ndarray, quad: np.ndarray) -> float | None:
        """The box face's width along the label's x axis, the label square as the ruler."""
        row = quad_centre(quad)[1]
        edges = face_edges(image, quad, row, FACE_REACH * np.linalg.norm(quad[1] - quad[0]))
        if edges is None:
            return None
        H = cv2.getPerspectiveTransform(quad.astype(np.float32), self.corners_Q)
        on_face = cv2.perspectiveTransform(np.array([[[edges[0], row], [edges[1], row]]], np.float32), H)[0]
        return float(abs(on_face[1, 0] - on_face[0, 0]))


class HandSensor:
    """Both arms' forward kinematics as a sensor of M and of the palms' separation (module doc)."""

    def __init__(self, plant, indices, seed: int, sigma_q: float = ENCODER_SIGMA_RAD,
                 contact_offset_m: float = 0.0):
        """`contact_offset_m`: how far the hand's contact surface stands proud of palm_surface along
        its approach axis (the hand's own geometry, `palm_contact_offset`)."""
        self.plant = plant
        self.contact_offset_m = contact_offset_m
        self.scratch = plant.CreateDefaultContext()
        self.sigma_q = sigma_q
        self.rng = np.random.default_rng([seed, 13])
        self.palms = [plant.GetFrameByName("palm_surface", indices.hand(s)) for s in ("left", "right")]
        self.arm_v = []
        self.arm_q = []
        for side in ("left", "right"):
            joints = [plant.GetJointByName(f"j{i}", indices.arm(side)) for i in range(1, 8)]
            self.arm_q.append(np.array([j.position_start() for j in joints]))
            self.arm_v.append(np.array([j.velocity_start() for j in joints]))
        self.p_PF: list[np.ndarray] | None = None

    def read(self, q_plant: np.ndarray) -> np.ndarray:
        """The joint readings the estimator sees: the plant's q plus encoder noise on both arms."""
        q = np.array(q_plant, dtype=float)
        for idx in self.arm_q:
            q[idx] += self.sigma_q * self.rng.standard_normal(idx.size)
        return q

    def _set(self, q_read):
        self.plant.SetPositions(self.scratch, q_read)

    def _palm_pose(self, k):
        return self.plant.CalcRelativeTransform(self.scratch, self.plant.world_frame(), self.palms[k])

    def _arm_covariance(self, k, p_PF) -> np.ndarray:
        """J_a Σ_q J_aᵀ of point p_PF fixed in palm k (3 × 3)."""
        J = self.plant.CalcJacobianTranslationalVelocity(
            self.scratch, JacobianWrtVariable.kV, self.palms[k], p_PF, self.plant.world_frame(),
            self.plant.world_frame())[:, self.arm_v[k]]
        return self.sigma_q**2 * (J @ J.T)

    def record_grasp(self, q_read: np.ndarray, p_WF_estimate: np.ndarray) -> np.ndarray:
        """Fix the grasp-time estimate of M in both palms; returns Σ of the encoder part of that
        record (the mean over both palms, 3 × 3), which becomes part of the kinematic bias."""
        self._set(q_read)
        self.p_PF = [self._palm_pose(k).inverse() @ np.asarray(p_WF_estimate, dtype=float) for k in (0, 1)]
        return 0.25 * sum(self._arm_covariance(k, self.p_PF[k]) for k in (0, 1))

    def measure(self, q_read: np.ndarray) -> PointFix:
        """M from both palms' forward kinematics (their mean), Σ_k = ¼ Σ_a J_a Σ_q J_aᵀ."""
        if self.p_PF is None:
            raise RuntimeError("record_grasp first: the hands know the box only once they hold it")
        self._set(q_read)
        p = 0.5 * sum(self._palm_pose(k) @ self.p_PF[k] for k in (0, 1))
        return PointFix(p, 0.25 * sum(self._arm_covariance(k, self.p_PF[k]) for k in (0, 1)))

    def width(self, q_read: np.ndarray) -> SizeFix:
        """The palms' separation along the left palm's approach axis (the squeeze axis)."""
        self._set(q_read)
        X_left, X_right = self._palm_pose(0), self._palm_pose(1)
        n = X_left.rotation().matrix()[:, 2]
        d = X_right.translation() - X_left.translation()
        # s = n·d: ds = (ω_l × n)·d + n·(v_r − v_l) = (n × d)·ω_l − n·v_l + n·v_r
        J_left, J_right = (self.plant.CalcJacobianSpatialVelocity(
            self.scratch, JacobianWrtVariable.kV, self.palms[k], np.zeros(3), self.plant.world_frame(),
            self.plant.world_frame())[:, self.arm_v[k]] for k in (0, 1))
        g_left = np.cross(n, d) @ J_left[:3] - n @ J_left[3:]
        g_right = n @ J_right[3:]
        value = float(n @ d) - 2.0 * self.contact_offset_m
        return SizeFix(value, float(self.sigma_q * np.sqrt(g_left @ g_left + g_right @ g_right)))


def palm_contact_offset(plant, scene_graph, hand_instance) -> float:
    """How far the palm's contact patches stand proud of the palm_surface frame along its z (m):
    the highest top of the palm body's box-shaped collision geometries (the pad's face and the
    rubber-topped knuckles 5.4 mm proud of it, models/sdf/barrett_hand.sdf) — what a flat face
    squeezed by the palm touches."""
    inspector = scene_graph.model_inspector()
    surface = plant.GetFrameByName("palm_surface", hand_instance)
    body = surface.body()
    X_BS = surface.GetFixedPoseInBodyFrame()
    tops = []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        if type(shape).__name__ != "Box":
            continue
        X_SG = X_BS.inverse() @ inspector.GetPoseInFrame(geometry)
        if abs(X_SG.rotation().matrix()[2, 2]) < 0.999:
            continue
        tops.append(X_SG.translation()[2] + 0.5 * shape.height())
    return max(tops) if tops else 0.0
