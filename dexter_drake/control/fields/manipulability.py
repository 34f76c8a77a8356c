"""Yoshikawa's measure of manipulability κ_m (Eq. 2) and its exact gradient (Eq. 4), pure numpy
(and a compiled kernel)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from dexter_drake.control._numba import njit
from dexter_drake.control.fields.conditioning import (
    _FAST_PATH_COND,
    _kappa_weight_kernel,
    kappa,
    kappa_gradient,
    kappa_weight,
)

# --- Measure of manipulability (Sec. III-A, V-A) -------------------------------------------------


def manipulability(J: np.ndarray) -> float:
    """Yoshikawa's measure of manipulability κ_m = sqrt(det(J Jᵀ)) of a 6 × n Jacobian (Eq. 2).

    Args:
        J: The 6 × n spatial Jacobian (any m × n matrix is accepted; see :func:`kappa`).

    Returns:
        κ_m ≥ 0; 0.0 at a singularity or when m > n.
    """
    return kappa(J)


def manipulability_gradient(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """∂κ_m/∂q (n,), the gradient that φ_kc ascends; p_kc of Eq. 4 is its negative.

    ∂κ_m/∂q_i = κ_m·trace((J Jᵀ)⁻¹ J H[i]ᵀ), evaluated by :func:`kappa_gradient` (finite at
    singular J).

    Args:
        J: The 6 × n spatial Jacobian.
        H: The kinematic Hessian, shape (n, 6, n), H[i] = ∂J/∂q_i, i.e. H[i, a, j] = ∂J_aj/∂q_i
            (see :func:`revolute_chain_hessian`).

    Returns:
        ∂κ_m/∂q, shape (n,), per rad.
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

    Args:
        J: The 6 × n spatial Jacobian [ω; v] of a revolute chain, expressed in the world frame,
            columns root to tip.

    Returns:
        ∂κ_m/∂q, shape (n,), per rad.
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

    Args:
        J: The 6 × n spatial Jacobian [ω; v] of a revolute chain, expressed in the world frame,
            columns root to tip.

    Returns:
        (κ_m, gradient): κ_m ≥ 0 and ∂κ_m/∂q, shape (n,); (0.0, zeros) when J has more rows
        than columns.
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
