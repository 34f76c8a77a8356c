"""Sensor fusion of eyes and hands (the paper's Sec. VII): a linear Kalman filter whose measurement
covariances are the conditioning ellipsoids of Eqs. 1 and 3, with NEES and χ² consistency bounds."""

from dexter_drake.estimation.kalman import (
    KalmanFilter,
    chi2_cdf,
    chi2_quantile,
    constant_velocity,
    information_fusion,
    nees,
    nees_bounds,
)

__all__ = [
    "KalmanFilter",
    "chi2_cdf",
    "chi2_quantile",
    "constant_velocity",
    "information_fusion",
    "nees",
    "nees_bounds",
]
