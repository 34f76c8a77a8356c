"""Conditioning measures and their gradients (Hart & Grupen, Sec. III and V), pure numpy.

κ(A) of Eq. 1 and its gradient serve every measure here: manipulability (Eq. 2, 4), localizability
(Eq. 3, 5; our reading in docs/design.md) and the range-of-motion field (Eqs. 6-8).

Gradient conventions: a derivative tensor dA of an m × k matrix A(x) has shape (n, m, k) with
dA[i] = ∂A/∂x_i. Every ``*_gradient`` returns the gradient of the measure itself (ascent direction
for κ_m and the MoL; the ROM field c_rom is *descended*, see :func:`rom_gradient`).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from dexter_drake.control._numba import njit

# kappa_weight uses the Cholesky factor of A Aᵀ (fast) only below this bound on its condition
# number; the relative error of W is then ≲ 1e-8. Beyond it, the SVD form is used.
_FAST_PATH_COND = 1e8


def kappa(A: np.ndarray) -> float:
    """Conditioning κ(A) = sqrt(det(A Aᵀ)) of an m × k matrix (Eq. 1).

    Computed as the product of the singular values, so it is exact for well-conditioned A and
    exactly 0.0 (never NaN) for a numerically rank-deficient A — a singular value below
    max(m, k)·ε·σ_max — and for a tall A (m > k), where A Aᵀ is singular.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    m, k = A.shape
    if m > k:
        return 0.0
    s = np.linalg.svd(A, compute_uv=False)
    if s[-1] <= max(m, k) * np.finfo(float).eps * s[0]:
        return 0.0
    return float(np.prod(s))


def ellipsoid(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Conditioning ellipsoid of y = A x for ‖x‖ ≤ 1 (Fig. 1).

    Returns (semi_axes, directions): semi_axes (m,) are the singular values of A in descending order
    (zero-padded when A is tall), directions (m × m) holds the unit axis of each in its columns
    (the left singular vectors, equivalently the eigenvectors of A Aᵀ).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    U, s, _ = np.linalg.svd(A, full_matrices=True)
    semi_axes = np.zeros(A.shape[0])
    semi_axes[: s.size] = s
    return semi_axes, U


def kappa_gradient(A: np.ndarray, dA: np.ndarray) -> np.ndarray:
    """Gradient of κ(A(x)) = sqrt(det(A Aᵀ)) (Eq. 1) given dA[i] = ∂A/∂x_i, shape (n, m, k).

    ∂κ/∂x_i = ½κ·trace((A Aᵀ)⁻¹ ∂(A Aᵀ)/∂x_i) = κ·trace((A Aᵀ)⁻¹ A ∂Aᵀ/∂x_i)
            = Σ_ab W_ab (∂A/∂x_i)_ab,   W = κ (A Aᵀ)⁻¹ A   (see :func:`kappa_weight`).

    Where A loses rank κ is not differentiable (it behaves like |σ_min|): the value returned there
    is the derivative of Π σ_l along the singular vectors the SVD picks (not unique there) — one
    finite element of the generalized gradient, and zero when two or more σ vanish. A tall A
    (m > k) has κ ≡ 0 and a zero gradient.
    """
    A = np.asarray(A, dtype=float)
    dA = np.asarray(dA, dtype=float)
    n = dA.shape[0]
    if A.shape[0] > A.shape[1]:
        return np.zeros(n)
    return dA.reshape(n, A.size) @ kappa_weight(A).ravel()


def kappa_weight(A: np.ndarray) -> np.ndarray:
    """W = ∂κ/∂A = κ (A Aᵀ)⁻¹ A (m × k, m ≤ k), the weights of :func:`kappa_gradient`.

    With the SVD A = U diag(σ) Vᵀ, W = U diag(Π_{j≠l} σ_j) Vᵀ, which stays finite at rank-deficient
    A; this form is used whenever the Cholesky form W = κ L⁻ᵀ L⁻¹ A (M = A Aᵀ = L Lᵀ, κ = Π L_ii;
    one compiled call, :func:`_kappa_weight_kernel`) is not certified accurate.
    """
    A = np.asarray(A, dtype=float)
    # trace(M)·trace(M⁻¹) ≥ cond(M) for SPD M = A Aᵀ: below the bound the Cholesky form (a compiled
    # kernel) is accurate to ~1e-8.
    W = np.empty(A.shape)
    if _kappa_weight_kernel(A, _FAST_PATH_COND, W) >= 0.0:
        return W
    U, s, Vh = np.linalg.svd(A, full_matrices=False)
    return (U * _products_of_others(s)) @ Vh


def _products_of_others(s: np.ndarray) -> np.ndarray:
    """c_l = Π_{j≠l} s_j without dividing, so it stays finite when some s_j = 0."""
    return np.where(np.eye(s.size, dtype=bool), 1.0, s).prod(axis=1)


# --- Measure of manipulability (Sec. III-A, V-A) -------------------------------------------------


def manipulability(J: np.ndarray) -> float:
    """Yoshikawa's measure of manipulability κ_m = sqrt(det(J Jᵀ)) of a 6 × n Jacobian (Eq. 2)."""
    return kappa(J)


def manipulability_gradient(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """∂κ_m/∂q (n,), the gradient that φ_kc ascends; p_kc of Eq. 4 is its negative.

    H is the kinematic Hessian, shape (n, 6, n), H[i] = ∂J/∂q_i, i.e. H[i, a, j] = ∂J_aj/∂q_i
    (see :func:`revolute_chain_hessian`). ∂κ_m/∂q_i = κ_m·trace((J Jᵀ)⁻¹ J H[i]ᵀ), evaluated by
    :func:`kappa_gradient` (finite at singular J).
    """
    return kappa_gradient(J, H)


def manipulability_gradient_from_jacobian(J: np.ndarray) -> np.ndarray:
    """∂κ_m/∂q (n,) of a revolute chain from its 6 × n Jacobian J = [ω; v] alone, in O(n).

    Equal to ``manipulability_gradient(J, revolute_chain_hessian(J))`` (same conventions: world-
    frame J, columns root to tip, zero columns for joints outside the chain) without building the
    n × 6 × n Hessian. With W = κ_m (J Jᵀ)⁻¹ J = [A; B] and the Hessian's two cases,

        ∂κ_m/∂q_i = Σ_j W_j · ∂J_j/∂q_i
                  = ω_i · Σ_{j≥i} (ω_j × A_j + v_j × B_j) + v_i · Σ_{j<i} (B_j × ω_j),

    by a·(b × c) = b·(c × a): three column-wise cross products, then suffix/prefix sums.
    See :func:`manipulability_and_gradient` for the cost.
    """
    return manipulability_and_gradient(J)[1]


def manipulability_and_gradient(J: np.ndarray) -> tuple[float, np.ndarray]:
    """(κ_m, ∂κ_m/∂q) of a revolute chain's 6 × n Jacobian J = [ω; v] (Eqs. 2, 4), in one pass.

    The formula is :func:`manipulability_gradient_from_jacobian`'s. A compiled kernel
    (numba, cached on disk) does the whole contraction in one call when J Jᵀ is well conditioned:
    the Cholesky factor L of J Jᵀ gives κ_m = Π L_ii = sqrt(det(J Jᵀ)) and W = κ_m L⁻ᵀ L⁻¹ J
    — about 1 µs where the numpy expression costs ~20 µs of per-call overhead on 6 × 7 arrays.
    Elsewhere (trace(J Jᵀ)·trace((J Jᵀ)⁻¹) ≥ 10⁸, or rank-deficient J) the SVD forms of
    :func:`kappa` and :func:`kappa_weight` are used, so the result stays finite at singularities.
    Pitfall: κ_m here comes from the Cholesky factor, so it can differ from :func:`manipulability`
    (a product of singular values) in the last bits.
    """
    if not (isinstance(J, np.ndarray) and J.dtype == np.float64 and J.ndim == 2):
        J = np.asarray(J, dtype=float)
    m, n = J.shape
    if m > n:
        return 0.0, np.zeros(n)
    if m == 6:  # a NaN or inf fails the kernel's pivot or conditioning test
        gradient = np.empty(n)
        value = _manipulability_gradient_kernel(J, _FAST_PATH_COND, gradient)
        if value >= 0.0:
            return value, gradient
    return kappa(J), _gradient_from_weight(J, kappa_weight(J))


def _gradient_from_weight(J: np.ndarray, W: np.ndarray) -> np.ndarray:
    """The suffix/prefix-sum contraction of :func:`manipulability_gradient_from_jacobian`, numpy."""
    n = J.shape[1]
    X = np.concatenate((J, W))[_CROSS_PICKS]  # (5, 9, n)
    P = (X[0] * X[1] - X[2] * X[3]).reshape(3, 3, n)  # ω × A, v × B, B × ω
    # R[g, :, i] = Σ_j P[g, :, j] K[g, j, i]: sums over j ≥ i (g = 0, 1) and over j < i (g = 2).
    R = P @ _chain_sums(n)
    return (R.reshape(9, n) * X[4]).sum(axis=0)  # X[4] = [ω; ω; v]


@njit("float64(float64[:, :], float64, float64[:, ::1])", cache=True)  # any layout of A
def _kappa_weight_kernel(A, max_cond, W):  # pragma: no cover - compiled
    """κ(A) of an m × k A (m ≤ k) into the return value and W = κ (A Aᵀ)⁻¹ A into `W`, through
    the Cholesky factor L of M = A Aᵀ: κ = Π L_ii, W = κ L⁻ᵀ L⁻¹ A. Returns −1 where M is not
    certified well conditioned — trace(M)·trace(M⁻¹) ≥ max_cond (an upper bound on cond(M)), or a
    non-positive pivot, which a NaN also fails: the caller then takes the SVD path."""
    m, k = A.shape
    L = np.zeros((m, m))  # Cholesky M = L Lᵀ, M formed column by column
    value = 1.0
    trace_M = 0.0
    for a in range(m):
        for b in range(a + 1):
            s = 0.0
            for j in range(k):
                s += A[a, j] * A[b, j]
            if a == b:
                trace_M += s
            for c in range(b):
                s -= L[a, c] * L[b, c]
            if a == b:
                if not s > 0.0:
                    return -1.0
                L[a, a] = np.sqrt(s)
                value *= L[a, a]
            else:
                L[a, b] = s / L[b, b]
    Li = np.zeros((m, m))  # L⁻¹, lower triangular; trace(M⁻¹) = ‖L⁻¹‖_F²
    trace_inv = 0.0
    for b in range(m):
        Li[b, b] = 1.0 / L[b, b]
        for a in range(b + 1, m):
            s = 0.0
            for c in range(b, a):
                s -= L[a, c] * Li[c, b]
            Li[a, b] = s / L[a, a]
        for a in range(b, m):
            trace_inv += Li[a, b] * Li[a, b]
    if not trace_M * trace_inv < max_cond:
        return -1.0
    Y = np.zeros((m, k))  # L⁻¹ A
    for a in range(m):
        for j in range(k):
            s = 0.0
            for c in range(a + 1):
                s += Li[a, c] * A[c, j]
            Y[a, j] = s
    for a in range(m):  # W = κ L⁻ᵀ Y
        for j in range(k):
            s = 0.0
            for c in range(a, m):
                s += Li[c, a] * Y[c, j]
            W[a, j] = value * s
    return value


@njit("float64(float64[:, :], float64, float64[::1])", cache=True)  # any layout of J
def _manipulability_gradient_kernel(J, max_cond, gradient):  # pragma: no cover - compiled
    """κ_m of a 6 × n J into the return value and ∂κ_m/∂q into `gradient` (the contraction of
    :func:`manipulability_gradient_from_jacobian` with :func:`_kappa_weight_kernel`'s W); −1 where
    that kernel declines."""
    n = J.shape[1]
    W = np.empty((6, n))  # [A; B]
    value = _kappa_weight_kernel(J, max_cond, W)
    if value < 0.0:
        return value
    outboard = np.zeros(3)  # Σ_{j≥i} ω_j × A_j + v_j × B_j, accumulated tip to root
    for i in range(n - 1, -1, -1):
        for k in range(3):
            k1, k2 = (k + 1) % 3, (k + 2) % 3
            outboard[k] += (J[k1, i] * W[k2, i] - J[k2, i] * W[k1, i]
                            + J[3 + k1, i] * W[3 + k2, i] - J[3 + k2, i] * W[3 + k1, i])
        gradient[i] = J[0, i] * outboard[0] + J[1, i] * outboard[1] + J[2, i] * outboard[2]
    inboard = np.zeros(3)  # Σ_{j<i} B_j × ω_j, accumulated root to tip
    for i in range(n):
        gradient[i] += J[3, i] * inboard[0] + J[4, i] * inboard[1] + J[5, i] * inboard[2]
        for k in range(3):
            k1, k2 = (k + 1) % 3, (k + 2) % 3
            inboard[k] += W[3 + k1, i] * J[k2, i] - W[3 + k2, i] * J[k1, i]
    return value


def _cross_picks() -> np.ndarray:
    """Row indices into [J; W] = [ω; v; A; B] (12 × n) for :func:`manipulability_gradient_from_jacobian`.

    (x × y)_k = x_{k+1} y_{k+2} − x_{k+2} y_{k+1}: picks [0] * [1] − [2] * [3] give the crosses
    ω × A, v × B, B × ω (9 rows); pick [4] is the factor [ω; ω; v] they are dotted with.
    """
    omega, v, A, B = 0, 3, 6, 9
    picks = np.empty((5, 9), dtype=int)
    for g, (x, y) in enumerate(((omega, A), (v, B), (B, omega))):
        for k in range(3):
            picks[:, 3 * g + k] = (x + (k + 1) % 3, y + (k + 2) % 3,
                                   x + (k + 2) % 3, y + (k + 1) % 3, (omega, omega, v)[g] + k)
    return picks


_CROSS_PICKS = _cross_picks()


@lru_cache(maxsize=16)
def _chain_sums(n: int) -> np.ndarray:
    """(3, n, n): K[g, j, i] = [j ≥ i] for g = 0, 1 (outboard sums) and [j < i] for g = 2."""
    outboard = np.tril(np.ones((n, n)))
    return np.stack((outboard, outboard, 1.0 - outboard))


# vec(S(ω)) = _SKEW @ ω, with S(ω) the 3 × 3 cross-product matrix: S(ω)_ab = −ε_abc ω_c.
_SKEW = np.zeros((3, 3, 3))
_SKEW[1, 2, 0] = _SKEW[2, 0, 1] = _SKEW[0, 1, 2] = -1.0
_SKEW[2, 1, 0] = _SKEW[0, 2, 1] = _SKEW[1, 0, 2] = 1.0
_SKEW = _SKEW.reshape(9, 3)


@lru_cache(maxsize=16)
def _triangle_masks(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(i ≤ j, i > j) masks shaped (n, 1, n) to broadcast over H's middle axis."""
    upper = np.triu(np.ones((n, n)))[:, None, :]
    return upper, 1.0 - upper


def revolute_chain_hessian(J: np.ndarray) -> np.ndarray:
    """Kinematic Hessian ∂J/∂q of a revolute chain from its 6 × n spatial Jacobian J = [ω; v].

    The geometric Hessian of Haviland & Corke, "Manipulator Differential Kinematics, Part II"
    (2022), in Drake's angular-first layout (re-derived here; the tests check it against central
    differences of Drake's Jacobian, the benchmark against AutoDiff). With column j of J being
    [ω_j; v_j] = [ω_j; ω_j × (p_P − o_j)] (unit axis ω_j of joint j, o_j a point on it):

        ∂J_j/∂q_i = [ω_i × ω_j ; ω_i × v_j]    for i ≤ j  (joint i moves axis j and point P),
        ∂J_j/∂q_i = [0         ; ω_j × v_i]    for i > j  (joint i moves only P, at rate v_i).

    Returns H of shape (n, 6, n) with H[i] = ∂J/∂q_i, in the units of J per radian (the angular
    rows in 1/rad, the linear rows in m/rad²; per metre for prismatic joints). Pitfall: valid
    only if the columns are in root-to-tip order along one chain to P and the measured-in
    frame A does not move with these joints; ``ChainKinematics`` checks both. Vectorized: ~10 µs for n = 7.
    """
    n = J.shape[1]
    S = (_SKEW @ J[:3]).T.reshape(n, 3, 3)  # S[i] = [ω_i]×
    # T[i, :, j] = [ω_i × ω_j; ω_i × v_j] for every pair (i, j).
    T = np.matmul(S[:, None], J.reshape(2, 3, n)[None]).reshape(n, 6, n)
    upper, lower = _triangle_masks(n)
    H = T * upper
    H[:, 3:, :] += T[:, 3:, :].transpose(2, 1, 0) * lower  # [i, :, j] ← ω_j × v_i for i > j
    return H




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
    """G = ∂γ/∂p (K × 2): Cartesian → bearing angles, the inverse of Eq. 3's J_v."""
    return _bearing_derivatives_2d(p, camera_positions)[0]


def localizability_2d(p: np.ndarray, camera_positions: np.ndarray) -> float:
    """Measure of localizability in the pan plane, MoL = sqrt(det(Gᵀ G)) (Eq. 3, read as in docs/design.md).

    p = (x, z) is the feature, camera_positions (K × 2) the cameras (K = 2: MoL = |det G|). For
    two cameras a baseline b apart and a feature straight ahead at depth d,
    MoL = b d/(d² + b²/4)² ≈ b/d³ (see :func:`mol_2d_ahead`). Units rad²/m² for K = 2.
    """
    return kappa(bearing_jacobian_2d(p, camera_positions).T)


def localizability_2d_gradient(p: np.ndarray, camera_positions: np.ndarray) -> np.ndarray:
    """∂MoL/∂p (2,), exact, from the bearings' analytic second derivatives (ascent for φ_vc)."""
    G, dG = _bearing_derivatives_2d(p, camera_positions)
    return kappa_gradient(G.T, dG.transpose(0, 2, 1))


def localization_covariance_2d(
    p: np.ndarray, camera_positions: np.ndarray, angle_std: float = 1.0
) -> np.ndarray:
    """Cartesian error covariance σ_γ² J_v J_vᵀ, J_v = G⁺ (2 × 2; Fig. 2's ellipses).

    ``ellipsoid(angle_std * np.linalg.pinv(bearing_jacobian_2d(p, cams)))`` gives the ellipse's
    semi-axes and directions.
    """
    J_v = np.linalg.pinv(bearing_jacobian_2d(p, camera_positions))
    return angle_std**2 * (J_v @ J_v.T)


def mol_2d_ahead(depth: float, baseline: float) -> float:
    """2-D MoL of a feature straight ahead at `depth` (m) from cameras `baseline` (m) apart.

    Exactly b d/(d² + b²/4)², ≈ b/d³ for d ≫ b: the value Table I tabulates against depth.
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

    camera_poses is a sequence of (R_WC, p_WC) pairs in Drake's camera convention: +z forward
    (optical axis), +x right, +y down.
    """
    p_W = np.asarray(p_W, dtype=float)
    angles = []
    for R_WC, p_WC in camera_poses:
        x, y, z = np.asarray(R_WC, dtype=float).T @ (p_W - np.asarray(p_WC, dtype=float))
        angles += [np.arctan2(x, z), np.arctan2(y, z)]
    return np.array(angles)


def image_angle_jacobian(p_W: np.ndarray, camera_poses: Sequence) -> np.ndarray:
    """G = ∂(u_k, v_k)/∂p_W (2K × 3), the inverse of Eq. 3's oculomotor Jacobian J_v."""
    return _image_angle_derivatives_3d(p_W, camera_poses, hessian=False)[0]


def localizability_3d(p_W: np.ndarray, camera_poses: Sequence) -> float:
    """Measure of localizability MoL = sqrt(det(Gᵀ G)) for a stereo head (Eq. 3, read as in docs/design.md).

    G = ∂(u_L, v_L, u_R, v_R)/∂p_W is 4 × 3 for two cameras; see :func:`image_angles`. Like the 2-D
    measure it falls with the feature's depth (roughly as b/d⁴ for baseline b, depth d).
    """
    return kappa(image_angle_jacobian(p_W, camera_poses).T)


def localizability_3d_gradient(p_W: np.ndarray, camera_poses: Sequence) -> np.ndarray:
    """∂MoL/∂p_W (3,), exact, from the image angles' analytic second derivatives."""
    return localizability_3d_and_gradient(p_W, camera_poses)[1]


def localizability_3d_and_gradient(p_W: np.ndarray, camera_poses: Sequence) -> tuple[float, np.ndarray]:
    """(MoL, ∂MoL/∂p_W) of :func:`localizability_3d` and :func:`localizability_3d_gradient`
    (Eqs. 3, 5) from one evaluation of G and its derivatives (φ_vc's every tick)."""
    G, dG = _image_angle_derivatives_3d(p_W, camera_poses)
    return kappa(G.T), kappa_gradient(G.T, dG.transpose(0, 2, 1))


def localization_covariance_3d(
    p_W: np.ndarray, camera_poses: Sequence, angle_std: float = 1.0
) -> np.ndarray:
    """Cartesian error covariance σ² J_v J_vᵀ of stereo triangulation, J_v = G⁺ (3 × 3)."""
    J_v = np.linalg.pinv(image_angle_jacobian(p_W, camera_poses))
    return angle_std**2 * (J_v @ J_v.T)


# --- Range-of-motion field (Sec. V-C) -------------------------------------------------------------


def rom_constants(q_min, q_max) -> tuple[np.ndarray, np.ndarray]:
    """(q̄, π/(q_max − q_min)): the centre of each range and dr_i/dq_i (Eq. 7), both in rad (or m).

    A joint with an infinite limit (a continuous revolute joint, an unbounded prismatic one) has no
    centre: it gets q̄ = 0 and scale 0, so r_i ≡ 0 — it is treated as centred everywhere, with zero
    gradient and no term in c_rom (`rom_field`). Finite limits give the values of Eq. 7 unchanged.
    """
    q_min, q_max = np.asarray(q_min, dtype=float), np.asarray(q_max, dtype=float)
    bounded = np.isfinite(q_min) & np.isfinite(q_max)
    if bounded.all():
        return 0.5 * (q_max + q_min), np.pi / (q_max - q_min)
    lo, hi = np.where(bounded, q_min, 0.0), np.where(bounded, q_max, 1.0)
    return np.where(bounded, 0.5 * (hi + lo), 0.0), np.where(bounded, np.pi / (hi - lo), 0.0)


def rom_field(q: np.ndarray, centre: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """(dc_rom/dq, c_rom) at q from `rom_constants` (Eqs. 6–8): one phase r(q) for both, the
    values of `rom_gradient` and `rom_potential` bit for bit (a controller's every tick).

    Only bounded joints (scale ≠ 0) are weighed: an unbounded joint's gradient is 0 and its cosine
    is left out of the sum, so c_rom's minimum is −(number of bounded joints)."""
    r = (q - centre) * scale
    cosines = np.cos(r)
    if not scale.all():
        cosines = cosines[scale != 0]
    return scale * np.sin(r), float(-np.sum(cosines))


def rom_potential(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> float:
    """c_rom(q) = −Σ_i cos(π (q_i − q̄_i)/(q_max,i − q_min,i)) (Eqs. 6-7) over the bounded joints,
    minimal (−their number) at q̄; a joint with an infinite limit has no term (`rom_constants`).

    q̄ = (q_max + q_min)/2 — the range's centre, as the text says; Eq. 7 misprints a difference.
    """
    centre, scale = rom_constants(q_min, q_max)
    return rom_field(np.asarray(q, dtype=float), centre, scale)[1]


def rom_gradient(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    """dc_rom/dq (n,): π/(q_max − q_min) · sin(r(q)), 0 for a joint with an infinite limit.

    Eq. 8's potential is p_rom = −dc_rom/dq; φ_rom follows p_rom, i.e. *descends* c_rom, toward
    the centre of each bounded joint's range.
    """
    centre, scale = rom_constants(q_min, q_max)
    return rom_field(np.asarray(q, dtype=float), centre, scale)[0]
