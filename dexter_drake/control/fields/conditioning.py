"""Conditioning measures and their gradients (Hart & Grupen, Sec. III and V), pure numpy.

κ(A) of Eq. 1 and its gradient serve every measure here: manipulability (Eq. 2, 4), localizability
(Eq. 3, 5; our reading in docs/design.md) and the range-of-motion field (Eqs. 6-8).

Gradient conventions: a derivative tensor dA of an m × k matrix A(x) has shape (n, m, k) with
dA[i] = ∂A/∂x_i. Every ``*_gradient`` returns the gradient of the measure itself (ascent direction
for κ_m and the MoL; the ROM field c_rom is *descended*, see :func:`rom_gradient`).
"""

from __future__ import annotations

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

    Args:
        A: The m × k matrix (a 1-D array is read as one row).

    Returns:
        κ(A) ≥ 0, in the units of A to the power m.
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

    Args:
        A: The m × k matrix mapping x to y.

    Returns:
        (semi_axes, directions): semi_axes (m,) are the singular values of A in descending order
        (zero-padded when A is tall), directions (m × m) holds the unit axis of each in its columns
        (the left singular vectors, equivalently the eigenvectors of A Aᵀ).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    U, s, _ = np.linalg.svd(A, full_matrices=True)
    semi_axes = np.zeros(A.shape[0])
    semi_axes[: s.size] = s
    return semi_axes, U


def kappa_gradient(A: np.ndarray, dA: np.ndarray) -> np.ndarray:
    """Gradient of κ(A(x)) = sqrt(det(A Aᵀ)) (Eq. 1) given dA[i] = ∂A/∂x_i.

    ∂κ/∂x_i = ½κ·trace((A Aᵀ)⁻¹ ∂(A Aᵀ)/∂x_i) = κ·trace((A Aᵀ)⁻¹ A ∂Aᵀ/∂x_i)
            = Σ_ab W_ab (∂A/∂x_i)_ab,   W = κ (A Aᵀ)⁻¹ A   (see :func:`kappa_weight`).

    Where A loses rank κ is not differentiable (it behaves like |σ_min|): the value returned there
    is the derivative of Π σ_l along the singular vectors the SVD picks (not unique there) — one
    finite element of the generalized gradient, and zero when two or more σ vanish. A tall A
    (m > k) has κ ≡ 0 and a zero gradient.

    Args:
        A: The m × k matrix at x.
        dA: Its derivative tensor, shape (n, m, k), dA[i] = ∂A/∂x_i.

    Returns:
        ∂κ/∂x, shape (n,).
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
    one compiled call, `_kappa_weight_kernel`) is not certified accurate.

    Args:
        A: The m × k matrix, m ≤ k.

    Returns:
        W, shape (m, k), so that dκ = Σ_ab W_ab dA_ab.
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
