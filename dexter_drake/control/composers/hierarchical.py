"""A strict hierarchy of equality and inequality levels: the subject-to operator ◁ with limits.

`prioritized_solve` composes equality tasks (J_k q̇ = e_k) only; a limit there is a clamp or an
equality row. Here a level is either a task (J_k, e_k) or a set of bounds l_k ≤ A_k q̇ ≤ u_k that
acts only where it is active, and the levels are solved lexicographically (most superior first),
as a hierarchical QP (Kanoun, Lamiraux & Wieber 2011; Escande, Mansard & Wieber 2014):

* a bounds level is met with the least change of q̇ where the levels above leave room for it,
  and otherwise minimises its violation ‖v‖ (v = A q̇ − clip(A q̇, l, u), each row of A scaled to
  unit norm); its rows then bound every level below, relaxed by that optimal violation only (so
  a feasible level is a hard constraint for all below it);
* a task level minimises ½‖J_k q̇ − e_k‖² over the room the levels above leave: q̇ = q̇_{k−1} + Z δ,
  Z an orthonormal basis of the nullspace of the tasks above (as in `prioritized_solve`), δ
  subject to every bound above; the rows of J_k Z it uses are then fixed for all below;
* a potential field's level (one row, damping ≥ 1: its step is the projected gradient) keeps
  its direction where a bound above binds it, shortened to the room left (the nullspace
  composer's saturation): a QP there would take any step that raises the field, up to the
  bounds, and on Tiago's two arms φ_kc's step then reversed every tick.

The damping of a task level is `prioritized_solve`'s: with ε = damping·‖J_k‖_F and J_k Z = U S Vᵀ,
the level's objective is ½ δᵀ H δ − rᵀ J_k Z δ, H = V diag(max(σ_i², ε²)) Vᵀ over the level's
directions (σ_i above the rank threshold; r = e_k − J_k q̇_{k−1}) and 0 over the rest (DAQP's
proximal iterations take the least change among the minimisers). Its unconstrained minimiser is
V diag(min(1/σ_i, σ_i/ε²)) Uᵀ r — exactly the nullspace composer's damped gain. So where no bound
is active the two compositions give the same q̇ (to rounding); only an active bound changes it,
and then within its QP.

Each QP is solved by DAQP (Arnström, Bemporad & Axehill 2022, `daqp`), a dual active-set solver
for small dense QPs: exact to its tolerances (an active set, not a penalty; the solution is
then re-solved on its active set), and maintained. A level whose unconstrained solution already
satisfies the bounds above needs no QP at all (the common case away from the limits).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import daqp
import numpy as np

from dexter_drake.control.composers.prioritized import level_dampings, prioritized_solve
from dexter_drake.control.limits.bounds import Bounds
from dexter_drake.errors import DexterDrakeError

DAQP_INFINITY = 1e30  # DAQP reads a bound beyond ±1e30 as none
FEASIBILITY_TOL = 1e-9  # rows normalised to unit norm: q̇'s units (rad/s, m/s)
# μ: a bounds level minimises ½‖v‖² + ½μ²‖δ‖² (its violation v first, then the least change δ)
VIOLATION_REGULARIZATION = 1e-3
# The weight, relative to ‖J_k‖_F, of the directions a task level does not use: none. Its QP is
# then semidefinite, and DAQP's proximal-point iterations find the exact minimiser nearest the
# start, the least change δ. (A small positive weight instead biases the command at an active
# joint limit enough to make it reverse tick to tick in the Baxter conflict runs.)
NULL_REGULARIZATION = 0.0
# DAQP's proximal-point weights, tried in turn where a solve stalls.
PROXIMAL = (1e-5, 1e-3, 1e-7)


class QPFailedError(DexterDrakeError, ValueError):
    """DAQP found no solution of one level's QP; `level` is its index (most superior first) and
    `exitflag` DAQP's (−1: infeasible, as DAQP judges the problem to its tolerances)."""

    def __init__(self, message: str, level: int | None = None, exitflag: int | None = None):
        super().__init__(message)
        self.level, self.exitflag = level, exitflag


class HierarchicalResult:
    """q̇ and, per level (most superior first): residuals (a task's ‖e_k − J_k q̇‖, a bounds
    level's violation ‖v‖ in its unit-norm rows), active (for a bounds level the rows at or beyond
    a bound, boolean; None for a task) — both computed when first read — and qps, the number of
    QPs solved (0: none was needed). `levels`: the validated levels (`hierarchical_solve`)."""

    def __init__(self, velocity: np.ndarray, qps: int = 0, levels: Sequence = ()):
        self.velocity, self.qps, self._levels = velocity, qps, levels

    @functools.cached_property
    def residuals(self) -> np.ndarray:
        x = self.velocity
        out = []
        for level in self._levels:
            if level[0] == "bounds":
                Ax = level[1] @ x
                out.append(float(np.linalg.norm(Ax - np.clip(Ax, level[2], level[3]))))
            else:
                out.append(float(np.linalg.norm(level[2] - level[1] @ x)))
        return np.array(out)

    @functools.cached_property
    def active(self) -> tuple:
        x = self.velocity
        out = []
        for level in self._levels:
            if level[0] == "bounds":
                Ax = level[1] @ x
                out.append((Ax <= level[2] + FEASIBILITY_TOL) | (Ax >= level[3] - FEASIBILITY_TOL))
            else:
                out.append(None)
        return tuple(out)

    def with_velocity(self, velocity: np.ndarray) -> HierarchicalResult:
        """The same levels and QP count, another command (e.g. a settled one)."""
        return HierarchicalResult(velocity, self.qps, self._levels)


def hierarchical_solve(levels: Sequence, damping: float | Sequence[float] | None = None,
                       rank_tol: float = 1e-10,
                       lm_damping: float | Sequence[float] | None = None) -> HierarchicalResult:
    """The joint velocity q̇ (n,) of `levels` in strict priority (module docstring).

    levels: MOST SUPERIOR FIRST, each a task (J_k, e_k) — J_k m_k × n (1-D: one row), e_k (m_k) —
    or a `Bounds`. damping: each task level's (one value for all, or one per level; a bounds
    level's entry is ignored; None: each task's own, `level_dampings`). lm_damping: each task
    level's error-scaled damping λ_k (`prioritized_solve`; None: each task's own): the level's
    curvature is max(σ_i², ε²) + λ_k‖e_k‖² along its directions. rank_tol: singular values of
    J_k Z below rank_tol·‖J_k‖_F leave their directions free for the levels below (as in
    `prioritized_solve`).
    Raises ValueError naming the level for mismatched shapes, NaN, or a bound with lower > upper.
    """
    own_damping, own_lm = level_dampings([lv if isinstance(lv, Bounds) else lv[0] for lv in levels])
    levels = _validated(levels)
    n = levels[0][1].shape[1]
    K = len(levels)
    dampings = _per_level(own_damping if damping is None else damping, K, "damping")
    lms = _per_level(own_lm if lm_damping is None else lm_damping, K, "lm_damping")
    tasks = [(level[1], level[2]) for level in levels if level[0] == "task"]
    # Where no bound is active at the plain stack's solution, that solution is the hierarchy's:
    # every bounds level is met (violation 0) and every task level at its unconstrained optimum.
    x = np.zeros(n)
    if tasks:
        task_damping = [d for d, level in zip(dampings, levels, strict=True) if level[0] == "task"]
        task_lm = [d for d, level in zip(lms, levels, strict=True) if level[0] == "task"]
        x = prioritized_solve(tasks, None, task_damping, rank_tol, task_lm).velocity
    if all(_feasible(x if level[4] else level[1] @ x, level[2], level[3])
           for level in levels if level[0] == "bounds"):
        return _result(x, levels, 0)
    x = np.zeros(n)
    Z = np.eye(n)
    # The bounds of the levels above, their rows scaled to unit norm and relaxed by their optimal
    # violation: C_lo ≤ C q̇ ≤ C_hi.
    C = np.zeros((0, n))
    C_lo = C_hi = np.zeros(0)
    qps = 0
    for k, level in enumerate(levels):
        try:
            x, Z, C, C_lo, C_hi, solved = _level(k, level, x, Z, C, C_lo, C_hi, dampings, lms,
                                                 rank_tol)
        except QPFailedError as e:
            raise QPFailedError(f"level {k}: {e}", k, e.exitflag) from None
        qps += solved
    return _result(x, levels, qps)


def _level(k, level, x, Z, C, C_lo, C_hi, dampings, lms, rank_tol):
    """Level k of the hierarchy: (q̇, Z, C, C_lo, C_hi, QPs solved) after it."""
    if level[0] == "bounds":
        _, A, lo, hi, _ = level
        x, solved = _bounds_level(A, lo, hi, x, Z, C, C_lo, C_hi)
        Ax = A @ x
        C = np.vstack([C, A])
        C_lo = np.concatenate([C_lo, np.minimum(lo, Ax)])
        C_hi = np.concatenate([C_hi, np.maximum(hi, Ax)])
        return x, Z, C, C_lo, C_hi, solved
    _, J, e = level
    size = math.sqrt(float(np.vdot(J, J)))
    solved = 0
    if size > 0 and Z.shape[1] > 0:
        mu = lms[k] * float(e @ e)
        x, Z, solved = _task_level(J, e, size, dampings[k] * size, rank_tol, x, Z, C, C_lo, C_hi,
                                   mu)
    return x, Z, C, C_lo, C_hi, solved


def _result(x, levels, qps) -> HierarchicalResult:
    return HierarchicalResult(x, qps, levels)


def _per_level(value, K: int, what: str) -> list[float]:
    values = [float(value)] * K if np.ndim(value) == 0 else [float(d) for d in value]
    if len(values) != K or not all(0.0 <= d < math.inf for d in values):
        raise ValueError(f"{what} must be finite and >= 0, one or one per level, got {value}")
    return values


def _task_level(J, e, size, eps, rank_tol, x, Z, C, C_lo, C_hi, mu=0.0):
    """One task level: (q̇, the new nullspace basis, QPs solved); mu: its λ‖e‖²."""
    A = J @ Z
    r = e - J @ x
    U, s, Vh = np.linalg.svd(A, full_matrices=True)
    rank = int(np.count_nonzero(s > rank_tol * size))
    floor = max(eps, 1e-12 * size)  # damping 0 still leaves a bounded gain
    if mu == 0.0:
        gain = np.minimum(1.0 / np.maximum(s, 1e-300), s / (floor * floor))[:rank]
    else:
        gain = (s / (np.maximum(s * s, floor * floor) + mu))[:rank]
    delta = Vh[:rank].T @ (gain * (U[:, :rank].T @ r))
    solved = 0
    if C.shape[0] and J.shape[0] == 1 and eps >= size and not _feasible(C @ (x + Z @ delta), C_lo, C_hi):
        # A potential field's level (one row, damping ≥ 1: its projected gradient) keeps its
        # direction and is shortened to the room the bounds above leave, as the nullspace
        # composer's saturation does. Its QP would take any step that raises the field, up to
        # a bound, and the step reverses tick to tick (φ_kc on Tiago's two arms).
        delta = delta * _room_along(C @ (Z @ delta), *_room(C, C_lo, C_hi, x))
    elif C.shape[0] and not _feasible(C @ (x + Z @ delta), C_lo, C_hi):
        # The level's own directions damped as in the closed form; the directions it does not
        # use (an active bound may move along them) only regularised (NULL_REGULARIZATION).
        curvature = np.full(Z.shape[1], (NULL_REGULARIZATION * size) ** 2)
        curvature[:rank] = np.maximum(s[:rank] ** 2, floor * floor) + mu
        H = (Vh.T * curvature) @ Vh
        delta = _qp(H, -(A.T @ r), C @ Z, *_room(C, C_lo, C_hi, x))
        solved = 1
    x = x + Z @ delta
    return x, Z @ Vh[rank:].T, solved


def _room_along(step: np.ndarray, room_lo: np.ndarray, room_hi: np.ndarray) -> float:
    """The largest α ∈ [0, 1] with room_lo ≤ α·step ≤ room_hi (room_lo ≤ 0 ≤ room_hi)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        limits = np.where(step > 0, room_hi / step, np.where(step < 0, room_lo / step, np.inf))
    return float(np.clip(np.min(limits, initial=1.0), 0.0, 1.0))


def _bounds_level(A, lo, hi, x, Z, C, C_lo, C_hi):
    """One bounds level: (q̇ moved, within the room left, to meet the bounds or else to minimise
    their violation; QPs solved)."""
    if Z.shape[1] == 0 or _feasible(A @ x, lo, hi):  # no room, or nothing to do
        return x, 0
    m, d = A.shape[0], Z.shape[1]
    room_lo, room_hi = _room(C, C_lo, C_hi, x)
    AZ, CZ = A @ Z, C @ Z
    # First as hard bounds: the least change δ with lo ≤ A(x + Zδ) ≤ hi and the bounds above.
    y = _qp(np.eye(d), np.zeros(d), np.vstack([AZ, CZ]), np.concatenate([lo - A @ x, room_lo]),
            np.concatenate([hi - A @ x, room_hi]), infeasible_ok=True)
    if y is not None:
        return x + Z @ y, 1
    # They cannot all be met: variables (δ, v), lo ≤ A(x + Zδ) − v ≤ hi, v the violation.
    H = np.diag(np.concatenate([np.full(d, VIOLATION_REGULARIZATION ** 2), np.ones(m)]))
    rows = np.vstack([np.hstack([AZ, -np.eye(m)]), np.hstack([CZ, np.zeros((C.shape[0], m))])])
    lower = np.concatenate([lo - A @ x, room_lo])
    upper = np.concatenate([hi - A @ x, room_hi])
    y = _qp(H, np.zeros(d + m), rows, lower, upper)
    return x + Z @ y[:d], 2


def _room(C, C_lo, C_hi, x):
    """The bounds above on a step y from x: C_lo − Cx ≤ C y ≤ C_hi − Cx, widened to contain
    y = 0 (x satisfies them by construction; this absorbs rounding)."""
    Cx = C @ x
    return np.minimum(C_lo - Cx, 0.0), np.maximum(C_hi - Cx, 0.0)


def _feasible(values, lower, upper) -> bool:
    return bool((values >= lower - FEASIBILITY_TOL).all() and (values <= upper + FEASIBILITY_TOL).all())


def _qp(H, f, rows, lower, upper, infeasible_ok: bool = False) -> np.ndarray | None:
    """argmin ½yᵀHy + fᵀy s.t. lower ≤ rows·y ≤ upper, by DAQP (rows without a finite bound, and
    rows no y moves, dropped: those contain 0 by construction), then re-solved on DAQP's active
    set (`_polished`). infeasible_ok: None where DAQP finds the bounds infeasible (y = 0 need
    not satisfy them then), instead of raising."""
    moved = np.any(np.abs(rows) > 1e-14, axis=1)
    if infeasible_ok and not _feasible(np.zeros(int(np.count_nonzero(~moved))), lower[~moved], upper[~moved]):
        return None  # a row no y moves, at a value outside its bounds
    keep = moved & (np.isfinite(lower) | np.isfinite(upper))
    if not keep.any():
        return np.linalg.lstsq(H, -f, rcond=None)[0]
    rows, lower, upper = rows[keep], lower[keep], upper[keep]
    lower, upper = np.maximum(lower, -DAQP_INFINITY), np.minimum(upper, DAQP_INFINITY)
    args = (np.ascontiguousarray(H), np.ascontiguousarray(f), np.ascontiguousarray(rows),
            np.ascontiguousarray(upper), np.ascontiguousarray(lower), np.zeros(len(rows), dtype=np.int32))
    # A proximal weight can stall on a nearly degenerate problem (DAQP then reports it infeasible,
    # though y = 0 is feasible): the next weight is tried.
    for proximal in (0.0,) if infeasible_ok else PROXIMAL:  # infeasible_ok: H = I, definite
        y, _, exitflag, _ = daqp.solve(*args, eps_prox=proximal)
        if exitflag >= 1:
            break
    else:
        if infeasible_ok and exitflag == -1:
            return None
        raise QPFailedError(f"the hierarchical QP failed (DAQP exit flag {exitflag})",
                            exitflag=exitflag)
    return _polished(H, f, rows, lower, upper, np.asarray(y))


def _polished(H, f, rows, lower, upper, y) -> np.ndarray:
    """y re-solved exactly on its active set: the rows at a bound (to 1e-7) held there, the KKT
    system solved in the least-squares sense. DAQP's proximal iterations stop at their own
    tolerance (~1e-6 relative); the polished point is kept where it is feasible and no worse."""
    values = rows @ y
    at_upper = values >= upper - 1e-7 * (1.0 + np.abs(upper))
    at_lower = ~at_upper & (values <= lower + 1e-7 * (1.0 + np.abs(lower)))
    active = at_upper | at_lower
    A = rows[active]
    d = len(y)
    K = np.zeros((d + len(A), d + len(A)))
    K[:d, :d], K[:d, d:], K[d:, :d] = H, A.T, A
    rhs = np.concatenate([-f, np.where(at_upper, upper, lower)[active]])
    z = np.linalg.lstsq(K, rhs, rcond=None)[0][:d]  # least squares: active rows may repeat
    polished_values = rows @ z
    if not _feasible(polished_values, lower, upper):
        return y
    objective = lambda v: 0.5 * v @ H @ v + f @ v  # noqa: E731
    return z if objective(z) <= objective(y) + 1e-12 * (1.0 + abs(objective(y))) else y


def _plain(a) -> bool:
    return type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 1


def _validated(levels) -> list[tuple]:
    out, n = [], None
    for k, level in enumerate(levels):
        if isinstance(level, Bounds) and level.unit_rows and _plain(level.lower) and _plain(level.upper) \
                and level.lower.shape == level.upper.shape == (level.matrix.shape[0],):
            lo, hi = level.lower, level.upper
            if not (lo <= hi).all():  # also NaN
                raise ValueError(f"level {k}: a lower bound exceeds its upper bound (or is NaN)")
            entry, cols = ("bounds", level.matrix, lo, hi, True), level.matrix.shape[1]
        elif isinstance(level, Bounds):
            A = np.atleast_2d(np.asarray(level.matrix, dtype=float))
            lo = np.asarray(level.lower, dtype=float).reshape(-1)
            hi = np.asarray(level.upper, dtype=float).reshape(-1)
            if lo.shape != (A.shape[0],) or hi.shape != (A.shape[0],):
                raise ValueError(f"level {k}: bounds {A.shape}, lower {lo.shape}, upper {hi.shape} "
                                 "do not match")
            if not np.all(np.isfinite(A)) or np.isnan(lo).any() or np.isnan(hi).any():
                raise ValueError(f"level {k}: bounds contain NaN or inf")
            if np.any(lo > hi):
                raise ValueError(f"level {k}: a lower bound exceeds its upper bound")
            norms = np.linalg.norm(A, axis=1)
            keep = norms > 0
            if np.any(~keep & ((lo > 0) | (hi < 0))):
                raise ValueError(f"level {k}: a zero row with bounds that exclude 0")
            scale = norms[keep]
            entry = ("bounds", A[keep] / scale[:, None], lo[keep] / scale, hi[keep] / scale, False)
            cols = A.shape[1]
        else:
            J, e = level
            if not (type(J) is np.ndarray and J.dtype == np.float64 and J.ndim == 2):
                J = np.atleast_2d(np.asarray(J, dtype=float))
            if not (type(e) is np.ndarray and e.dtype == np.float64 and e.ndim == 1):
                e = np.asarray(e, dtype=float).reshape(-1)
            if J.ndim != 2 or e.shape != (J.shape[0],) or J.shape[0] == 0:
                raise ValueError(f"level {k}: J {J.shape} and e {e.shape} do not match")
            if not (math.isfinite(float(np.abs(J).max())) and math.isfinite(float(np.abs(e).max()))):
                raise ValueError(f"level {k}: J or e contains NaN or inf")
            entry, cols = ("task", J, e), J.shape[1]
        n = cols if n is None else n
        if cols != n:
            raise ValueError(f"level {k}: {cols} columns, level 0 has {n}")
        out.append(entry)
    if n is None:
        raise ValueError("no levels")
    return out
