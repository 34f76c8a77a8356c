"""Strict-priority composition (docs/design.md): property tests over random task stacks."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dexter_drake.control import prioritized_solve, prioritized_velocity
from dexter_drake.control.composers.hierarchical import hierarchical_solve
from dexter_drake.control.limits.bounds import Bounds

RANK_TOL = 1e-10  # prioritized_solve's default
EPS = np.finfo(float).eps
KINDS = ("full", "duplicate_rows", "zero_row", "zero", "rank_one", "conflict")


@st.composite
def task_stacks(draw, min_tasks=2, max_tasks=5, exponents=(-6, 6)):
    """2-5 tasks on n ∈ [3, 16] joints, full-rank or deliberately rank-deficient, superior first.

    "conflict" repeats rows of a superior task with other rates; scales span 10^±6 by default.
    """
    n = draw(st.integers(3, 16))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    tasks = []
    for _ in range(draw(st.integers(min_tasks, max_tasks))):
        m = draw(st.integers(1, min(n, 6)))
        kind = draw(st.sampled_from(KINDS))
        J = rng.normal(size=(m, n))
        if kind == "duplicate_rows" and m > 1:
            J[-1] = J[0]
        elif kind == "zero_row":
            J[rng.integers(m)] = 0.0
        elif kind == "zero":
            J[:] = 0.0
        elif kind == "rank_one":
            J = np.outer(rng.normal(size=m), rng.normal(size=n))
        elif kind == "conflict" and tasks:
            superior = tasks[rng.integers(len(tasks))][0]
            rows = superior[rng.integers(superior.shape[0], size=m)]
            # the superior's row directions, unscaled (its scale times J_scale could overflow)
            J = rows / max(float(np.max(np.abs(rows))), 1e-300) * rng.normal()
        J_scale, e_scale = (10.0 ** draw(st.integers(*exponents)) for _ in range(2))
        tasks.append((J * J_scale, rng.normal(size=m) * e_scale))
    return tasks


@settings(deadline=None, max_examples=300)
@given(task_stacks())
def test_subordinate_tasks_do_not_disturb_superior_ones(tasks):
    n = tasks[0][0].shape[1]
    dq_all = prioritized_velocity(tasks)
    for k in range(len(tasks) - 1):
        dq_superior = prioritized_velocity(tasks[: k + 1])
        delta = dq_all - dq_superior  # what the subordinates k+1… added
        for J_j, _ in tasks[: k + 1]:
            # Subordinates move only along directions in which each superior J_j has a singular
            # value ≤ rank_tol·‖J_j‖_F (those are counted as free); the rest is rounding in the
            # accumulated Δq and in the orthonormal nullspace basis, a few n·ε relative.
            tol = np.linalg.norm(J_j) * (
                RANK_TOL * np.linalg.norm(delta)
                + 100 * n * EPS * (np.linalg.norm(delta) + np.linalg.norm(dq_superior))
            )
            assert np.linalg.norm(J_j @ delta) <= tol


@settings(deadline=None, max_examples=300)
@given(
    task_stacks(min_tasks=1, exponents=(-150, 150)),
    st.one_of(st.floats(1e-3, 1e3), st.integers(0, 2**32 - 1)),
)
def test_command_is_finite_and_within_limits(tasks, limit):
    n = tasks[0][0].shape[1]
    if isinstance(limit, int):  # a per-joint limit, some joints unlimited
        rng = np.random.default_rng(limit)
        limit = np.where(rng.random(n) < 0.2, np.inf, 10.0 ** rng.uniform(-3, 3, size=n))
    result = prioritized_solve(tasks, v_max=limit)
    assert np.all(np.isfinite(result.velocity))
    assert np.all(np.abs(result.velocity) <= limit)
    assert 0.0 <= result.saturation <= 1.0
    assert np.all(np.isfinite(prioritized_velocity(tasks)))  # unlimited: clamped to float range


@pytest.mark.parametrize(
    ("J_scale", "e_scale"), [(1e300, 1e300), (1e-300, 1e300), (1e300, 1e-300), (5e-324, 1.0)]
)
def test_extreme_magnitudes_stay_finite(J_scale, e_scale):
    rng = np.random.default_rng(0)
    tasks = [(rng.normal(size=(3, 7)) * J_scale, rng.normal(size=3) * e_scale) for _ in range(3)]
    assert np.all(np.isfinite(prioritized_velocity(tasks)))
    assert np.all(np.abs(prioritized_velocity(tasks, v_max=2.0)) <= 2.0)


@st.composite
def well_conditioned_task(draw):
    """One m × n task with singular values in [0.1, 10]·scale, m ≤ n."""
    n = draw(st.integers(3, 16))
    m = draw(st.integers(1, n))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    U = np.linalg.qr(rng.normal(size=(m, m)))[0]
    V = np.linalg.qr(rng.normal(size=(n, m)))[0]
    scale = 10.0 ** draw(st.integers(-8, 8))
    J = scale * (U * rng.uniform(0.1, 10.0, size=m)) @ V.T
    return J, rng.normal(size=m) * 10.0 ** draw(st.integers(-8, 8))


@settings(deadline=None, max_examples=200)
@given(well_conditioned_task())
def test_single_feasible_task_is_solved_exactly(task):
    J, e = task
    result = prioritized_solve([task])
    # σ_min ≥ 0.1·scale lies above ε = damping·‖J‖_F ≤ 1e-3·√16·10·scale: no damping acts, and the
    # least-squares solve of a matrix with condition ≤ 100 is accurate to ~100 ε.
    np.testing.assert_allclose(J @ result.velocity, e, rtol=0, atol=1e-11 * np.linalg.norm(e))
    assert result.ranks[0] == J.shape[0]
    assert result.saturation == 1.0
    # The minimum-norm solution: Δq lies in the row space of J.
    np.testing.assert_allclose(result.velocity, np.linalg.pinv(J) @ e, rtol=1e-9, atol=0)


@settings(deadline=None, max_examples=100)
@given(task_stacks(), st.floats(1e-6, 1e6))
def test_scaling_a_task_changes_nothing(tasks, c):
    k = len(tasks) // 2
    scaled = list(tasks)
    scaled[k] = (c * tasks[k][0], c * tasks[k][1])
    np.testing.assert_allclose(
        prioritized_velocity(scaled), prioritized_velocity(tasks), rtol=1e-6, atol=0
    )


def test_a_single_saturated_level_is_scaled_uniformly():
    rng = np.random.default_rng(1)
    tasks = [(rng.normal(size=(3, 6)), 100 * rng.normal(size=3))]
    free = prioritized_velocity(tasks)
    limited = prioritized_solve(tasks, v_max=0.5)
    assert np.max(np.abs(limited.velocity)) == pytest.approx(0.5)
    np.testing.assert_allclose(limited.velocity, limited.saturation * free, rtol=1e-12)


def test_saturation_gives_superior_levels_the_speed_budget_first():
    """A high-gain subordinate cannot slow a superior task that fits within the limit."""
    rng = np.random.default_rng(1)
    J1, e1 = rng.normal(size=(3, 7)), 0.05 * rng.normal(size=3)
    J2, e2 = rng.normal(size=(2, 7)), 1e3 * rng.normal(size=2)
    alone = prioritized_velocity([(J1, e1)], v_max=0.5)
    both = prioritized_solve([(J1, e1), (J2, e2)], v_max=0.5)
    assert np.max(np.abs(alone)) < 0.5  # the superior task alone is not saturated
    np.testing.assert_allclose(J1 @ both.velocity, e1, atol=1e-12)  # ... and is not slowed
    assert np.max(np.abs(both.velocity)) == pytest.approx(0.5)  # the subordinate uses the rest
    assert 0.0 < both.saturation < 1.0


def test_diagnostics_report_rank_left_to_each_task():
    rng = np.random.default_rng(2)
    J1 = rng.normal(size=(3, 7))
    J1[2] = J1[0]  # rank 2
    J2 = rng.normal(size=(2, 7))
    J3 = np.vstack([J1[1], J2[0]])  # wholly inside the superior tasks' row space
    J4 = rng.normal(size=(6, 7))  # 3 directions left to it
    tasks = [(J1, np.array([1.0, 2.0, 1.0])), (J2, np.ones(2)), (J3, np.ones(2)), (J4, np.ones(6))]
    result = prioritized_solve(tasks)
    np.testing.assert_array_equal(result.ranks, [2, 2, 0, 3])
    assert result.residuals[0] == pytest.approx(0.0, abs=1e-12)  # consistent, feasible
    assert result.residuals[1] == pytest.approx(0.0, abs=1e-12)
    assert result.residuals[2] > 0.1  # a conflicting task is not served


def test_damping_bounds_the_command_near_a_singularity():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1e-9, 0.0]])
    dq = prioritized_velocity([(J, np.array([0.0, 1.0]))], damping=1e-3)
    # σ = 1e-9 lies below ε = 1e-3·‖J‖: gain σ/ε² instead of 1/σ.
    assert np.linalg.norm(dq) <= 1e-9 / (1e-3) ** 2 * 1.01


@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("which", ["J", "e"])
def test_non_finite_input_names_the_task(bad, which):
    tasks = [(np.eye(3), np.ones(3)), (np.ones((1, 3)), np.ones(1)), (np.eye(3), np.ones(3))]
    J, e = (a.copy() for a in tasks[1])
    (J if which == "J" else e)[0, ...] = bad
    tasks[1] = (J, e)
    with pytest.raises(ValueError, match="task 1"):
        prioritized_velocity(tasks)


def test_invalid_limits_are_rejected():
    tasks = [(np.eye(3), np.ones(3))]
    for v_max in (0.0, -1.0, np.nan, np.array([1.0, np.nan, 1.0]), np.ones(4)):
        with pytest.raises(ValueError):
            prioritized_velocity(tasks, v_max=v_max)


@settings(deadline=None, max_examples=200)
@given(task_stacks(), st.sampled_from([None, 0.5]), st.sampled_from([1e-3, [1e-3, 1.0, 1.0, 1.0, 1.0]]))
def test_compiled_path_agrees_with_the_svd_path(tasks, limit, damping):
    """The compiled solve (QR where certified) and the numpy SVD recursion give the same command
    and diagnostics to rounding; where the kernel declines, prioritized_solve is the SVD path."""
    from dexter_drake.control.composers.prioritized import _compiled_solve, _svd_solve, _validated

    jacobians, errors, n = _validated(tasks)
    damping = damping if np.ndim(damping) == 0 else damping[: len(tasks)]
    reference = _svd_solve(jacobians, errors, n, limit, damping, RANK_TOL)
    fast = _compiled_solve(jacobians, errors, limit, damping, RANK_TOL, n)
    if fast is None:
        return
    scale = max(1.0, float(np.abs(reference.velocity).max()))
    np.testing.assert_allclose(fast.velocity, reference.velocity, rtol=0, atol=1e-9 * scale)
    np.testing.assert_array_equal(fast.ranks, reference.ranks)
    assert fast.saturation == pytest.approx(reference.saturation, rel=1e-9, abs=1e-12)


def test_compiled_path_is_taken_when_certified_and_declines_near_a_singularity():
    from dexter_drake.control.composers.prioritized import _compiled_solve, _validated

    rng = np.random.default_rng(5)
    tasks = [(rng.normal(size=(1, 16)), np.ones(1)), (rng.normal(size=(12, 16)), rng.normal(size=12)),
             (rng.normal(size=(1, 16)), np.ones(1)), (rng.normal(size=(1, 16)), np.ones(1))]
    jacobians, errors, n = _validated(tasks)
    assert _compiled_solve(jacobians, errors, 1.0, [1e-3, 1e-3, 1.0, 1.0], RANK_TOL, n) is not None
    J = tasks[1][0].copy()
    J[-1] = J[0] + 1e-9 * rng.normal(size=16)  # σ_min ≈ 1e-9 ‖J‖: below the damping threshold
    jacobians[1] = J
    assert _compiled_solve(jacobians, errors, 1.0, [1e-3, 1e-3, 1.0, 1.0], RANK_TOL, n) is None


def test_settle_damps_the_subordinates_only_where_the_most_superior_task_is_not_met():
    """`limit_clamped_solve(settle=True)`: the plain stack's command, bit for bit, where level 0
    is met; where level 0 gets a fraction s of its desired rate, the subordinates' part is
    scaled by s and level 0's rows are unchanged."""
    from dexter_drake.control.composers.joint_limited import limit_clamped_solve

    rng = np.random.default_rng(3)
    wide = (np.full(4, -10.0), np.full(4, 10.0))
    tasks = [(rng.normal(size=(2, 4)), rng.normal(size=2)), (rng.normal(size=(1, 4)), rng.normal(size=1))]
    plain = limit_clamped_solve(tasks, np.zeros(4), *wide, 0.01)
    settled = limit_clamped_solve(tasks, np.zeros(4), *wide, 0.01, settle=True)
    assert np.array_equal(plain.velocity, settled.velocity)
    # Level 0 asks along a direction its Jacobian cannot move: s = e0ᵀ J0 δ0 / ‖e0‖².
    J0 = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1e-4, 0.0, 0.0]])
    e0 = np.array([0.1, 1.0])
    tasks = [(J0, e0), (np.array([[0.0, 0.0, 1.0, 1.0]]), np.array([1.0]))]
    plain = limit_clamped_solve(tasks, np.zeros(4), *wide, 0.01, damping=[0.05, 1.0])
    settled = limit_clamped_solve(tasks, np.zeros(4), *wide, 0.01, damping=[0.05, 1.0], settle=True)
    top = limit_clamped_solve(tasks[:1], np.zeros(4), *wide, 0.01, damping=0.05).velocity
    s = float(e0 @ (J0 @ top)) / float(e0 @ e0)
    assert 0 < s < 0.05
    np.testing.assert_allclose(settled.velocity, top + s * (plain.velocity - top), atol=1e-15)
    np.testing.assert_allclose(J0 @ settled.velocity, J0 @ plain.velocity, atol=1e-15)


# The hierarchy with inequality levels (`hierarchical_solve`) ---------------------------------

@st.composite
def hierarchies(draw, max_levels=5):
    """2-5 levels on n ∈ [3, 10] joints, most superior first: tasks (well-conditioned, rates in
    10^±2) and bounds levels (a box, or general rows) that all contain q̇ = 0 — so every bounds
    level can be met together; `feasible` tasks ask for J_k x* (x* strictly inside every bound)."""
    n = draw(st.integers(3, 10))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    feasible = draw(st.booleans())
    x_star = rng.uniform(-0.3, 0.3, n)
    levels = []
    for _ in range(draw(st.integers(2, max_levels))):
        if draw(st.booleans()):
            if draw(st.booleans()):
                levels.append(Bounds.box(-rng.uniform(0.5, 2, n), rng.uniform(0.5, 2, n)))
            else:
                m = draw(st.integers(1, 2 * n))
                A = rng.normal(size=(m, n))
                # rows scaled to norms in [0.1, 10]; bounds at ≥ 1.5·|a·x*| + 0.1 around 0
                A *= (10.0 ** rng.uniform(-1, 1, m) / np.linalg.norm(A, axis=1))[:, None]
                reach = 1.5 * np.abs(A @ x_star) + rng.uniform(0.1, 1, m)
                lower = np.where(rng.random(m) < 0.3, -np.inf, -reach)
                levels.append(Bounds(A, lower, reach))
        else:
            m = draw(st.integers(1, min(n, 3)))
            J = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-2, 2)
            e = J @ x_star if feasible else rng.normal(size=m) * 10.0 ** rng.uniform(-2, 2)
            levels.append((J, e))
    return levels, feasible


def _violation(bounds: Bounds, v: np.ndarray) -> float:
    Av = bounds.matrix @ v
    scale = np.linalg.norm(bounds.matrix, axis=1)
    return float(np.max(np.maximum(bounds.lower - Av, Av - bounds.upper) / scale, initial=0.0))


@settings(deadline=None, max_examples=150)
@given(hierarchies())
def test_hierarchy_keeps_every_bound_and_gives_each_level_what_the_levels_above_leave(case):
    """Each level gets what the levels above leave it and the levels below never take it away:
    a level's residual (a task's ‖e − Jq̇‖, a bounds level's violation) in the whole hierarchy is
    that of the hierarchy cut below it. Bounds above every task (all contain 0) are never
    violated; where every level can be met (tasks asking J x*), every row holds."""
    levels, feasible = case
    result = hierarchical_solve(levels, damping=1e-6)
    v = result.velocity
    bound_tol = 1e-8 * max(1.0, float(np.linalg.norm(v)))
    first_task = next((k for k, level in enumerate(levels) if not isinstance(level, Bounds)), len(levels))
    for k, level in enumerate(levels):
        cut = hierarchical_solve(levels[: k + 1], damping=1e-6).residuals[k]
        if isinstance(level, Bounds):
            assert _violation(level, v) <= (0.0 if k < first_task or feasible else
                                            _violation(level, hierarchical_solve(levels[: k + 1],
                                                                                 damping=1e-6).velocity)
                                            ) + bound_tol
            continue
        J, e = level
        tol = 1e-6 * (np.linalg.norm(e) + np.linalg.norm(J) * np.linalg.norm(v))
        assert result.residuals[k] <= cut + tol
        if feasible:
            assert result.residuals[k] <= tol


@settings(deadline=None, max_examples=150)
@given(task_stacks(exponents=(-3, 3)))
def test_hierarchy_without_bounds_is_the_nullspace_composition(tasks):
    """No bounds level: the same q̇ as `prioritized_solve` (no saturation), to rounding."""
    expected = prioritized_solve(tasks).velocity
    got = hierarchical_solve(tasks).velocity
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max()))


def test_an_active_bound_ranks_above_a_task_and_a_subordinate_bound_yields():
    """x0 ≤ 0.5 above the task x0 + x1 = 2 (met with x0 at its bound, x1 = 1.5); a bounds level
    below the task that it contradicts (x1 ≤ 0) is violated as little as the task allows."""
    cap = Bounds(np.array([[1.0, 0.0, 0.0]]), np.array([-np.inf]), np.array([0.5]))
    task = (np.array([[1.0, 1.0, 0.0]]), np.array([2.0]))
    below = Bounds(np.array([[0.0, 1.0, 0.0]]), np.array([-np.inf]), np.array([0.0]))
    result = hierarchical_solve([cap, task, below])
    np.testing.assert_allclose(result.velocity, [0.5, 1.5, 0.0], atol=1e-8)
    assert result.active[0].tolist() == [True] and result.active[2].tolist() == [True]  # beyond it
    assert result.residuals[1] < 1e-8 and abs(result.residuals[2] - 1.5) < 1e-8
    assert result.qps >= 1
    with pytest.raises(ValueError, match="level 1: a lower bound exceeds"):
        hierarchical_solve([task, Bounds(np.eye(3), np.ones(3), np.zeros(3))])
    with pytest.raises(ValueError, match="level 0: J or e contains NaN"):
        hierarchical_solve([(np.ones((1, 3)), np.array([np.nan]))])
