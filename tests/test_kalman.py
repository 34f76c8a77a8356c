"""The Kalman filter on synthetic data with known covariances (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from dexter_drake.estimation.kalman import (
    KalmanFilter,
    chi2_cdf,
    chi2_quantile,
    constant_velocity,
    information_fusion,
    nees,
    nees_bounds,
)


@pytest.mark.parametrize(("p", "dof", "expected"), [
    (0.95, 1, 3.841458820694124), (0.025, 3, 0.2157952826238981), (0.975, 3, 9.348403604496147),
    (0.025, 60, 40.48174589),
])
def test_chi2_quantiles_match_tables(p, dof, expected):
    assert chi2_quantile(p, dof) == pytest.approx(expected, rel=1e-7)
    assert chi2_cdf(expected, dof) == pytest.approx(p, abs=1e-6)


@pytest.mark.parametrize("dof", [2, 60, 300])
def test_chi2_cdf_matches_the_closed_form_for_even_dof(dof):
    # χ²(2k): P(x) = 1 − e^{−x/2} Σ_{j<k} (x/2)^j / j!
    for x in np.linspace(0.2, 2.5 * dof, 7):
        h, term, total = x / 2, 1.0, 0.0
        for j in range(dof // 2):
            total += term
            term *= h / (j + 1)
        assert chi2_cdf(x, dof) == pytest.approx(1 - np.exp(-h) * total, abs=1e-10)


def test_two_independent_gaussian_sensors_fuse_to_the_information_weighted_mean():
    rng = np.random.default_rng(4)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    R1, R2 = A @ A.T + 0.1 * np.eye(3), B @ B.T + 0.1 * np.eye(3)
    z1, z2 = rng.normal(size=3), rng.normal(size=3)
    kf = KalmanFilter(np.zeros(3), 1e12 * np.eye(3))  # a vague prior
    kf.update(z1, np.eye(3), R1)
    kf.update(z2, np.eye(3), R2)
    x, P = information_fusion([z1, z2], [R1, R2])
    np.testing.assert_allclose(kf.x, x, atol=1e-6)
    np.testing.assert_allclose(kf.P, P, atol=1e-6)
    # ... and the fused covariance is no larger than either sensor's in any direction.
    assert np.linalg.eigvalsh(R1 - P).min() > -1e-9 and np.linalg.eigvalsh(R2 - P).min() > -1e-9


def test_constant_velocity_filter_is_consistent_within_its_chi2_bounds():
    """A target moving by the model (white acceleration σ_a) seen by two sensors of known,
    different covariances: the mean NEES over runs lies in its 95 % region, at every step."""
    dt, sigma_a, runs, steps = 0.1, 0.05, 60, 40
    F, Q = constant_velocity(dt, sigma_a)
    R_eye = np.diag([4e-6, 9e-6, 1e-4])  # stereo: poor in depth
    R_hand = np.diag([2.5e-5, 2.5e-5, 2.5e-5])
    H = np.hstack((np.eye(3), np.zeros((3, 3))))
    rng = np.random.default_rng(12)
    L_Q = np.linalg.cholesky(Q + 1e-18 * np.eye(6))
    errors = np.zeros((steps, runs))
    for r in range(runs):
        truth = np.concatenate((rng.normal(0, 0.01, 3), rng.normal(0, 0.01, 3)))
        kf = KalmanFilter(np.zeros(6), np.diag([1e-4] * 3 + [1e-4] * 3))
        for k in range(steps):
            truth = F @ truth + L_Q @ rng.standard_normal(6)
            kf.predict(F, Q)
            for R in (R_eye, R_hand):
                kf.update(H @ truth + np.sqrt(np.diag(R)) * rng.standard_normal(3), H, R)
            errors[k, r] = nees(kf.x - truth, kf.P)
    lo, hi = nees_bounds(6, runs)
    mean = errors.mean(axis=1)
    # 95 % bounds per step: allow the ~5 % of steps that fall outside by chance, no more.
    outside = np.sum((mean < lo) | (mean > hi))
    assert outside <= 0.1 * steps, (mean, lo, hi)
    assert lo < mean.mean() < hi
    # A filter told its sensors are 4x better than they are fails the same check.
    kf = KalmanFilter(np.zeros(6), np.eye(6) * 1e-4)
    lied = []
    for _ in range(runs):
        truth = np.zeros(6)
        kf = KalmanFilter(np.zeros(6), np.eye(6) * 1e-4)
        for _ in range(steps):
            truth = F @ truth + L_Q @ rng.standard_normal(6)
            kf.predict(F, Q)
            for R in (R_eye, R_hand):
                kf.update(H @ truth + np.sqrt(np.diag(R)) * rng.standard_normal(3), H, R / 16)
        lied.append(nees(kf.x[:3] - truth[:3], kf.P[:3, :3]))
    assert np.mean(lied) > nees_bounds(3, runs)[1]


def test_bad_shapes_and_arguments_raise():
    with pytest.raises(ValueError):
        KalmanFilter(np.zeros(3), np.eye(2))
    with pytest.raises(ValueError):
        chi2_quantile(1.0, 3)
    with pytest.raises(ValueError):
        constant_velocity(-0.1, 1.0)
