"""The compiled fast path of `prioritized_solve` (numba, cached on disk where it can be, see
control/_numba.py): one call per solve.

Same recursion as `dexter_drake.control.composers.prioritized` (Siciliano & Slotine's
augmented-Jacobian nullspace, kept as an orthonormal basis Z), the same normalisation by powers of
two, damping, rank threshold and priority-respecting saturation. A one-row level (a potential
field) is solved in closed form exactly as there. A level of m > 1 rows is solved through the
Householder QR of (J_k Z)ᵀ = Q R instead of an SVD: when R is certified well conditioned —
1/‖R⁻¹‖_F ≤ σ_min, so every singular value is above both the rank threshold and the damping
threshold — the damped inverse of the SVD formula is the exact pseudoinverse,

    Δ_k = Z Q₁ R⁻ᵀ r_k,    Z ← Z Q₂    (Q = [Q₁ Q₂], Q₁ the first m columns),

the same vector and the same nullspace as the SVD gives, in a few thousand flops. Where the
certificate fails (a level near singular or rank-deficient, more rows than free directions), and
for a level with an error-scaled damping (λ_k > 0), the level is solved through the one-sided
Jacobi SVD of (J_k Z)ᵀ (Hestenes; accurate to rounding for the small singular values too), with
the SVD path's damped gains and rank threshold. Only a scale beyond the ordinary float range (or
a Jacobi sweep that does not converge) makes the kernel decline; the numpy implementation, with
its SVD, then solves the whole stack. The two agree to rounding (tests/test_prioritized.py).
"""

from __future__ import annotations

import math

import numpy as np

from dexter_drake.control._numba import njit

# σ_min must clear the thresholds by this factor before the QR form stands in for the SVD's.
_MARGIN = 1.0 + 1e-6
_ROUNDING = 1e-12


@njit(cache=True)
def _matvec(A, x):  # pragma: no cover - compiled; numba's @ needs SciPy's BLAS
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        t = 0.0
        for j in range(A.shape[1]):
            t += A[i, j] * x[j]
        out[i] = t
    return out


@njit(cache=True)
def _matmul(A, B):  # pragma: no cover - compiled
    out = np.zeros((A.shape[0], B.shape[1]))
    for i in range(A.shape[0]):
        for c in range(A.shape[1]):
            a = A[i, c]
            for j in range(B.shape[1]):
                out[i, j] += a * B[c, j]
    return out



@njit(cache=True)
def _reflect_rows(X, V, beta, c, first, last):  # pragma: no cover - compiled
    """Rows first…last−1 of X times the reflection H = I − β w wᵀ, w = V[c:, c] on columns c…"""
    d = X.shape[1]
    for i in range(first, last):
        t = 0.0
        for j in range(c, d):
            t += X[i, j] * V[j, c]
        t *= beta
        for j in range(c, d):
            X[i, j] -= t * V[j, c]


@njit(cache=True)
def _jacobi_svd(A):  # pragma: no cover - compiled
    """(ok, U, s, W) with A = U diag(s) Wᵀ for A (m × d): U (m × m) orthogonal, W (d × m) with
    orthonormal columns where s > 0, s descending; one-sided Jacobi on the columns of Aᵀ."""
    m, d = A.shape
    B = A.T.copy()  # d × m; its columns are rotated until orthogonal: Aᵀ V = B
    V = np.eye(m)
    # A column below this (squared) norm counts as zero: far under any rank threshold, and more
    # columns than dimensions (m > d) leave such a column of rounding that never turns orthogonal.
    negligible = 1e-30 * max(np.sum(A * A), 1e-300)
    converged = False
    for _ in range(60):
        rotated = False
        for p in range(m - 1):
            for q in range(p + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(d):
                    alpha += B[i, p] * B[i, p]
                    beta += B[i, q] * B[i, q]
                    gamma += B[i, p] * B[i, q]
                if (gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta)
                        or min(alpha, beta) <= negligible):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                sn = c * t
                for i in range(d):
                    bp, bq = B[i, p], B[i, q]
                    B[i, p] = c * bp - sn * bq
                    B[i, q] = sn * bp + c * bq
                for i in range(m):
                    vp, vq = V[i, p], V[i, q]
                    V[i, p] = c * vp - sn * vq
                    V[i, q] = sn * vp + c * vq
        if not rotated:
            converged = True
            break
    s = np.zeros(m)
    for j in range(m):
        t = 0.0
        for i in range(d):
            t += B[i, j] * B[i, j]
        s[j] = math.sqrt(t)
    order = np.argsort(-s)
    U = np.zeros((m, m))
    W = np.zeros((d, m))
    s_sorted = np.zeros(m)
    for j in range(m):
        c = order[j]
        s_sorted[j] = s[c]
        for i in range(m):
            U[i, j] = V[i, c]
        if s[c] > 0.0:
            for i in range(d):
                W[i, j] = B[i, c] / s[c]
    return converged, U, s_sorted, W


@njit(cache=True)
def _householder(Bt, rows):  # pragma: no cover - compiled
    """Reflectors (V, beta) of the Householder QR of Btᵀ's first `rows` columns (Bt is rows × d,
    overwritten); ok is False where a column vanishes."""
    d = Bt.shape[1]
    V = np.zeros((d, rows))
    beta = np.zeros(rows)
    for c in range(rows):
        norm_x = 0.0
        for i in range(c, d):
            norm_x += Bt[c, i] * Bt[c, i]
        norm_x = math.sqrt(norm_x)
        if norm_x == 0.0:
            return False, V, beta
        alpha = -norm_x if Bt[c, c] >= 0.0 else norm_x
        ww = 0.0
        for i in range(c, d):
            V[i, c] = Bt[c, i]
        V[c, c] -= alpha
        for i in range(c, d):
            ww += V[i, c] * V[i, c]
        beta[c] = 2.0 / ww
        _reflect_rows(Bt, V, beta[c], c, c, rows)  # Btᵀ ← H_c Btᵀ
    return True, V, beta


@njit(cache=True)
def solve_kernel(J_all, e_all, offsets, dampings, rank_tol, v_limit,
                 has_limit, lm_dampings):  # pragma: no cover - compiled
    """(status, level, velocity, residuals, ranks, saturation) for tasks stacked row-wise.

    Level k is rows offsets[k]:offsets[k+1] of J_all and e_all; dampings (K,) its damping,
    lm_dampings (K,) its error-scaled damping λ_k; v_limit (n,) the joint limit when has_limit.
    status 0: solved; 1: declined (the caller solves with the SVD); 2: level `level` holds a NaN
    or inf.
    """
    n = J_all.shape[1]
    K = offsets.size - 1
    velocity = np.zeros(n)
    residuals = np.zeros(K)
    ranks = np.zeros(K, dtype=np.int64)
    # Normalise level k by 2^-a_k (max|J_k| < 1) and every error by a common 2^-b (|ê| ≤ 1).
    j_scale = np.zeros(K)
    e_scale = np.zeros(K)
    active = np.zeros(K, dtype=np.bool_)
    inv_eps2 = np.zeros(K)
    a_exp = np.zeros(K, dtype=np.int64)
    b = -(1 << 30)
    for k in range(K):
        j_max = 0.0
        e_max = 0.0
        for r in range(offsets[k], offsets[k + 1]):
            e_max = max(e_max, abs(e_all[r]))
            for j in range(n):
                j_max = max(j_max, abs(J_all[r, j]))
        finite = True
        for r in range(offsets[k], offsets[k + 1]):
            if not math.isfinite(e_all[r]):
                finite = False
            for j in range(n):
                if not math.isfinite(J_all[r, j]):
                    finite = False
        if not finite:
            return 2, k, velocity, residuals, ranks, 1.0
        a_exp[k] = math.frexp(j_max)[1]
        active[k] = j_max > 0.0
        if j_max > 0.0 and e_max > 0.0:
            b = max(b, math.frexp(e_max)[1] - a_exp[k])
        inv_eps2[k] = 1.0 / (dampings[k] * dampings[k]) if dampings[k] > 0.0 else np.inf
    if b == -(1 << 30) or abs(b) >= 1000:
        return 1, 0, velocity, residuals, ranks, 1.0
    for k in range(K):
        if abs(a_exp[k]) >= 1000:
            return 1, 0, velocity, residuals, ranks, 1.0
        j_scale[k] = math.ldexp(1.0, -a_exp[k])
        e_scale[k] = math.ldexp(1.0, -a_exp[k] - b)
    b_up = math.ldexp(1.0, b)
    b_down = math.ldexp(1.0, -b)
    Z = np.eye(n)
    d = n  # columns of Z in use
    dq = np.zeros(n)
    parts = np.zeros((K, n))
    used = np.zeros(K, dtype=np.bool_)
    for k in range(K):
        if not active[k] or d == 0:
            continue
        r0, r1 = offsets[k], offsets[k + 1]
        m = r1 - r0
        Jk = J_all[r0:r1] * j_scale[k]
        size = math.sqrt(np.sum(Jk * Jk))
        residual = e_all[r0:r1] * e_scale[k] - _matvec(Jk, dq)
        mu = 0.0  # λ‖e_k‖² relative to ‖J_k‖² (the SVD path's `_lm_term`)
        if lm_dampings[k] > 0.0:
            ee = 0.0
            for r in range(r0, r1):
                ee += (e_all[r] * j_scale[k]) ** 2
            mu = min(lm_dampings[k] * ee / (size * size), 1e300)
        A = _matmul(Jk, Z[:, :d])  # m × d
        if m == 1:
            a = A[0]
            s = math.sqrt(np.sum(a * a))
            if s <= rank_tol * size:
                continue
            ranks[k] = 1
            v = a / s
            Zv = _matvec(Z[:, :d], v)
            rel = s / size
            if mu == 0.0:
                gain = min(1.0 / rel, rel * inv_eps2[k])
            else:
                gain = rel / (max(rel * rel, 1.0 / inv_eps2[k]) + mu)
            parts[k] = Zv * (gain / size * residual[0])
            used[k] = True
            dq += parts[k]
            if k < K - 1:  # Z ← Z times a basis of v's complement (a Householder reflection)
                sign = 1.0 if v[0] >= 0.0 else -1.0
                Zw = (Zv + sign * Z[:, 0]) / (1.0 + sign * v[0])
                Znew = Z[:, 1:d] - np.outer(Zw, v[1:])
                d -= 1
                Z[:, :d] = Znew
            continue
        certified = mu == 0.0 and m <= d
        if certified:
            # Householder QR of Aᵀ (d × m), kept transposed in Bt: reflectors in V's columns.
            Bt = A.copy()
            certified, V, beta = _householder(Bt, m)
        if certified:
            R = Bt[:m, :m].T  # upper triangular m × m
            # Certificate: σ_min(A) = σ_min(R) ≥ 1/‖R⁻¹‖_F must clear the rank and damping
            # thresholds.
            Ri = np.zeros((m, m))  # R⁻¹, upper triangular
            for j in range(m):
                Ri[j, j] = 1.0 / R[j, j]
                for i in range(j - 1, -1, -1):
                    t = 0.0
                    for c in range(i + 1, j + 1):
                        t += R[i, c] * Ri[c, j]
                    Ri[i, j] = -t / R[i, i]
            frobenius2 = 0.0
            for i in range(m):
                for j in range(i, m):
                    frobenius2 += Ri[i, j] * Ri[i, j]
            sigma_floor = 1.0 / math.sqrt(frobenius2)
            threshold = rank_tol
            if inv_eps2[k] < np.inf:
                threshold = max(threshold, 1.0 / math.sqrt(inv_eps2[k]))
            certified = sigma_floor > _MARGIN * threshold * size
        if not certified:
            # The SVD path's damped inverse, through the Jacobi SVD of A = U diag(sv) Wᵀ.
            ok, U, sv, W = _jacobi_svd(A)
            if not ok:
                return 1, 0, velocity, residuals, ranks, 1.0
            rank = 0
            for i in range(m):
                if sv[i] > rank_tol * size:
                    rank += 1
            if rank == 0:
                continue
            ranks[k] = rank
            coefficient = np.zeros(rank)
            for i in range(rank):
                rel = sv[i] / size
                if mu == 0.0:
                    g = min(1.0 / rel, rel * inv_eps2[k])
                else:
                    g = rel / (max(rel * rel, 1.0 / inv_eps2[k]) + mu)
                t = 0.0
                for r in range(m):
                    t += U[r, i] * residual[r]
                coefficient[i] = g / size * t
            ZW = _matmul(Z[:, :d], W[:, :rank])
            parts[k] = _matvec(ZW, coefficient)
            used[k] = True
            dq += parts[k]
            # Z ← Z times a basis of the complement of W's first `rank` columns (their QR).
            Bt = W[:, :rank].T.copy()
            ok, V, beta = _householder(Bt, rank)
            if not ok:
                return 1, 0, velocity, residuals, ranks, 1.0
            ZQ = Z[:, :d].copy()
            for c in range(rank):
                _reflect_rows(ZQ, V, beta[c], c, 0, n)  # ZQ ← ZQ H_c
            d -= rank
            Z[:, :d] = ZQ[:, rank:rank + d]
            continue
        ranks[k] = m
        y = _matvec(Ri.T, residual)  # R⁻ᵀ r
        # ZQ = Z H_1 ⋯ H_m: its first m columns span the level's row space, the rest its nullspace.
        ZQ = Z[:, :d].copy()
        for c in range(m):
            _reflect_rows(ZQ, V, beta[c], c, 0, n)  # ZQ ← ZQ H_c
        parts[k] = _matvec(ZQ[:, :m], y)
        used[k] = True
        dq += parts[k]
        d -= m
        Z[:, :d] = ZQ[:, m:]

    count = 0
    for k in range(K):
        if used[k]:
            count += 1
    saturation = 1.0
    if has_limit and count > 1:  # admit the levels most superior first
        limit = v_limit * b_down
        total = np.zeros(n)
        for k in range(K):
            if not used[k]:
                continue
            delta = parts[k]
            alpha = np.inf
            floor = _ROUNDING * np.max(np.abs(delta))  # the SVD path's ROUNDING
            for i in range(n):
                if delta[i] > floor:
                    alpha = min(alpha, (limit[i] - total[i]) / delta[i])
                elif delta[i] < -floor:
                    alpha = min(alpha, (-limit[i] - total[i]) / delta[i])
            alpha = min(max(alpha, 0.0), 1.0)
            total += alpha * delta
            saturation = min(saturation, alpha)
        for i in range(n):
            velocity[i] = min(max(total[i] * b_up, -v_limit[i]), v_limit[i])
    else:
        biggest = np.max(np.abs(dq))
        if biggest > 0.0:
            if not biggest * b_up < 1e300:
                return 1, 0, velocity, residuals, ranks, 1.0
            velocity = dq * b_up
            if has_limit:
                excess = np.max(np.abs(velocity) / v_limit)
                if excess > 1.0:
                    for i in range(n):
                        velocity[i] = min(max(velocity[i] / excess, -v_limit[i]), v_limit[i])
                    saturation = 1.0 / excess
    for k in range(K):
        r0, r1 = offsets[k], offsets[k + 1]
        r = e_all[r0:r1] - _matvec(J_all[r0:r1], velocity)
        residuals[k] = math.sqrt(np.sum(r * r))
    return 0, 0, velocity, residuals, ranks, saturation
