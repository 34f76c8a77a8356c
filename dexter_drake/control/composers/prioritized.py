"""Strict-priority composition of (Jacobian, error) tasks: the "subject-to" operator ◁.

φ_2 ◁ φ_1 runs φ_2 only in the nullspace of φ_1. With tasks ordered most superior
first, the recursive augmented-Jacobian formulation (Siciliano & Slotine 1991) is

    Δq_k = Δq_{k-1} + N_{k-1} (J_k N_{k-1})^# (e_k − J_k Δq_{k-1}),   Δq_0 = 0, N_0 = I,

where N_{k-1} projects onto the nullspace of the augmented Jacobian [J_1; …; J_{k-1}]. It is kept
as an orthonormal basis Z of that nullspace, N_{k-1} = Z Zᵀ, so that N (J N)^# = Z (J Z)^#.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dexter_drake.control.composers.prioritized_kernel import solve_kernel


@dataclass(frozen=True)
class PrioritizedResult:
    """Commanded joint velocity and, per task (most superior first), its diagnostics.

    residuals[k] = ‖e_k − J_k Δq‖ for the commanded (saturated) Δq; ranks[k] = rank of
    J_k N_{k-1}, the directions task k could still use; saturation is the smallest factor in
    [0, 1] any level's contribution was scaled by to respect v_max (1.0 when unsaturated).
    """

    velocity: np.ndarray
    residuals: np.ndarray
    ranks: np.ndarray
    saturation: float


def prioritized_velocity(
    tasks: Sequence[tuple[np.ndarray, np.ndarray]],
    v_max: float | np.ndarray | None = None,
    damping: float | Sequence[float] | None = None,
    rank_tol: float = 1e-10,
    lm_damping: float | Sequence[float] | None = None,
) -> np.ndarray:
    """Joint velocity Δq (n,) for `tasks` in strict priority; see :func:`prioritized_solve`."""
    return prioritized_solve(tasks, v_max, damping, rank_tol, lm_damping).velocity


def prioritized_solve(
    tasks: Sequence[tuple[np.ndarray, np.ndarray]],
    v_max: float | np.ndarray | None = None,
    damping: float | Sequence[float] | None = None,
    rank_tol: float = 1e-10,
    lm_damping: float | Sequence[float] | None = None,
) -> PrioritizedResult:
    """Strict-priority joint velocity with per-task diagnostics.

    tasks: (J_k, e_k) pairs, MOST SUPERIOR FIRST; J_k is m_k × n (a 1-D J_k is one row, e.g. the
    gradient of a potential field), e_k the desired task rate (m_k,).

    Each level is solved in the nullspace of all superior tasks together. That nullspace is exact:
    singular values of J_k N_{k-1} above rank_tol·‖J_k‖_F count as constrained, and no subordinate
    moves along them. Damping acts only in the inversion of each level (singularity-robust least
    squares): with ε = damping_k·‖J_k‖_F, a singular value σ ≥ ε is inverted exactly and one below
    gets gain σ/ε² (λ² = ε² − σ² fading in, Nakamura-Hanafusa style), so gains stay ≤ 1/ε.
    Thresholds are relative to each task's size, so scaling a task (J_k, e_k) → (cJ_k, ce_k) leaves
    Δq unchanged.

    damping: one value for all levels or one per level; None: each level's own (`level_dampings`:
    the damping its `Primitive` publishes with its Jacobian, else `TASK_DAMPING`). A
    potential-field level (J = ∇cᵀ, one row)
    is best given damping 1: then ε = ‖∇c‖ ≥ σ always and the level contributes
    N∇c·(e − ∇cᵀΔq_{k−1})/‖∇c‖² — the projected gradient α·N∇c — instead of inverting the tiny
    σ = ‖N∇c‖ left by large superior tasks (an algorithmic singularity: exact inversion there
    amplifies the level's correction for its superiors' motion without bound).

    lm_damping: the error-scaled (Levenberg-Marquardt) damping λ_k of each level (one for all, or one
    per level; None: each level's own, as for `damping`, else 0). Level k is then inverted as
    min ‖J_k N δ − r_k‖² + (λ_k‖e_k‖²)‖δ‖² on top of the damping above: each singular value σ gets
    gain σ/(max(σ², ε²) + λ_k‖e_k‖²), so the damping fades as the level's own error e_k does (pink's
    and mink's ``lm_damping``; λ_k in the units of 1/e_k², e.g. s²/m² for a rate in m/s). Far from
    its target a level moves less along its weak directions, which leaves the levels below it room;
    at the target (e_k → 0) it is the plain damped inverse, so it converges exactly. The nullspace
    projector stays exact: λ_k acts in the inversion only.

    v_max: joint speed limit, scalar or (n,), > 0 (inf allowed). Saturation respects priority:
    the levels' contributions δ_k (Δq = Σ δ_k) are admitted most superior first, each scaled by
    the largest α_k ∈ [0, 1] that keeps Σ_{i≤k} α_i δ_i within the limit. Scaling keeps each
    level's direction, so superior tasks stay undisturbed (every δ_k lies in the nullspace of the
    tasks above it) and get the speed budget first: a high-gain subordinate can never slow them.
    A single level is thereby scaled uniformly (the command keeps its direction).

    Δq is finite for every finite input: each task is normalised by a power of two before solving
    (exact, so it changes no bit of the result short of over/underflow). Without v_max a command
    beyond the float range is clamped to it. A NaN or inf in any input raises ValueError
    naming the task.
    """
    if damping is None or lm_damping is None:
        own_damping, own_lm = level_dampings([J for J, _ in tasks])
        damping = own_damping if damping is None else damping
        lm_damping = own_lm if lm_damping is None else lm_damping
    jacobians, errors, n = _validated(tasks)
    v_limit = _validated_limit(v_max, n)
    fast = _compiled_solve(jacobians, errors, v_limit, damping, rank_tol, n, lm_damping)
    return fast if fast is not None else _svd_solve(jacobians, errors, n, v_limit, damping, rank_tol,
                                                    lm_damping)


ROUNDING = 1e-12  # relative: a level's contribution below it along a joint is rounding
TASK_DAMPING = 1e-3
"""The damping of a level whose Jacobian carries none (`level_dampings`): a task's."""


def level_dampings(jacobians) -> tuple[list[float], list[float]]:
    """Each level's (damping, lm_damping) as its `Primitive` publishes them on its Jacobian
    (`LevelJacobian`): (`TASK_DAMPING`, 0) for a Jacobian that carries none."""
    return ([float(getattr(J, "damping", TASK_DAMPING)) for J in jacobians],
            [float(getattr(J, "lm_damping", 0.0)) for J in jacobians])


def _svd_solve(jacobians, errors, n, v_limit, damping, rank_tol, lm_damping=0.0) -> PrioritizedResult:
    """The recursion in numpy, each level through its SVD: the reference for the compiled path,
    and the solver wherever that path declines."""
    K = len(jacobians)

    # Normalise task k by 2^-a_k (max|J_k| < 1) and every error by a common 2^-b (|ê| ≤ 1): exact
    # in floating point, and it keeps every intermediate far from overflow.
    j_max = [float(np.abs(J_k).max()) for J_k in jacobians]
    e_max = [float(np.abs(e_k).max()) for e_k in errors]
    for k in range(K):
        if not (math.isfinite(j_max[k]) and math.isfinite(e_max[k])):  # max propagates NaN
            raise ValueError(f"task {k}: J or e contains NaN or inf")
    a = [math.frexp(x)[1] for x in j_max]
    b = max(  # a task with J_k = 0 can do nothing and must not set the others' scale
        (math.frexp(e_max[k])[1] - a[k] for k in range(K) if j_max[k] > 0 and e_max[k] > 0),
        default=None,
    )
    if b is None:
        return _result(np.zeros(n), jacobians, errors, np.zeros(K, dtype=int), 1.0)
    dampings = np.broadcast_to(np.asarray(damping, dtype=float), (K,))
    if np.any(dampings < 0) or not np.all(np.isfinite(dampings)):
        raise ValueError(f"damping must be finite and >= 0, got {damping}")
    inv_eps2s = [1.0 / (d * d) if d > 0 else math.inf for d in dampings]
    lms = np.broadcast_to(np.asarray(lm_damping, dtype=float), (K,))
    if np.any(lms < 0) or not np.all(np.isfinite(lms)):
        raise ValueError(f"lm_damping must be finite and >= 0, got {lm_damping}")

    # N_{k-1} = Z Zᵀ, Z an orthonormal basis of the superior tasks' nullspace. Z only shrinks, by
    # right-multiplication with orthonormal columns, so its span stays inside the previous one to
    # rounding; subtracting outer products from a projector instead leaks ε/σ at small σ.
    Z = np.eye(n)
    dq = np.zeros(n)  # 2^-b Δq
    parts = []  # each level's contribution δ_k to dq
    ranks = [0] * K
    for k in range(K):
        inv_eps2 = inv_eps2s[k]
        if j_max[k] == 0.0 or Z.shape[1] == 0:  # J_k = 0, or the superior tasks fill the joints
            continue
        J_k = np.ldexp(jacobians[k], -a[k])
        size = math.sqrt(np.vdot(J_k, J_k))  # ‖Ĵ_k‖_F ≥ 1/2; the thresholds are relative to it
        e_k = np.ldexp(errors[k], -a[k] - b)
        residual = e_k - J_k @ dq
        # λ‖e_k‖² in the normalised units (J/2^a, Δq/2^b), relative to ‖Ĵ_k‖²
        mu = _lm_term(lms[k], e_k, b, size)
        A = J_k @ Z
        if A.shape[0] == 1:  # a scalar task (a potential field): its SVD in closed form
            s = math.sqrt(A[0] @ A[0])
            if s <= rank_tol * size:
                continue
            ranks[k] = 1
            Zv = Z @ (A[0] / s)
            parts.append(Zv * (_damped_gain(s / size, inv_eps2, mu) / size * float(residual[0])))
            dq += parts[-1]
            if k < K - 1:
                Z = _householder_complement(Z, Zv, A[0] / s)
            continue
        U, s, Vh = np.linalg.svd(A, full_matrices=True)
        rank = int(np.count_nonzero(s > rank_tol * size))
        if rank == 0:
            continue
        ranks[k] = rank
        ZV = Z @ Vh.T
        gain = _damped_gain(s[:rank] / size, inv_eps2, mu) / size
        parts.append(ZV[:, :rank] @ (gain * (U[:, :rank].T @ residual)))
        dq += parts[-1]
        Z = ZV[:, rank:]

    if v_limit is not None and len(parts) > 1:
        velocity, saturation = _saturate_by_priority(parts, b, v_limit, n)
    else:
        velocity, saturation = _saturate(dq, b, v_limit)
    return _result(velocity, jacobians, errors, np.array(ranks), saturation)


def _per_level(value, K: int) -> list[float] | None:
    """One float per level from a scalar or a sequence; None where it is invalid (the SVD path
    then reports it)."""
    if type(value) is float or type(value) is int or np.ndim(value) == 0:
        values = [float(value)] * K
    else:
        values = [float(d) for d in value]
    if len(values) != K or not (min(values) >= 0.0 and max(values) < math.inf):  # NaN fails too
        return None
    return values


def _compiled_solve(jacobians, errors, v_limit, damping, rank_tol, n,
                    lm_damping=0.0) -> PrioritizedResult | None:
    """`prioritized_kernel.solve_kernel` on the stacked tasks, or None where it declines (and for
    an invalid damping, which the SVD path reports)."""
    K = len(jacobians)
    dampings = _per_level(damping, K)
    lms = _per_level(lm_damping, K)
    if dampings is None or lms is None:
        return None
    offsets = [0]
    for J_k in jacobians:
        offsets.append(offsets[-1] + J_k.shape[0])
    if v_limit is None:
        limit = _NO_LIMIT.get(n)
        if limit is None:
            limit = _NO_LIMIT.setdefault(n, np.full(n, math.inf))
    else:
        limit = np.full(n, v_limit) if isinstance(v_limit, float) else v_limit
    status, level, velocity, residuals, ranks, saturation = solve_kernel(
        np.concatenate(jacobians), np.concatenate(errors), np.array(offsets), np.array(dampings),
        float(rank_tol), limit, v_limit is not None, np.array(lms))
    if status == 2:
        raise ValueError(f"task {level}: J or e contains NaN or inf")
    if status != 0:
        return None
    return PrioritizedResult(velocity, residuals, ranks, float(saturation))


_NO_LIMIT: dict[int, np.ndarray] = {}


def _householder_complement(Z: np.ndarray, Zv: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Z times an orthonormal basis of the orthogonal complement of the unit vector v (Zv = Z v).

    The Householder reflection H = I − 2wwᵀ/wᵀw, w = v + sign(v_0)e_0, maps v to ∓e_0, so its
    columns 1… span v^⊥; wᵀw = 2(1 + |v_0|) and w_{1…} = v_{1…}.
    """
    sign = math.copysign(1.0, v[0])
    Zw = Zv + sign * Z[:, 0]
    return Z[:, 1:] - np.outer(Zw / (1.0 + sign * v[0]), v[1:])


def _lm_term(lm: float, e_hat: np.ndarray, b: int, size: float) -> float:
    """λ‖e‖² relative to ‖J‖², from the normalised ê = e/2^(a+b) and ‖Ĵ‖ = ‖J‖/2^a: λ‖ê 2^b‖²/‖Ĵ‖²
    (Δq is solved in units of 2^b)."""
    if lm == 0.0:
        return 0.0
    with np.errstate(over="ignore"):
        mu = lm * float(np.ldexp(e_hat, b) @ np.ldexp(e_hat, b)) / (size * size)
    return min(mu, 1e300)


def _damped_gain(s, inv_eps2: float, mu: float = 0.0):
    """Singularity-robust inverse of singular values s (relative to ‖J_k‖): 1/s above ε, s/ε² below,
    and with an error-scaled damping mu (relative to ‖J_k‖²) s/(max(s², ε²) + mu).

    min(1/s, s/ε²) is exactly the first, i.e. s/(s² + λ²) with λ² = max(0, ε² − s²).
    """
    if mu == 0.0:
        return np.minimum(1.0 / s, s * inv_eps2)
    return s / (np.maximum(s * s, 1.0 / inv_eps2) + mu)


def _validated(tasks) -> tuple[list[np.ndarray], list[np.ndarray], int]:
    jacobians, errors, n = [], [], None
    for k, (J_k, e_k) in enumerate(tasks):
        if not (type(J_k) is np.ndarray and J_k.dtype == np.float64):
            J_k = np.asarray(J_k, dtype=float)
        J_k = J_k[None, :] if J_k.ndim == 1 else J_k
        if not (type(e_k) is np.ndarray and e_k.dtype == np.float64 and e_k.ndim == 1):
            e_k = np.asarray(e_k, dtype=float).reshape(-1)
        if J_k.ndim != 2 or e_k.shape != (J_k.shape[0],) or J_k.shape[0] == 0:
            raise ValueError(f"task {k}: J {J_k.shape} and e {e_k.shape} do not match")
        n = J_k.shape[1] if n is None else n
        if J_k.shape[1] != n:
            raise ValueError(f"task {k}: J has {J_k.shape[1]} columns, task 0 has {n}")
        jacobians.append(J_k)
        errors.append(e_k)
    if n is None:
        raise ValueError("no tasks")
    return jacobians, errors, n


def _validated_limit(v_max, n: int) -> float | np.ndarray | None:
    if v_max is None:
        return None
    if type(v_max) is np.ndarray and v_max.dtype == np.float64 and v_max.shape == (n,):
        if not (v_max > 0).all():  # also rejects NaN
            raise ValueError(f"v_max must be positive, got {v_max}")
        return v_max  # np.asarray's own result for it: the array itself
    if np.ndim(v_max) == 0:
        v = float(v_max)
        positive = v > 0
    else:
        v = np.asarray(v_max, dtype=float)
        if v.shape != (n,):
            raise ValueError(f"v_max must be a scalar or have shape ({n},), got {v.shape}")
        positive = (v > 0).all()
    if not positive:  # also rejects NaN
        raise ValueError(f"v_max must be positive, got {v_max}")
    return v


def _saturate_by_priority(
    parts: list[np.ndarray], b: int, v_limit: float | np.ndarray, n: int
) -> tuple[np.ndarray, float]:
    """Admit the levels' contributions (in 2^-b units) most superior first, each scaled by the
    largest α ∈ [0, 1] that keeps the running sum within the limit; returns (Δq, min α)."""
    with np.errstate(over="ignore", under="ignore"):
        limit = np.ldexp(np.broadcast_to(np.asarray(v_limit, dtype=float), (n,)), -b)
    total = np.zeros(n)
    smallest = 1.0
    for delta in parts:
        # A component at rounding level of the level's own size (a nullspace's ulp along a joint
        # that a superior level put at its limit) does not stop the level.
        floor = ROUNDING * float(np.max(np.abs(delta)))
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(delta > floor, (limit - total) / delta,
                            np.where(delta < -floor, (-limit - total) / delta, np.inf))
        alpha = float(np.clip(np.nanmin(room), 0.0, 1.0))
        total += alpha * delta
        smallest = min(smallest, alpha)
    with np.errstate(over="ignore"):
        velocity = np.ldexp(total, b)
    return np.clip(velocity, -v_limit, v_limit), smallest  # clip: a rounding ulp


def _saturate(
    dq: np.ndarray, b: int, v_limit: float | np.ndarray | None
) -> tuple[np.ndarray, float]:
    """Δq = 2^b·dq, scaled uniformly into v_limit; returns (Δq, the factor applied)."""
    biggest = float(np.max(np.abs(dq)))
    if biggest == 0.0:
        return dq, 1.0
    if b + math.frexp(biggest)[1] < 1000:  # 2^b dq is representable: the ordinary case
        velocity = np.ldexp(dq, b)
        excess = 0.0 if v_limit is None else float(np.max(np.abs(velocity) / v_limit))
        if excess <= 1.0:
            return velocity, 1.0
        return np.clip(velocity / excess, -v_limit, v_limit), 1.0 / excess  # clip: a rounding ulp
    # 2^b dq lies beyond the float range: find the factor in logs. Without a limit, clamp the
    # command to the float range.
    log_f = math.log(np.finfo(float).max) - 1e-9 - math.log(biggest) - b * math.log(2)
    if v_limit is not None:
        with np.errstate(divide="ignore"):
            log_v = float(np.min(np.log(v_limit) - np.log(np.abs(dq)))) - b * math.log(2)
        log_f = min(log_f, log_v)
    velocity = (dq / biggest) * math.exp(log_f + b * math.log(2) + math.log(biggest))
    if v_limit is not None:
        velocity = np.clip(velocity, -v_limit, v_limit)
    return velocity, math.exp(log_f)


def _result(velocity, jacobians, errors, ranks, saturation) -> PrioritizedResult:
    with np.errstate(over="ignore", invalid="ignore"):
        r = [e - J @ velocity for J, e in zip(jacobians, errors, strict=True)]
        residuals = np.sqrt([r_k @ r_k for r_k in r])
    return PrioritizedResult(velocity, residuals, ranks, saturation)
