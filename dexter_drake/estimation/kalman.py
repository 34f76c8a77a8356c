"""A linear Kalman filter and the consistency checks that keep it honest (paper Sec. VII).

The paper's future work: the conditioning ellipsoids of the visual and spatial acuity metrics give
"the first and second moments needed for the application of Kalman Filter estimation techniques".
This module is the filter; `dexter.sensors` turns the ellipsoids of Eqs. 1 and 3 into
measurement covariances.

- `KalmanFilter`: x (n,), P (n × n); `predict(F, Q)`, `update(z, H, R)` (Joseph form, so P stays
  symmetric positive definite).
- `constant_velocity(dt, sigma_a, dim)`: the discrete white-noise-acceleration model (Bar-Shalom,
  Li & Kirubarajan, "Estimation with Applications to Tracking and Navigation", §6.3.2): state
  (p, v), Q = σ_a² [[dt⁴/4, dt³/2], [dt³/2, dt²]] ⊗ I.
- `nees(error, P)`: the normalised estimation error squared εᵀ P⁻¹ ε; for a consistent estimator of
  dimension n it is χ²(n)-distributed, so the mean of N independent ones times N is χ²(N n).
- `chi2_quantile(p, dof)` and `nees_bounds(dof, runs, confidence)`: the two-sided acceptance region
  of the mean NEES (ibid. §5.4.2), computed from the regularized incomplete gamma function (no scipy).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class KalmanFilter:
    """State estimate x (n,) with covariance P (n × n)."""

    x: np.ndarray
    P: np.ndarray

    def __post_init__(self):
        self.x = np.asarray(self.x, dtype=float).copy()
        self.P = np.asarray(self.P, dtype=float).copy()
        n = self.x.size
        if self.P.shape != (n, n):
            raise ValueError(f"P must be {n} x {n}, got {self.P.shape}")

    def predict(self, F: np.ndarray, Q: np.ndarray) -> None:
        """x ← F x, P ← F P Fᵀ + Q."""
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + Q
        self.P = 0.5 * (self.P + self.P.T)

    def update(self, z: np.ndarray, H: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fuse measurement z = H x + w, w ~ N(0, R); returns the innovation ν and its covariance S.

        K = P Hᵀ S⁻¹, S = H P Hᵀ + R; x ← x + K ν; P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ (Joseph).
        """
        z, H, R = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (z, H, R))
        H, R = np.atleast_2d(H), np.atleast_2d(R)
        nu = z - H @ self.x
        S = H @ self.P @ H.T + R
        K = np.linalg.solve(S, H @ self.P).T  # P Hᵀ S⁻¹ (S and P symmetric)
        self.x = self.x + K @ nu
        A = np.eye(self.x.size) - K @ H
        self.P = A @ self.P @ A.T + K @ R @ K.T
        self.P = 0.5 * (self.P + self.P.T)
        return nu, S


def constant_velocity(dt: float, sigma_a: float, dim: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of the discrete white-noise-acceleration model, state (p, v) in `dim` dimensions.

    σ_a (m/s²) is the standard deviation of the acceleration held constant over each step.
    """
    if not dt >= 0.0:
        raise ValueError(f"dt must be non-negative, got {dt}")
    I = np.eye(dim)
    F = np.block([[I, dt * I], [np.zeros((dim, dim)), I]])
    g = np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
    return F, sigma_a**2 * np.kron(g, I)


def information_fusion(means, covariances) -> tuple[np.ndarray, np.ndarray]:
    """The information-weighted mean of independent Gaussian estimates and its covariance:
    P = (Σ P_i⁻¹)⁻¹, x = P Σ P_i⁻¹ x_i — what one Kalman update per estimate must give."""
    information = sum(np.linalg.inv(P) for P in covariances)
    P = np.linalg.inv(information)
    return P @ sum(np.linalg.solve(Pi, xi) for xi, Pi in zip(means, covariances, strict=True)), P


def nees(error: np.ndarray, P: np.ndarray) -> float:
    """εᵀ P⁻¹ ε of an estimation error ε against the estimator's own covariance P."""
    error = np.asarray(error, dtype=float)
    return float(error @ np.linalg.solve(np.asarray(P, dtype=float), error))


def _lower_regularized_gamma(a: float, x: float) -> float:
    """P(a, x) = γ(a, x)/Γ(a): the series for x < a + 1, else 1 − the continued fraction
    (Numerical Recipes §6.2), to ~1e-14."""
    if x <= 0.0:
        return 0.0
    log_prefactor = a * math.log(x) - x - math.lgamma(a)
    if x < a + 1.0:
        term = total = 1.0 / a
        ap = a
        for _ in range(10_000):
            ap += 1.0
            term *= x / ap
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return total * math.exp(log_prefactor)
    tiny = 1e-300
    b = x + 1.0 - a
    c, d = 1.0 / tiny, 1.0 / b
    h = d
    for i in range(1, 10_000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return 1.0 - math.exp(log_prefactor) * h


def chi2_cdf(x: float, dof: float) -> float:
    """The χ²(dof) distribution function at x."""
    return _lower_regularized_gamma(0.5 * dof, 0.5 * x)


def chi2_quantile(p: float, dof: float) -> float:
    """x with chi2_cdf(x, dof) = p (0 < p < 1), by bisection to 1e-12 relative."""
    if not 0.0 < p < 1.0 or not dof > 0:
        raise ValueError(f"need 0 < p < 1 and dof > 0, got p={p}, dof={dof}")
    lo, hi = 0.0, max(1.0, dof)
    while chi2_cdf(hi, dof) < p:
        hi *= 2.0
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chi2_cdf(mid, dof) < p else (lo, mid)
    return 0.5 * (lo + hi)


def nees_bounds(dof: int, runs: int = 1, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided `confidence` region of the mean of `runs` independent NEES values of dimension
    `dof`: [χ²_{(1−c)/2}(runs·dof), χ²_{(1+c)/2}(runs·dof)] / runs."""
    n = runs * dof
    tail = 0.5 * (1.0 - confidence)
    return chi2_quantile(tail, n) / runs, chi2_quantile(1.0 - tail, n) / runs
