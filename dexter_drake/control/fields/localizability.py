"""The measure of localizability κ_l, the MoL (Eq. 3, 5; our reading in docs/design.md), its
gradient and the stereo localization covariance, pure numpy."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dexter_drake.control.fields.conditioning import kappa, kappa_gradient

# --- Measure of localizability (Sec. III-B, V-B) -------------------------------------------------
#
# Reading (docs/design.md): the MoL is the conditioning of the inverse map G = ∂γ/∂r (Cartesian
# feature position → oculomotor angles), MoL = sqrt(det(Gᵀ G)) = κ(Gᵀ), which equals
# 1/sqrt(det(J_v J_vᵀ)) of Eq. 3 when J_v = G⁻¹ is square. It rises as the feature comes closer,
# as Table I and Fig. 6 report, and φ_vc ascends it.


def _atan2_derivatives(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and second derivatives of γ = atan2(a, b) w.r.t. (a, b), broadcast over inputs.

    ∇γ = (b, −a)/ρ²,  ∇²γ = [[−2ab, a² − b²], [a² − b², 2ab]]/ρ⁴,  ρ² = a² + b².
    Returns gradient (..., 2) and Hessian (..., 2, 2).
    """
    rho2 = a * a + b * b
    grad = np.stack((b, -a), axis=-1) / rho2[..., None]
    off = (a * a - b * b) / rho2**2
    diag = 2.0 * a * b / rho2**2
    hess = np.stack((np.stack((-diag, off), -1), np.stack((off, diag), -1)), -2)
    return grad, hess




def _bearing_derivatives_2d(p, camera_positions) -> tuple[np.ndarray, np.ndarray]:
    """G = ∂γ/∂p (K × 2) and dG (2, K, 2), dG[j] = ∂G/∂p_j."""
    d = np.asarray(p, dtype=float) - np.asarray(camera_positions, dtype=float)
    G, hess = _atan2_derivatives(d[:, 0], d[:, 1])
    return G, hess.transpose(1, 0, 2)


def bearing_jacobian_2d(p: np.ndarray, camera_positions: np.ndarray) -> np.ndarray:
    """G = ∂γ/∂p (K × 2): Cartesian → bearing angles, the inverse of Eq. 3's J_v.

    Args:
        p: The feature's position (x, z) in the pan plane, m.
        camera_positions: The K cameras' positions (K × 2) in the pan plane, m.

    Returns:
        G, shape (K, 2), rad/m.
    """
    return _bearing_derivatives_2d(p, camera_positions)[0]


def localizability_2d(p: np.ndarray, camera_positions: np.ndarray) -> float:
    """Measure of localizability in the pan plane, MoL = sqrt(det(Gᵀ G)) (Eq. 3, read as in docs/design.md).

    For two cameras a baseline b apart and a feature straight ahead at depth d,
    MoL = b d/(d² + b²/4)² ≈ b/d³ (see :func:`mol_2d_ahead`).

    Args:
        p: The feature's position (x, z) in the pan plane, m.
        camera_positions: The K cameras' positions (K × 2) in the pan plane, m. For K = 2, MoL = |det G|.

    Returns:
        The MoL, rad²/m² for K = 2.
    """
    return kappa(bearing_jacobian_2d(p, camera_positions).T)


def localizability_2d_gradient(p: np.ndarray, camera_positions: np.ndarray) -> np.ndarray:
    """∂MoL/∂p (2,), exact, from the bearings' analytic second derivatives (ascent for φ_vc).

    Args:
        p: The feature's position (x, z) in the pan plane, m.
        camera_positions: The K cameras' positions (K × 2) in the pan plane, m.

    Returns:
        ∂MoL/∂p, shape (2,).
    """
    G, dG = _bearing_derivatives_2d(p, camera_positions)
    return kappa_gradient(G.T, dG.transpose(0, 2, 1))


def localization_covariance_2d(
    p: np.ndarray, camera_positions: np.ndarray, angle_std: float = 1.0
) -> np.ndarray:
    """Cartesian error covariance σ_γ² J_v J_vᵀ, J_v = G⁺ (2 × 2; Fig. 2's ellipses).

    ``ellipsoid(angle_std * np.linalg.pinv(bearing_jacobian_2d(p, cams)))`` gives the ellipse's
    semi-axes and directions.

    Args:
        p: The feature's position (x, z) in the pan plane, m.
        camera_positions: The K cameras' positions (K × 2) in the pan plane, m.
        angle_std: σ_γ, the standard deviation of each bearing angle, rad.

    Returns:
        The covariance, shape (2, 2), m².
    """
    J_v = np.linalg.pinv(bearing_jacobian_2d(p, camera_positions))
    return angle_std**2 * (J_v @ J_v.T)


def mol_2d_ahead(depth: float, baseline: float) -> float:
    """2-D MoL of a feature straight ahead at `depth` from cameras `baseline` apart.

    Exactly b d/(d² + b²/4)², ≈ b/d³ for d ≫ b: the value Table I tabulates against depth.

    Args:
        depth: d, the feature's distance ahead of the cameras' midpoint, m.
        baseline: b, the distance between the cameras, m.

    Returns:
        The MoL, rad²/m².
    """
    d, b = float(depth), float(baseline)
    return b * d / (d * d + b * b / 4.0) ** 2


def _image_angle_derivatives_3d(p_W, camera_poses,
                                hessian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """G = ∂(u, v)/∂p_W (2K × 3) and dG (3, 2K, 3), dG[j] = ∂G/∂p_W,j (None unless `hessian`)."""
    p_W = np.asarray(p_W, dtype=float)
    G_rows, dG_rows = [], []
    for R_WC, p_WC in camera_poses:
        R_WC = np.asarray(R_WC, dtype=float)
        x, y, z = R_WC.T @ (p_W - np.asarray(p_WC, dtype=float))  # p_CF expressed in C
        g, h = _atan2_derivatives(np.array([x, y]), np.array([z, z]))
        for row, axis in enumerate((0, 1)):  # u uses (x, z), v uses (y, z)
            idx = [axis, 2]
            grad_C = np.zeros(3)
            grad_C[idx] = g[row]
            G_rows.append(R_WC @ grad_C)
            if hessian:
                hess_C = np.zeros((3, 3))
                hess_C[np.ix_(idx, idx)] = h[row]
                dG_rows.append(R_WC @ hess_C @ R_WC.T)
    if not hessian:
        return np.array(G_rows), None
    return np.array(G_rows), np.array(dG_rows).transpose(1, 0, 2)


def image_angles(p_W: np.ndarray, camera_poses: Sequence) -> np.ndarray:
    """(u_1, v_1, u_2, v_2, …): u = atan2(x_C, z_C), v = atan2(y_C, z_C) of p_W in each camera.

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.

    Returns:
        The image angles, shape (2K,), rad.
    """
    p_W = np.asarray(p_W, dtype=float)
    angles = []
    for R_WC, p_WC in camera_poses:
        x, y, z = np.asarray(R_WC, dtype=float).T @ (p_W - np.asarray(p_WC, dtype=float))
        angles += [np.arctan2(x, z), np.arctan2(y, z)]
    return np.array(angles)


def image_angle_jacobian(p_W: np.ndarray, camera_poses: Sequence) -> np.ndarray:
    """G = ∂(u_k, v_k)/∂p_W (2K × 3), the inverse of Eq. 3's oculomotor Jacobian J_v.

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.

    Returns:
        G, shape (2K, 3), rad/m.
    """
    return _image_angle_derivatives_3d(p_W, camera_poses, hessian=False)[0]


def localizability_3d(p_W: np.ndarray, camera_poses: Sequence) -> float:
    """Measure of localizability MoL = sqrt(det(Gᵀ G)) for a stereo head (Eq. 3, read as in docs/design.md).

    G = ∂(u_L, v_L, u_R, v_R)/∂p_W is 4 × 3 for two cameras; see :func:`image_angles`. Like the 2-D
    measure it falls with the feature's depth (roughly as b/d⁴ for baseline b, depth d).

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.

    Returns:
        The MoL, rad³/m³ for two cameras.
    """
    return kappa(image_angle_jacobian(p_W, camera_poses).T)


def localizability_3d_gradient(p_W: np.ndarray, camera_poses: Sequence) -> np.ndarray:
    """∂MoL/∂p_W (3,), exact, from the image angles' analytic second derivatives.

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.

    Returns:
        ∂MoL/∂p_W, shape (3,), expressed in W.
    """
    return localizability_3d_and_gradient(p_W, camera_poses)[1]


def localizability_3d_and_gradient(p_W: np.ndarray, camera_poses: Sequence) -> tuple[float, np.ndarray]:
    """(MoL, ∂MoL/∂p_W) of :func:`localizability_3d` and :func:`localizability_3d_gradient` (Eqs. 3, 5).

    From one evaluation of G and its derivatives (φ_vc's every tick).

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.

    Returns:
        (MoL, gradient): the MoL and ∂MoL/∂p_W, shape (3,), expressed in W.
    """
    G, dG = _image_angle_derivatives_3d(p_W, camera_poses)
    return kappa(G.T), kappa_gradient(G.T, dG.transpose(0, 2, 1))


def localization_covariance_3d(
    p_W: np.ndarray, camera_poses: Sequence, angle_std: float = 1.0
) -> np.ndarray:
    """Cartesian error covariance σ² J_v J_vᵀ of stereo triangulation, J_v = G⁺ (3 × 3).

    Args:
        p_W: The feature's position in the world frame W (3,), m.
        camera_poses: A sequence of (R_WC, p_WC) pairs, each camera's rotation (3 × 3) and
            position (3,, m) in the world frame W, Drake's camera convention: +z forward (optical
            axis), +x right, +y down.
        angle_std: σ, the standard deviation of each image angle, rad.

    Returns:
        The covariance in W, shape (3, 3), m².
    """
    J_v = np.linalg.pinv(image_angle_jacobian(p_W, camera_poses))
    return angle_std**2 * (J_v @ J_v.T)
