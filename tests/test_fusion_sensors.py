"""The eyes' detector and covariance, and the hands' covariance, against what they claim
(no simulation: synthetic images, Monte Carlo through the same functions, one built station)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from dexter_drake.dexter.cameras import CAMERA_NAMES, intrinsics
from dexter_drake.dexter.sensors import HandSensor, stereo_midpoint
from dexter_drake.estimation.kalman import nees, nees_bounds
from dexter_drake.perception.label_quad import label_quad, quad_centre
from dexter_drake.perception.stereo import project, triangulate

SUPER = 8


def synthetic_label(corners: np.ndarray, shape=(240, 320)) -> np.ndarray:
    """A white square (with black bars inside its quiet zone) on a tan face, area-sampled."""
    h, w = shape
    big = np.zeros((h * SUPER, w * SUPER, 3), np.uint8)
    big[:] = (150, 110, 60)
    def fill(points, colour):  # sub-pixel vertices: 4 fractional bits (cv2's `shift`)
        vertices = np.round(((points + 0.5) * SUPER - 0.5) * 16).astype(np.int32)
        cv2.fillConvexPoly(big, vertices, colour, cv2.LINE_8, 4)

    fill(corners, (210, 210, 205))
    centre = corners.mean(axis=0)
    fill((corners - centre) * 0.6 + centre, (10, 10, 10))
    return big.reshape(h, SUPER, w, SUPER, 3).mean(axis=(1, 3)).round().astype(np.uint8)


CORNERS = np.array([[92.3, 61.7], [231.8, 55.2], [236.4, 190.9], [88.1, 185.6]])


def test_label_quad_finds_the_corners_to_a_tenth_of_a_pixel_and_the_diagonals_centre():
    image = synthetic_label(CORNERS)
    quad = label_quad(image, (60, 30, 270, 220))
    assert quad is not None
    np.testing.assert_allclose(quad, CORNERS, atol=0.1)
    expected = quad_centre(CORNERS)
    assert np.linalg.norm(quad_centre(quad) - expected) < 0.1
    # Not the corners' mean under perspective: the diagonals' intersection is the square's centre.
    assert np.linalg.norm(CORNERS.mean(axis=0) - expected) > 0.5


def test_a_square_cut_by_the_image_border_gives_only_the_sides_it_has():
    shifted = CORNERS - [120.0, 0.0]  # the left side beyond the image's left border
    image = synthetic_label(shifted)
    quad = label_quad(image, (0, 30, 150, 220), need=(1, 2))
    assert quad is not None
    np.testing.assert_allclose(quad[[1, 2]], shifted[[1, 2]], atol=0.1)
    assert np.isnan(quad[[0, 3]]).all()
    assert label_quad(image, (0, 30, 150, 220)) is None  # all four needed: none


def test_nothing_bright_in_the_region_is_none():
    image = np.full((100, 100, 3), 120, np.uint8)
    assert label_quad(image, (10, 10, 90, 90)) is None


def test_stereo_midpoint_covariance_matches_monte_carlo_through_the_triangulation():
    """Σ_v = ¼ [J_T J_B] Σ_γ [J_T J_B]ᵀ (Eq. 3) against pixels drawn from the claimed Σ_px."""
    K = intrinsics()
    X = {}
    for name, y in zip(CAMERA_NAMES, (0.12, -0.12), strict=True):
        X_WC = np.eye(4)
        X_WC[:3, :3] = np.column_stack(([0, -1, 0], [0, 0, -1], [1, 0, 0]))  # z_C = x_W, x_C = −y_W
        X_WC[:3, 3] = [0.0, y, 1.2]
        X[name] = X_WC
    T, B = np.array([0.6, -0.05, 1.3]), np.array([0.61, -0.05, 1.1])
    rng = np.random.default_rng(5)
    px, cov = {}, {}
    for name in CAMERA_NAMES:
        px[name] = np.concatenate([project(K, X[name], T), project(K, X[name], B)])
        A = rng.normal(size=(4, 4))
        cov[name] = 0.04 * (A @ A.T / 4 + 0.2 * np.eye(4))
    fix = stereo_midpoint(px, cov, X, K)
    np.testing.assert_allclose(fix.p_W, 0.5 * (T + B), atol=1e-9)
    draws = []
    for _ in range(4000):
        noisy = {n: rng.multivariate_normal(px[n], cov[n]) for n in CAMERA_NAMES}
        left, right = CAMERA_NAMES
        t = triangulate(noisy[left][:2], noisy[right][:2], K, X[left], X[right])
        b = triangulate(noisy[left][2:], noisy[right][2:], K, X[left], X[right])
        draws.append(0.5 * (t + b))
    empirical = np.cov(np.array(draws).T)
    np.testing.assert_allclose(np.sqrt(np.diag(empirical)), np.sqrt(np.diag(fix.R)), rtol=0.08)
    errors = np.array(draws) - fix.p_W
    lo, hi = nees_bounds(3, len(draws))
    assert lo < np.mean([nees(e, fix.R) for e in errors]) < hi


def test_hands_covariance_is_the_scatter_of_forward_kinematics_under_encoder_noise(station):
    plant = station.plant
    q = plant.GetPositions(plant.CreateDefaultContext())
    hands = HandSensor(plant, station.indices, seed=3, sigma_q=2e-3)
    hands.record_grasp(q, np.array([0.62, 0.0, 0.95]))
    reads = [hands.measure(hands.read(q)) for _ in range(400)]
    claimed = hands.measure(q).R  # Σ_k at the true configuration
    points = np.array([r.p_W for r in reads])
    exact = hands.measure(q).p_W
    lo, hi = nees_bounds(3, len(reads))
    assert lo < np.mean([nees(p - exact, claimed) for p in points]) < hi
    widths = np.array([hands.width(hands.read(q)).value_m for _ in range(400)])
    assert np.std(widths) == pytest.approx(hands.width(q).sigma_m, rel=0.15)


def test_hands_know_nothing_before_the_grasp(station):
    hands = HandSensor(station.plant, station.indices, seed=0)
    with pytest.raises(RuntimeError):
        hands.measure(station.plant.GetPositions(station.plant.CreateDefaultContext()))


def test_stereo_midpoint_carries_the_views_cross_covariance():
    """A pixel error shared by both views (the calibrated detector bias is) moves T and B alike:
    Σ_v with the cross block matches Monte Carlo; without it, it does not."""
    K = intrinsics()
    X = {}
    for name, y in zip(CAMERA_NAMES, (0.12, -0.12), strict=True):
        X_WC = np.eye(4)
        X_WC[:3, :3] = np.column_stack(([0, -1, 0], [0, 0, -1], [1, 0, 0]))
        X_WC[:3, 3] = [0.0, y, 1.2]
        X[name] = X_WC
    T, B = np.array([0.6, -0.05, 1.3]), np.array([0.61, -0.05, 1.1])
    left, right = CAMERA_NAMES
    px = {n: np.concatenate([project(K, X[n], T), project(K, X[n], B)]) for n in CAMERA_NAMES}
    # The same shift of every corner in both views, plus a little independent noise.
    shared = np.kron(np.ones((4, 4)), np.eye(2))[:8, :8] * 0.02
    full = shared + 0.002 * np.eye(8)
    cov = {left: full[:4, :4], right: full[4:, 4:], (left, right): full[:4, 4:]}
    fix = stereo_midpoint(px, cov, X, K)
    blind = stereo_midpoint(px, {left: full[:4, :4], right: full[4:, 4:]}, X, K)
    rng = np.random.default_rng(8)
    draws = []
    for e in rng.multivariate_normal(np.zeros(8), full, size=4000):
        noisy = {left: px[left] + e[:4], right: px[right] + e[4:]}
        t = triangulate(noisy[left][:2], noisy[right][:2], K, X[left], X[right])
        b = triangulate(noisy[left][2:], noisy[right][2:], K, X[left], X[right])
        draws.append(0.5 * (t + b) - fix.p_W)
    lo, hi = nees_bounds(3, len(draws))
    assert lo < np.mean([nees(e, fix.R) for e in draws]) < hi
    assert np.mean([nees(e, blind.R) for e in draws]) > hi  # ignoring the shared part lies


def test_calibration_subtracts_the_mean_error_and_keeps_the_rest_as_its_covariance(tmp_path, monkeypatch):
    """dexter.calibration's statistics on synthetic pose errors of known mean and covariance:
    ē recovered, Σ_b = k [(S − N̄)₊ + S/n], the width's mean and σ; computed once, then read from disk."""
    from dexter_drake.dexter import calibration

    monkeypatch.setenv("DEXTER_DRAKE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DEXTER_DRAKE_NO_CACHE", raising=False)
    rng = np.random.default_rng(3)
    mean = np.array([-0.15, -0.17] * 4)
    A = rng.normal(size=(8, 8))
    systematic = 0.002 * (A @ A.T / 8 + 0.5 * np.eye(8))
    noise = 0.0004 * np.eye(8)
    n = 400
    errors = list(rng.multivariate_normal(mean, systematic + noise, size=n))
    widths = list(-0.0005 + rng.normal(0, 1e-4, n))
    calls = []

    def fake_pose_errors(label_text):
        calls.append(label_text)
        return errors, [noise] * n, widths, [0.25e-8] * n, 7

    monkeypatch.setattr(calibration, "_pose_errors", fake_pose_errors)
    monkeypatch.setattr(calibration, "CALIBRATION_POSES", n + 7)  # the range check's pose count
    first = calibration._measure("SYNTH")
    assert calibration._measure("SYNTH") == first and calls == ["SYNTH"]  # read from disk
    left, right = CAMERA_NAMES
    np.testing.assert_allclose(first["bias_px"][left] + first["bias_px"][right], mean, atol=0.01)
    Sigma_b = np.array(first["bias_cov_px"])
    assert np.linalg.eigvalsh(Sigma_b).min() >= 0
    k = calibration.upper_confidence_factor(n)  # the 95 % upper bound of a variance from n samples
    assert 1.1 < k < 1.2
    expected = np.sqrt(k * np.diag(systematic * (1 + 1 / n)))
    np.testing.assert_allclose(np.sqrt(np.diag(Sigma_b)), expected, rtol=0.12)
    assert first["width_bias_m"] == pytest.approx(-0.0005, abs=2e-5)
    assert first["sigma_width_bias_m"] == pytest.approx(np.sqrt(k * (1e-8 - 0.25e-8)), rel=0.15)
    assert first["poses_used"] == n and first["outliers"] == 7
    # Too few usable poses is no calibration: CalibrationError, remembered by the process only.
    monkeypatch.setattr(calibration, "_pose_errors", lambda label: (errors[:3], [noise] * 3, [], [], 57))
    files = sorted(tmp_path.iterdir())
    with pytest.raises(calibration.CalibrationError, match="3 of"):
        calibration._measure("FEW")
    assert sorted(tmp_path.iterdir()) == files  # nothing kept on disk
    calibration.detector_calibration.cache_clear()
    monkeypatch.setattr(calibration, "_FAILED", {})
    with pytest.raises(calibration.CalibrationError):
        calibration.detector_calibration("FEW")
    calibration.detector_calibration.cache_clear()
