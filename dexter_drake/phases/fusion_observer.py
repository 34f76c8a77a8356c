"""Kalman fusion of eyes and hands during φ_cg and φ_R3 ◁ φ_wc (paper Sec. VII's future work).

`FusionObserver` rides along an `phases.inspection.Inspection` (the run calls it at each
read, when the grasp closes and at every control step of the held phases); it never touches the
simulation. The filter's state is x = (p, v, b, c): M (dexter.sensors: the label's right-side
midpoint) in the world, its velocity, the hands' bias b — the error of the grasp-time record of M
in the palms, which every later kinematic reading shares — and the eyes' bias c — the detector's
systematic error (dexter.calibration), which fixes of nearly the same view share.

- Process: constant velocity, white acceleration σ_a = `SIGMA_A`: the held box's acceleration,
  measured on seed 0's inspection at the 0.1 s samples, has an RMS of 0.10–0.16 m/s² per axis and
  peaks of ~1 m/s² where the law switches; σ_a = 0.3 m/s² covers the first with margin. b is a
  random walk of `SIGMA_BIAS` m/√s (slip in the palms; the inspections slip a few mm at most);
  c a first-order Gauss-Markov process that decorrelates over `TAU_EYE_BIAS` s as the view
  changes, stationary at the latest fix's calibrated bias covariance Σ_c (c ← a c + w,
  a = exp(−dt/τ), Q_c = (1 − a²) Σ_c): what remains of the detector's error after the
  calibration's mean is subtracted changes with the view.
- Eyes: z_v = p + c + w_v, R = the noise part of Σ_v (Eq. 3), at each read and — unless the
  observer's `visual_period` is None — every `visual_period` s of simulated time (`VISUAL_PERIOD`);
  a fix whose innovation's NIS exceeds χ²₃(0.999) is logged but not fused (a wrong match).
  Hands: z_k = p + b + w_k, R = Σ_k (Eq. 1), every `KINEMATIC_PERIOD` s.
- Start (grasp closed): the eyes' fix p̂_0 = p + c + w_0 is recorded in the palms (encoder error
  e_0, Σ_e0), so b = c + w_0 − e_0 to first order. With estimates p̂_0, b̂ = ĉ = 0 the errors are
  e_p = c + w_0, e_c = −c, e_b = −b: P_pp = Σ_c + Σ_w, P_pc = −Σ_c, P_pb = −(Σ_c + Σ_w), P_cc = Σ_c,
  P_cb = Σ_c, P_bb = Σ_c + Σ_w + Σ_e0; the hands' first reading, a copy of p̂_0, is not fused.

Each sensor alone is scored too, against its own covariance: the eyes' fix with Σ_v (noise and
bias); the hands' reading with Σ_k + P_bb(0) (a lone hands estimate has no eyes to learn its bias
from). The plant's pose of M is read only to score (errors, NEES).
"""

from __future__ import annotations

import math

import numpy as np

from dexter_drake.control.fields.localizability import localizability_3d
from dexter_drake.dexter.calibration import detector_calibration
from dexter_drake.dexter.grasp_geometry import box_half_extents
from dexter_drake.dexter.labelled_box import X_BQ, label_corners_Q
from dexter_drake.dexter.sensors import EyeSensor, HandSensor, palm_contact_offset, tracked_point_in_box
from dexter_drake.estimation.kalman import KalmanFilter, chi2_quantile, constant_velocity, nees
from dexter_drake.perception.stereo import project

SIGMA_A = 0.3  # m/s², white acceleration of the held box (process noise; see the module doc)
SIGMA_BIAS = 1e-3  # m/√s, random walk of the hands' bias (slip)
SIGMA_V0 = 0.05  # m/s, the box's speed when the grasp closes (prior)
TAU_EYE_BIAS = 5.0  # s over which the eyes' bias decorrelates as the view changes (Gauss-Markov)
KINEMATIC_PERIOD = 0.1  # s of simulated time between joint readings
VISUAL_PERIOD = 0.5  # s between stereo fixes: each costs two renders (~0.5 s wall each, 1920×1440)
GATE = chi2_quantile(0.999, 3)  # innovations beyond it are rejected (a fix on the wrong thing)
P, V, B, C = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
I3, Z3 = np.eye(3), np.zeros((3, 3))
H_EYES = np.hstack((I3, Z3, Z3, I3))
H_HANDS = np.hstack((I3, Z3, I3, Z3))


def _sigma(R) -> float:
    """sqrt(trace R): the RMS length of an error of covariance R (m)."""
    return float(math.sqrt(max(np.trace(R), 0.0)))


class FusionObserver:
    """Eyes, hands and their Kalman fusion over one inspection (module doc)."""

    def __init__(self, inspection, seed: int | None = None, visual_period: float | None = VISUAL_PERIOD):
        self.inspection = inspection
        self.visual_period = visual_period  # None: the eyes fix M at the reads only
        seed = inspection.scenario.seed if seed is None else seed
        station = inspection.station
        self.plant = station.plant
        self.eyes = EyeSensor(station, seed, detector_calibration(station.scenario.barcode))
        offset = palm_contact_offset(self.plant, station.scene_graph, station.indices.left_hand)
        self.hands = HandSensor(self.plant, station.indices, seed, contact_offset_m=offset)
        self.p_BM = tracked_point_in_box(station.label)
        self.p_MQo = X_BQ.translation() - self.p_BM  # M to the label's centre, in the box frame
        self.kf: KalmanFilter | None = None
        self.t_filter = self.t_visual = self.t_kinematic = -math.inf
        self.bias0 = None
        self.eye_bias_cov = np.zeros((3, 3))
        self.grasp: dict | None = None
        self.samples: list[dict] = []
        self.stages: dict[str, dict] = {}
        self.sizes = {"eyes": [], "hands": []}
        self.true_width_m = 2.0 * float(_half_width(station))

    # What the robot believes M is, for the eyes' search region -----------------------------
    def _prior(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot's estimates of M and of the label's centre (box orientation as grasped: the
        held box keeps the table's orientation under φ_orient)."""
        if self.kf is not None:
            p_WM = self.kf.x[P].copy()
        else:  # the inspection's belief before the grasp: the table's stereo fix of the box
            p_WM = self.inspection.X_WB_estimate @ self.p_BM
        return p_WM, p_WM + self.p_MQo

    def _truth(self) -> np.ndarray:
        """M in the world from the plant — for scoring only."""
        plant_context = self.inspection.cs.plant_context(self.inspection.context)
        return self.plant.EvalBodyPoseInWorld(plant_context, self.inspection.station.box) @ self.p_BM

    def _pixel_errors(self, eyes) -> dict:
        """camera → the fix's (u_TR, v_TR, u_BR, v_BR) less the corners' exact projections from the
        plant's box pose — for scoring only, as the calibration scores its poses."""
        plant_context = self.inspection.cs.plant_context(self.inspection.context)
        X_WQ = self.plant.EvalBodyPoseInWorld(plant_context, self.inspection.station.box) @ X_BQ
        corners_W = [X_WQ @ p for p in label_corners_Q(self.inspection.station.label)[[1, 2]]]
        X = self.eyes.camera_poses(self.inspection.context)
        exact = {n: np.concatenate([project(self.eyes.K, X[n], p) for p in corners_W]) for n in eyes.pixels}
        return {n: (np.asarray(eyes.pixels[n]) - exact[n]).tolist() for n in eyes.pixels}

    def _q(self) -> np.ndarray:
        return self.plant.GetPositions(self.inspection.cs.plant_context(self.inspection.context))

    def _time(self) -> float:
        return self.inspection.context.get_time()

    # Hooks the inspection calls ----------------------------------------------------------------
    def on_read(self, stage: str) -> None:
        if stage == "table":
            fix = self.eyes.measure(self.inspection.context, *self._prior())
            sample = self._record(fix, None, "table")
        elif self.kf is not None:
            sample = self._sample(stage, force_visual=True)
        else:
            return
        sample["read"] = stage
        self.stages[stage] = self._stage_entry(stage, sample)

    def on_grasp(self) -> None:
        """The grasp has closed: the eyes' fix starts the filter and is recorded in the palms."""
        fix = self.eyes.measure(self.inspection.context, *self._prior())
        if fix is None:
            return  # no fix, no fusion: the report says so
        q_read = self.hands.read(self._q())
        Sigma_e0 = self.hands.record_grasp(q_read, fix.point.p_W)
        Sc, Sw = fix.R_bias, fix.R_noise
        P0 = np.zeros((12, 12))
        P0[P, P] = Sc + Sw
        P0[P, C] = P0[C, P] = -Sc
        P0[P, B] = P0[B, P] = -(Sc + Sw)
        P0[C, C] = P0[C, B] = P0[B, C] = Sc
        P0[B, B] = Sc + Sw + Sigma_e0
        P0[V, V] = SIGMA_V0**2 * I3
        self.eye_bias_cov = Sc
        self.kf = KalmanFilter(np.concatenate((fix.point.p_W, np.zeros(9))), P0)
        self.bias0 = P0[B, B].copy()
        self.t_filter = self.t_visual = self.t_kinematic = self._time()
        sample = self._record(fix, self.hands.measure(q_read), "grasp", fused=True)
        self.grasp = {"t": sample["t"], "mol": sample["mol"], "sigma_visual_m": sample["visual"]["sigma_m"],
                      "mom_mean": float(np.mean(sample["mom"])),
                      "sigma_kinematic_encoder_m": _sigma(sample["kinematic"]["R_encoder"])}

    def on_sample(self, phase: str) -> None:
        if self.kf is not None and self._time() - self.t_kinematic >= KINEMATIC_PERIOD - 1e-9:
            self._sample(phase)

    # The filter ----------------------------------------------------------------------------------
    def _sample(self, phase: str, force_visual: bool = False) -> dict:
        t = self._time()
        dt = t - self.t_filter
        F, Q = constant_velocity(dt, SIGMA_A)
        Phi, Qx = np.eye(12), np.zeros((12, 12))
        Phi[:6, :6], Qx[:6, :6] = F, Q
        Qx[B, B] = SIGMA_BIAS**2 * dt * I3
        a = math.exp(-dt / TAU_EYE_BIAS)  # c: first-order Gauss-Markov, stationary at the latest Σ_c
        Phi[C, C] = a * I3
        Qx[C, C] = (1.0 - a * a) * self.eye_bias_cov
        self.kf.predict(Phi, Qx)
        self.t_filter = t
        q_read = self.hands.read(self._q())
        hands = self.hands.measure(q_read)
        self.kf.update(hands.p_W, H_HANDS, hands.R)
        self.t_kinematic = t
        w = self.hands.width(q_read)
        self.sizes["hands"].append((w.value_m, w.sigma_m, w.sigma_bias_m))
        eyes = None
        periodic = self.visual_period is not None and t - self.t_visual >= self.visual_period - 1e-9
        if force_visual or periodic:
            eyes = self.eyes.measure(self.inspection.context, *self._prior())
            self.t_visual = t
            if eyes is not None:
                nu = eyes.point.p_W - H_EYES @ self.kf.x
                gated = nees(nu, H_EYES @ self.kf.P @ H_EYES.T + eyes.R_noise) > GATE
                if not gated:
                    self.kf.update(eyes.point.p_W, H_EYES, eyes.R_noise)
                    self.eye_bias_cov = eyes.R_bias
        sample = self._record(eyes, hands, phase, fused=True)
        if eyes is not None:
            sample["visual"]["gated"] = bool(gated)
        return sample

    def _record(self, eyes, hands, phase: str, fused: bool = False) -> dict:
        truth = self._truth()
        sample = {"t": self._time(), "phase": phase, "true": truth.tolist()}
        if eyes is not None:
            sample["visual"] = _scored(eyes.point.p_W, eyes.point.R, truth)
            sample["mol"] = self._mol(eyes.point.p_W)
            sample["X_WL"] = self.eyes.camera_poses(self.inspection.context)["left_camera"].tolist()
            sample["pixel_sigma_px"] = {n: np.sqrt(np.diag(c)).tolist() for n, c in eyes.pixel_cov.items()}
            sample["corners_left_px"] = eyes.corners["left_camera"].tolist()
            sample["pixel_error_px"] = self._pixel_errors(eyes)
            if eyes.size is not None:
                sample["size_visual"] = [eyes.size.value_m, eyes.size.sigma_m]
                if phase != "table":
                    self.sizes["eyes"].append((eyes.size.value_m, eyes.size.sigma_m, eyes.size.sigma_bias_m))
        if hands is not None:
            sample["kinematic"] = _scored(hands.p_W, hands.R + self.bias0, truth)
            sample["kinematic"]["R_encoder"] = hands.R.tolist()
            sample["mom"] = list(self.inspection.cs.primitives["kc"].arm_manipulability(
                self.inspection.cs.plant_context(self.inspection.context)))
        if fused and self.kf is not None:
            sample["fused"] = _scored(self.kf.x[P], self.kf.P[P, P], truth)
        self.samples.append(sample)
        return sample

    def _mol(self, p_WM: np.ndarray) -> float:
        X = self.eyes.camera_poses(self.inspection.context)
        return localizability_3d(p_WM, [(m[:3, :3], m[:3, 3]) for m in X.values()])

    # Report ----------------------------------------------------------------------------------------
    def _stage_entry(self, stage: str, sample: dict) -> dict:
        def part(key, field):
            return sample[key][field] if key in sample else None
        return {"name": stage, "t": sample["t"], "error_visual_m": part("visual", "error_m"),
                "error_kinematic_m": part("kinematic", "error_m"),
                "error_fused_m": part("fused", "error_m"), "sigma_visual_m": part("visual", "sigma_m"),
                "sigma_kinematic_m": part("kinematic", "sigma_m"), "sigma_fused_m": part("fused", "sigma_m"),
                "nees_visual": part("visual", "nees"), "nees_kinematic": part("kinematic", "nees"),
                "nees_fused": part("fused", "nees"), "mol": sample.get("mol"),
                "sigma_kinematic_encoder_m": _sigma(sample["kinematic"]["R_encoder"]) if "kinematic" in sample
                else None,
                "mom_mean": float(np.mean(sample["mom"])) if "mom" in sample else None}

    def size_estimate(self) -> dict:
        """The width along the squeeze axis: each sensor's readings averaged with weights 1/σ_noise²
        (σ_noise² = σ² − σ_bias²), σ² = 1/Σ σ_noise⁻² + σ_bias² (the systematic part does not
        average away); then the two sensors' estimates fused by their information."""
        out = {"true_m": self.true_width_m}
        fused_info = fused_sum = 0.0
        for name in ("eyes", "hands"):
            readings = [r for r in self.sizes[name] if r[1] > r[2] and math.isfinite(r[0])]
            if not readings:
                out[name] = None
                continue
            values, sigmas, biases = np.array(readings).T
            weights = 1.0 / (sigmas**2 - biases**2)
            mean = float(np.sum(weights * values) / np.sum(weights))
            sigma = math.sqrt(1.0 / np.sum(weights) + float(np.max(biases)) ** 2)
            out[name] = {"estimate_m": mean, "sigma_m": sigma, "readings": len(values),
                         "scatter_m": float(np.std(values, ddof=1)) if len(values) > 1 else None}
            fused_info += 1.0 / sigma**2
            fused_sum += mean / sigma**2
        out["estimate_m"] = fused_sum / fused_info if fused_info else None
        out["sigma_m"] = 1.0 / math.sqrt(fused_info) if fused_info else None
        return out

    def report(self) -> dict:
        stages = [self.stages[s] for s in ("table", "manipulable", "acute") if s in self.stages]
        return {"stages": stages, "size": self.size_estimate(), "grasp": self.grasp, "samples": self.samples,
                "model": {"sigma_a_m_s2": SIGMA_A, "sigma_bias_m_sqrt_s": SIGMA_BIAS,
                          "encoder_sigma_rad": self.hands.sigma_q, "visual_period_s": self.visual_period,
                          "kinematic_period_s": KINEMATIC_PERIOD, "noise_draws": self.eyes.noise_draws,
                          "detector_calibration": None if self.eyes.calibration is None
                          else self.eyes.calibration.summary()},
                "started": self.kf is not None}


def _scored(p_W, R, truth) -> dict:
    error = np.asarray(p_W) - truth
    return {"p_W": np.asarray(p_W).tolist(), "R": np.asarray(R).tolist(),
            "error_m": float(np.linalg.norm(error)), "sigma_m": _sigma(R), "nees": nees(error, R)}


def _half_width(station) -> float:
    """Half the box's size along its y axis (the squeeze axis), from its collision geometry."""
    return box_half_extents(station)[1]
