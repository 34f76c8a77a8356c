"""Fig. 2: the 2-D localizability field of Dexter's stereo pair with error ellipses (Sec. III-B).

"The Relative Localizability Scalar Field ... Examples of the localizability ellipsoid at several
positions marked by crosshairs are overlaid onto the field." The field is the MoL as docs/design.md
reads it, MoL = sqrt(det(Gᵀ G)) with G = ∂γ/∂r (conditioning.localizability_2d), white where
localization is precise; it is reported relative to its largest value on the grid ("relative").
The ellipses are those of J_v J_vᵀ, J_v = G⁺ (conditioning.localization_covariance_2d): the
Cartesian error covariance for unit bearing noise. As in the paper they show shape, and here also
relative size (`semi_axes_m` per unit angle; the figure scales all of them by one factor).

Coordinates: the head's pan plane, x lateral (right), z forward, cameras at (±b/2, 0).
"""

from __future__ import annotations

import numpy as np

from dexter_drake.control.fields.localizability import localizability_2d, localization_covariance_2d

BASELINE_M = 0.24  # models/sdf/head.sdf
ELLIPSE_POINTS = ((0.0, 0.5), (0.0, 1.0), (0.0, 1.5), (-0.5, 0.6), (0.5, 0.6), (-0.8, 1.2),
                  (0.8, 1.2), (-0.3, 0.25), (0.3, 0.25))


def fig2(baseline_m: float = BASELINE_M, x_range=(-1.0, 1.0), z_range=(0.05, 1.8),
         resolution: int = 161, points=ELLIPSE_POINTS) -> dict:
    """Plain data of Fig. 2: {"cameras", "x", "z", "mol_relative" (z rows × x columns), "ellipses"}."""
    cameras = np.array([[-baseline_m / 2, 0.0], [baseline_m / 2, 0.0]])
    x = np.linspace(*x_range, resolution)
    z = np.linspace(*z_range, resolution)
    mol = np.array([[localizability_2d(np.array([xi, zi]), cameras) for xi in x] for zi in z])
    ellipses = []
    for p in points:
        covariance = localization_covariance_2d(np.array(p, dtype=float), cameras)
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        major = eigenvectors[:, 1]
        ellipses.append({
            "center_m": [float(v) for v in p],
            "semi_axes_m": [float(np.sqrt(eigenvalues[1])), float(np.sqrt(eigenvalues[0]))],
            "major_axis_angle_rad": float(np.arctan2(major[1], major[0])),
            "mol": float(localizability_2d(np.array(p, dtype=float), cameras)),
        })
    return {
        "baseline_m": baseline_m,
        "cameras": cameras.tolist(),
        "x": x.tolist(),
        "z": z.tolist(),
        "mol_relative": (mol / mol.max()).tolist(),
        "ellipses": ellipses,
    }
