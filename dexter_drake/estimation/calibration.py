"""The label detector's systematic error, measured once on a calibration target of known pose.

The camera model's noise is the random part of an image, and `EyeSensor` measures its effect on
every fix by repeated draws. What those draws cannot see is the detector's (and the renderer's)
systematic error: threshold placement on a blurred, area-sampled edge, the corner model. A real
robot measures that by calibration — showing the cameras a target whose pose is known. Here the
target is the same labelled box, placed in a station of its own (never a trial's) at
`CALIBRATION_POSES` seeded poses in front of the left camera: depth uniform in 0.5–0.95 m (the
inspection's range), the label's centre within ±2 cm of the optical axis (φ_track centres it
there), its normal tilted up to ±0.15 rad about each axis. At each pose both views are rendered
and detected as `EyeSensor` does; the corners' errors against their exact projections give the
mean squared pixel error per coordinate (a pose where a corner is off by more than `OUTLIER_PX` is
a wrong match, counted and left out: the filter's gate rejects those), less the noise draws' own
variance:

    σ_bias² = mean(error²) − mean(noise variance),

added to Σ_γ's diagonal (per pixel coordinate) of every fix. Likewise for the eyes' width
(σ_width_bias²). Deterministic for a label; computed once per process (a few seconds of renders).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from dexter_drake.cameras import CAMERA_NAMES, intrinsics
from dexter_drake.labelled_box import X_BQ, label_corners_Q
from dexter_drake.perception.stereo import project
from dexter_drake.scenario import BOX_SIZE, Scenario
from dexter_drake.station import build_station
from dexter_drake.vision import camera_pose, render

CALIBRATION_POSES = 10
CALIBRATION_SEED = 20061  # the calibration's own seed, apart from every trial's
OUTLIER_PX = 2.0  # a corner this far from its projection is a wrong match, not an error to model


@dataclasses.dataclass(frozen=True)
class DetectorCalibration:
    sigma_bias_px: float  # per pixel coordinate of a corner
    sigma_width_bias_m: float
    rms_error_px: float
    noise_sigma_px: float  # the draws' own σ, for comparison
    poses_used: int
    outliers: int  # poses where a view matched the wrong thing (left out)


def calibration_pose(X_WL: RigidTransform, rng: np.random.Generator) -> RigidTransform:
    """X_WB of the box: the label's centre near the left camera's axis, facing it."""
    depth = rng.uniform(0.5, 0.95)
    lateral = rng.uniform(-0.02, 0.02, 2)
    p_WQo = X_WL @ np.array([lateral[0], lateral[1], depth])
    facing = RotationMatrix.MakeXRotation(np.pi)  # x_Q = x_C, y_Q = −y_C, z_Q = −z_C
    tilt = RotationMatrix(RollPitchYaw(rng.uniform(-0.15, 0.15, 3)))
    X_WQ = RigidTransform(X_WL.rotation() @ facing @ tilt, p_WQo)
    return X_WQ @ X_BQ.inverse()


@functools.cache
def detector_calibration(label_text: str) -> DetectorCalibration:
    """The calibration of the module doc for the label `label_text` (a scenario barcode)."""
    from dexter_drake.estimation.sensors import EyeSensor

    scenario = Scenario(seed=CALIBRATION_SEED, barcode=label_text, cameras=True)
    station = build_station(scenario)
    context = station.create_context()
    plant = station.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    eyes = EyeSensor(station, CALIBRATION_SEED, calibration=None)
    rng = np.random.default_rng(CALIBRATION_SEED)
    K = intrinsics()
    corners_Q = label_corners_Q(station.label)
    errors, noise_var, width_errors, width_var = [], [], [], []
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
        for name, ((vector, cov, _, width), exact) in found.items():
            errors.append(vector - exact)
            noise_var.append(np.diag(cov))
            if name == "left_camera" and width is not None:
                width_errors.append(width.value_m - BOX_SIZE[1])
                width_var.append(width.sigma_m**2)
    if not errors:
        raise RuntimeError("the detector found the label at no calibration pose")
    mse, noise = float(np.mean(np.square(errors))), float(np.mean(noise_var))
    width_mse = float(np.mean(np.square(width_errors))) if width_errors else 0.0
    return DetectorCalibration(
        sigma_bias_px=float(np.sqrt(max(mse - noise, 0.0))),
        sigma_width_bias_m=float(np.sqrt(max(width_mse - (np.mean(width_var) if width_var else 0.0), 0.0))),
        rms_error_px=float(np.sqrt(mse)), noise_sigma_px=float(np.sqrt(noise)),
        poses_used=len(errors) // len(CAMERA_NAMES), outliers=outliers)
