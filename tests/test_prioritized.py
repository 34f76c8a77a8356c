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
@given(task_stacks(), st.sampled_from([None, 0.5]), st.sampled_from([1e-3, [1e-3, 1.0, 1.0, 1.0, 1.0]]),
       st.sampled_from([0.0, 1.0, [1.0, 0.0, 16.0, 0.0, 1.0]]))
def test_compiled_path_agrees_with_the_svd_path(tasks, limit, damping, lm_damping):
    """The compiled solve (QR where certified, Jacobi SVD elsewhere) and the numpy SVD recursion
    give the same command and diagnostics to rounding, with and without the error-scaled damping;
    where the kernel declines, prioritized_solve is the SVD path."""
    from dexter_drake.control.composers.prioritized import _compiled_solve, _svd_solve, _validated

    jacobians, errors, n = _validated(tasks)
    damping = damping if np.ndim(damping) == 0 else damping[: len(tasks)]
    lm_damping = lm_damping if np.ndim(lm_damping) == 0 else lm_damping[: len(tasks)]
    reference = _svd_solve(jacobians, errors, n, limit, damping, RANK_TOL, lm_damping)
    fast = _compiled_solve(jacobians, errors, limit, damping, RANK_TOL, n, lm_damping)
    if fast is None:
        return
    scale = max(1.0, float(np.abs(reference.velocity).max()))
    np.testing.assert_allclose(fast.velocity, reference.velocity, rtol=0, atol=1e-9 * scale)
    np.testing.assert_array_equal(fast.ranks, reference.ranks)
    assert fast.saturation == pytest.approx(reference.saturation, rel=1e-9, abs=1e-12)


def test_compiled_path_covers_near_singular_and_rank_deficient_levels():
    """A level below the damping threshold, one with more rows than free directions and one with
    an error-scaled damping are solved by the kernel (its Jacobi SVD), as the SVD path solves them."""
    from dexter_drake.control.composers.prioritized import _compiled_solve, _svd_solve, _validated

    rng = np.random.default_rng(5)
    tasks = [(rng.normal(size=(1, 16)), np.ones(1)), (rng.normal(size=(12, 16)), rng.normal(size=12)),
             (rng.normal(size=(6, 16)), np.ones(6)), (rng.normal(size=(1, 16)), np.ones(1))]
    jacobians, errors, n = _validated(tasks)
    J = tasks[1][0].copy()
    J[-1] = J[0] + 1e-9 * rng.normal(size=16)  # σ_min ≈ 1e-9 ‖J‖: below the damping threshold
    jacobians[1] = J
    for lm in (0.0, [0.0, 1.0, 0.0, 0.0]):
        fast = _compiled_solve(jacobians, errors, 1.0, [1e-3, 1e-3, 1.0, 1.0], RANK_TOL, n, lm)
        reference = _svd_solve(jacobians, errors, n, 1.0, [1e-3, 1e-3, 1.0, 1.0], RANK_TOL, lm)
        assert fast is not None
        np.testing.assert_allclose(fast.velocity, reference.velocity, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(fast.ranks, reference.ranks)
        assert reference.ranks[1] < 12 and reference.ranks[3] == 0  # rank-deficient; no room left


def test_error_scaled_damping_is_levenberg_marquardt_and_fades_at_the_target():
    """One level with λ: q̇ = Jᵀ(JJᵀ + λ‖e‖²I)⁻¹e (mink's and pink's lm_damping); as e → 0 the
    command tends to the undamped one (relative to ‖e‖), and scaling (J, e) changes nothing."""
    rng = np.random.default_rng(2)
    J, e = rng.normal(size=(3, 7)), rng.normal(size=3)
    for lm in (0.1, 1.0, 16.0):
        expected = J.T @ np.linalg.solve(J @ J.T + lm * (e @ e) * np.eye(3), e)
        got = prioritized_solve([(J, e)], damping=0.0, lm_damping=lm).velocity
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(prioritized_solve([(5 * J, 5 * e)], damping=0.0, lm_damping=lm).velocity,
                                   got, rtol=1e-12)
    tiny = 1e-6 * e
    damped = prioritized_solve([(J, tiny)], damping=0.0, lm_damping=1.0).velocity
    exact = np.linalg.pinv(J) @ tiny
    assert np.linalg.norm(damped - exact) < 1e-9 * np.linalg.norm(exact)
    far = prioritized_solve([(J, e)], damping=0.0, lm_damping=1.0).velocity
    assert np.linalg.norm(far) < np.linalg.norm(np.linalg.pinv(J) @ e)  # damped far from the target


def test_each_level_is_damped_as_its_jacobian_says_unless_given():
    """Jacobians that carry their damping (`LevelJacobian`, as a Primitive publishes them) set
    each level's damping; an explicit damping overrides them; plain arrays are tasks (1e-3)."""
    from dexter_drake.control.primitives.primitive import LevelJacobian

    rng = np.random.default_rng(4)
    J0, e0 = rng.normal(size=(3, 5)), rng.normal(size=3)
    g = rng.normal(size=(1, 5))
    plain = [(J0, e0), (g, np.ones(1))]
    carried = [(LevelJacobian(J0, 1e-3, 2.0), e0), (LevelJacobian(g, 1.0), np.ones(1))]
    explicit = prioritized_solve(plain, damping=[1e-3, 1.0], lm_damping=[2.0, 0.0]).velocity
    np.testing.assert_array_equal(prioritized_solve(carried).velocity, explicit)
    np.testing.assert_array_equal(prioritized_solve(plain).velocity,
                                  prioritized_solve(plain, damping=1e-3, lm_damping=0.0).velocity)
    np.testing.assert_array_equal(prioritized_solve(carried, damping=1e-3, lm_damping=0.0).velocity,
                                  prioritized_solve(plain).velocity)
    bounds_free = hierarchical_solve(carried).velocity
    np.testing.assert_allclose(bounds_free, explicit, rtol=0, atol=1e-12)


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
    """No bounds level: the same q̇ as `prioritized_solve` (no saturation), to rounding, with and
    without the error-scaled damping."""
    for lm in (0.0, 1.0):
        expected = prioritized_solve(tasks, lm_damping=lm).velocity
        got = hierarchical_solve(tasks, lm_damping=lm).velocity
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


def test_a_potential_field_level_keeps_its_direction_where_a_bound_binds_it():
    """A one-row level with damping 1 (a field's projected gradient) under x0 ≤ 0.5: its step is
    the unconstrained one shortened to the bound, not any step that raises the field (the QP of
    a task level, which the same row at damping 1e-3 still gets)."""
    cap = Bounds(np.array([[1.0, 0.0, 0.0]]), np.array([-np.inf]), np.array([0.5]))
    field = (np.array([[2.0, 1.0, 0.0]]), np.array([5.0]))
    free = hierarchical_solve([field], damping=1.0).velocity
    bound = hierarchical_solve([cap, field], damping=[1.0, 1.0]).velocity
    np.testing.assert_allclose(bound, free * (0.5 / free[0]), rtol=1e-12)
    task = hierarchical_solve([cap, field], damping=[1.0, 1e-3]).velocity
    assert task[0] == pytest.approx(0.5, abs=1e-7) and field[0] @ task == pytest.approx(5.0, rel=1e-6)
