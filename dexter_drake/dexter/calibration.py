"""The label detector's systematic error, measured once on a calibration target of known pose.

The camera model's noise is the random part of an image, and `EyeSensor` measures its effect on
every fix by repeated draws. What those draws cannot see is the detector's (and the renderer's)
systematic error: threshold placement on a blurred, area-sampled edge, the corner model, the
renderer's own pixel convention. A real robot measures that by calibration — showing the cameras
a target whose pose is known. Here the target is the same labelled box, placed in a station of its
own (never a trial's) at `CALIBRATION_POSES` seeded poses in front of the left camera, spanning
the views the inspection meets: depth uniform in 0.5–0.95 m, the label's centre up to 0.15 of the
depth off the optical axis (φ_track centres it, the table's read does not), its normal tilted up
to ±0.6 rad about the camera's x and y axes (the head looks down on the upright label) and rolled
up to ±0.2 rad. At each pose
both views are rendered and detected as `EyeSensor` does, giving the error e (8 px: u, v of the
top-right and bottom-right corners in the left and right views) against the corners' exact
projections, and the width's error against the box's size. A pose where a corner is off by more
than `OUTLIER_PX` is a wrong match (the label cut by the right image's border at the near
poses), counted and left out: the filter's gate rejects those.

The error is mostly a constant shift, the same in every corner of both views (about −0.15 px,
near half a subpixel of the 3× supersampled render), with a small scatter about it. Such a shift is
common to the corners averaged into M and to both views, so treating it as independent noise would
leave the eyes overconfident; the calibration therefore estimates it and subtracts it:

- ``bias_px``: the mean error ē (8 px), subtracted from every detection (`EyeSensor`);
- ``bias_cov_px``: the covariance of what stays systematic after that — the 8 × 8 sample
  covariance S of e over the n poses, less the mean noise covariance N̄ the draws measured there
  (negative eigenvalues clipped), plus S/n, the uncertainty of ē itself (shared by every fix),
  scaled to the one-sided 95 % upper confidence bound of a variance estimated from n samples:
  Σ_b = k [(S − N̄)₊ + S/n], k = (n − 1)/χ²_{0.05}(n − 1) (1.39 for n = 61). Full, not diagonal:
  the corners' residual errors are correlated (e.g. u of the right side's two corners, −0.6 to
  −0.8: the side's angle is less certain than its offset). k covers that the calibration poses
  are not the inspection's views and that a sample covariance is as often too small as too large.
- ``width_bias_m`` and ``sigma_width_bias_m``: the same for the width (its mean error subtracted,
  σ² = k (var − mean noise var + var/n)).

Deterministic for a label and the code; computed once per code version and label (~1 s a pose of
renders) and kept on disk like ρ* (`cache.disk_cached_json`), so `inspect` and each
batch worker read it instead. A record is used only if it holds every field, each in range
(`check_calibration`); a calibration that fails (too few poses) is not kept on disk, only
remembered by the process that measured it.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from dexter_drake.cache import disk_cached_json
from dexter_drake.dexter.cameras import CAMERA_NAMES, intrinsics
from dexter_drake.dexter.labelled_box import X_BQ, label_corners_Q
from dexter_drake.dexter.scenario import BOX_SIZE, Scenario
from dexter_drake.dexter.sensors import WRONG_MATCH_PX, EyeSensor
from dexter_drake.dexter.station import build_station
from dexter_drake.dexter.vision import camera_pose, render
from dexter_drake.errors import DexterDrakeError
from dexter_drake.estimation.kalman import chi2_quantile
from dexter_drake.perception.stereo import project

CALIBRATION_POSES = 80
CALIBRATION_SEED = 20061  # the calibration's own seed, apart from every trial's
OUTLIER_PX = WRONG_MATCH_PX  # a corner this far from its projection is a wrong match, not an error to model
MIN_POSES = 10  # fewer usable poses than this is no calibration of an 8 × 8 covariance
# The views the inspection meets (seed 0, its 21 fixes): the label 1–74 px off the left image's
# centre once tracked (122 px at the table's read), keystoned by the head looking down on the
# upright face (top/bottom side 1.06–1.15: ~0.3–0.5 rad of tilt), rolled up to 8°.
OFF_AXIS = 0.15  # of the depth: ±125 px
TILT_RAD = 0.6
ROLL_RAD = 0.2
CONFIDENCE = 0.95  # the covariance is the one-sided upper confidence bound of its sample estimate


@dataclasses.dataclass(frozen=True)
class DetectorCalibration:
    """The detector's systematic error (module doc). Pixel vectors per camera are (u_TR, v_TR,
    u_BR, v_BR); `bias_cov_px` is 8 × 8 over (left camera's 4, right camera's 4)."""

    bias_px: dict  # camera → mean error (4,), px, subtracted from every detection
    bias_cov_px: np.ndarray  # 8 × 8 px², what remains systematic (Σ_b of the module doc)
    width_bias_m: float  # mean width error, subtracted
    sigma_width_bias_m: float
    rms_error_px: float  # before the correction
    residual_rms_px: float  # after it (noise included)
    noise_sigma_px: float  # the draws' own RMS σ, for comparison
    poses_used: int
    outliers: int  # poses where a view matched the wrong thing (left out)

    def bias_cov_blocks(self) -> dict:
        """camera → its 4 × 4 block of `bias_cov_px`, and ("left_camera", "right_camera") → the
        4 × 4 cross block."""
        C = self.bias_cov_px
        left, right = CAMERA_NAMES
        return {left: C[:4, :4], right: C[4:, 4:], (left, right): C[:4, 4:]}

    def summary(self) -> dict:
        """JSON fields for a report."""
        return {"bias_px": {n: np.asarray(v).tolist() for n, v in self.bias_px.items()},
                "bias_sigma_px": np.sqrt(np.diag(self.bias_cov_px)).tolist(),
                "width_bias_m": self.width_bias_m, "sigma_width_bias_m": self.sigma_width_bias_m,
                "rms_error_px": self.rms_error_px, "residual_rms_px": self.residual_rms_px,
                "noise_sigma_px": self.noise_sigma_px, "poses_used": self.poses_used,
                "outliers": self.outliers, "poses": CALIBRATION_POSES}


def calibration_pose(X_WL: RigidTransform, rng: np.random.Generator) -> RigidTransform:
    """X_WB of the box: the label facing the left camera over the views the inspection meets
    (module doc): depth 0.5–0.95 m, its centre up to ±`OFF_AXIS` of the depth off the axis,
    tilted up to ±`TILT_RAD` about the camera's x and y axes and rolled up to ±`ROLL_RAD`."""
    depth = rng.uniform(0.5, 0.95)
    lateral = depth * rng.uniform(-OFF_AXIS, OFF_AXIS, 2)
    p_WQo = X_WL @ np.array([lateral[0], lateral[1], depth])
    facing = RotationMatrix.MakeXRotation(np.pi)  # x_Q = x_C, y_Q = −y_C, z_Q = −z_C
    angles = rng.uniform(-1.0, 1.0, 3) * [TILT_RAD, TILT_RAD, ROLL_RAD]
    tilt = RotationMatrix(RollPitchYaw(angles))
    X_WQ = RigidTransform(X_WL.rotation() @ facing @ tilt, p_WQo)
    return X_WQ @ X_BQ.inverse()


class CalibrationError(DexterDrakeError, RuntimeError):
    """The detector cannot be calibrated on this label: the eyes cannot take part in fusion."""


_FAILED: dict[str, str] = {}  # label → why it could not be calibrated, in this process


@functools.cache
def detector_calibration(label_text: str) -> DetectorCalibration:
    """The calibration of the module doc for the label `label_text` (a scenario barcode), read
    from the disk cache when this code has measured it before; CalibrationError if it cannot be."""
    if label_text in _FAILED:
        raise CalibrationError(_FAILED[label_text])
    try:
        measured = _measure(label_text)
    except CalibrationError as e:
        _FAILED[label_text] = str(e)
        raise
    fields = dict(measured)
    fields["bias_px"] = {n: np.array(v) for n, v in measured["bias_px"].items()}
    fields["bias_cov_px"] = np.array(measured["bias_cov_px"])
    return DetectorCalibration(**fields)


def _pose_errors(label_text: str) -> tuple[list, list, list, list, int]:
    """Per usable pose: the 8-px error, the 8 × 8 block-diagonal noise covariance the draws
    measured, the width's error and its noise variance; and the count of outlier poses."""
    scenario = Scenario(seed=CALIBRATION_SEED, barcode=label_text, cameras=True)
    station = build_station(scenario)
    context = station.create_context()
    plant = station.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    eyes = EyeSensor(station, CALIBRATION_SEED, None)
    rng = np.random.default_rng(CALIBRATION_SEED)
    K = intrinsics()
    corners_Q = label_corners_Q(station.label)
    errors, noise_cov, width_errors, width_var = [], [], [], []
    outliers = 0
    X_WL0 = camera_pose(station, context, "left_camera")
    for _ in range(CALIBRATION_POSES):
        X_WB = calibration_pose(X_WL0, rng)
        plant.SetFreeBodyPose(plant_context, station.box, X_WB)
        X_WQ = X_WB @ X_BQ
        p_WCorners = np.array([X_WQ @ p for p in corners_Q])
        found = {}
        for name in CAMERA_NAMES:
            X_WC = camera_pose(station, context, name).GetAsMatrix4()
            roi = eyes.roi(X_WC, X_WQ.translation())
            detected = None if roi is None else eyes.detect(
                render(station, context, name), roi, name, with_width=name == "left_camera")
            if detected is None:
                break
            found[name] = (detected, np.array([project(K, X_WC, p) for p in p_WCorners[[1, 2]]]).ravel())
        if len(found) < len(CAMERA_NAMES):
            continue
        if any(np.max(np.abs(d[0] - exact)) > OUTLIER_PX for d, exact in found.values()):
            outliers += 1  # a wrong match: the filter's gate handles those, not Σ_γ
            continue
        errors.append(np.concatenate([found[n][0][0] - found[n][1] for n in CAMERA_NAMES]))
        N = np.zeros((8, 8))
        N[:4, :4], N[4:, 4:] = (found[n][0][1] for n in CAMERA_NAMES)
        noise_cov.append(N)
        width = found["left_camera"][0][3]
        if width is not None:
            width_errors.append(width.value_m - BOX_SIZE[1])
            width_var.append(width.sigma_m**2)
    return errors, noise_cov, width_errors, width_var, outliers


def upper_confidence_factor(n: int, confidence: float = CONFIDENCE) -> float:
    """(n − 1)/χ²_{1−c}(n − 1): a variance estimated from n samples, times this, bounds the true
    one from above with probability c (the sample variance times (n − 1)/σ² is χ²(n − 1))."""
    return (n - 1) / chi2_quantile(1.0 - confidence, n - 1)


def check_calibration(value: dict, label_text: str = "") -> dict:
    """`value` if it is a calibration `_measure` can give (every field of `DetectorCalibration`,
    finite, in range: biases within `OUTLIER_PX`, a symmetric positive semi-definite 8 × 8
    covariance within `OUTLIER_PX`², MIN_POSES … CALIBRATION_POSES poses), else ValueError naming
    the first bad field."""
    names = {f.name for f in dataclasses.fields(DetectorCalibration)}
    if not isinstance(value, dict) or set(value) != names:
        raise ValueError(f"not the calibration's fields: {value!r:.80}")
    bias = value["bias_px"]
    if not isinstance(bias, dict) or set(bias) != set(CAMERA_NAMES):
        raise ValueError("bias_px must hold a vector per camera")
    for name in CAMERA_NAMES:
        b = np.asarray(bias[name], dtype=float)
        if b.shape != (4,) or not np.all(np.abs(b) <= OUTLIER_PX):
            raise ValueError(f"bias_px of {name} is not 4 numbers within ±{OUTLIER_PX} px")
    C = np.asarray(value["bias_cov_px"], dtype=float)
    if C.shape != (8, 8) or not np.all(np.abs(C) <= OUTLIER_PX**2) or not np.allclose(C, C.T) \
            or np.linalg.eigvalsh(C).min() < -1e-9 * max(1.0, float(np.abs(C).max())):
        raise ValueError(f"bias_cov_px is not a symmetric positive semi-definite 8 x 8 matrix "
                         f"within {OUTLIER_PX}² px²")
    for name, low, high in (("width_bias_m", -BOX_SIZE[1], BOX_SIZE[1]),
                            ("sigma_width_bias_m", 0.0, BOX_SIZE[1]),
                            ("rms_error_px", 0.0, OUTLIER_PX), ("residual_rms_px", 0.0, OUTLIER_PX),
                            ("noise_sigma_px", 0.0, OUTLIER_PX)):
        if isinstance(value[name], bool) or not isinstance(value[name], int | float) \
                or not low <= value[name] <= high:
            raise ValueError(f"{name} {value[name]!r} is not within [{low}, {high}]")
    used, outliers = value["poses_used"], value["outliers"]
    if not (type(used) is int and type(outliers) is int and MIN_POSES <= used <= CALIBRATION_POSES
            and 0 <= outliers <= CALIBRATION_POSES - used):
        raise ValueError(f"poses_used {used!r} and outliers {outliers!r} do not fit "
                         f"{CALIBRATION_POSES} poses")
    return value


@functools.partial(disk_cached_json, decode=lambda value, arguments: check_calibration(value, **arguments))
def _measure(label_text: str) -> dict:
    """The calibration's fields as JSON (module doc); CalibrationError (nothing kept on disk) if
    the detector found the label at fewer than `MIN_POSES` poses."""
    errors, noise_cov, width_errors, width_var, outliers = _pose_errors(label_text)
    n = len(errors)
    if n < MIN_POSES:
        raise CalibrationError(f"the eyes' label detector found the {label_text} label at {n} of the "
                               f"{CALIBRATION_POSES} calibration poses (at least {MIN_POSES} needed)")
    E = np.array(errors)
    mean = E.mean(axis=0)
    S = np.cov(E.T)
    N = np.mean(noise_cov, axis=0)
    w, V = np.linalg.eigh(S - N)
    Sigma_b = upper_confidence_factor(n) * ((V * np.clip(w, 0.0, None)) @ V.T + S / n)
    if len(width_errors) >= MIN_POSES:
        width_bias = float(np.mean(width_errors))
        m = len(width_errors)
        var = float(np.var(width_errors, ddof=1))
        width_var_sys = max(var - float(np.mean(width_var)), 0.0)
        sigma_width = float(np.sqrt(upper_confidence_factor(m) * (width_var_sys + var / m)))
    else:  # too few widths to learn their bias from: none subtracted, the whole RMS is its σ
        width_bias = 0.0
        sigma_width = float(np.sqrt(np.mean(np.square(width_errors)))) if width_errors else 0.0
    left, right = CAMERA_NAMES
    return {"bias_px": {left: mean[:4].tolist(), right: mean[4:].tolist()},
            "bias_cov_px": (0.5 * (Sigma_b + Sigma_b.T)).tolist(),
            "width_bias_m": width_bias, "sigma_width_bias_m": sigma_width,
            "rms_error_px": float(np.sqrt(np.mean(E**2))),
            "residual_rms_px": float(np.sqrt(np.mean((E - mean) ** 2))),
            "noise_sigma_px": float(np.sqrt(np.mean(np.diagonal(N)))),
            "poses_used": n, "outliers": outliers}
