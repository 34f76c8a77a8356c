"""Conditioning measures (Eqs. 1-8): analytic gradients against central finite differences."""

import numpy as np
import pytest

from dexter_drake.control import fields as cond
from dexter_drake.dexter.dh import WAM_Q_MAX, WAM_Q_MIN, geometric_jacobian

N_SAMPLES = 1000
STEP = 1e-6
RTOL = 1e-6
# Central differences with step h carry a rounding error of ~ε|f|/h ≈ 2e-10|f| (the truncation
# error h²|f'''| is far below it). Measuring the error relative to max(‖g_fd‖, 1e-3|f|) leaves an
# absolute allowance of 1e-9|f| where the gradient itself is ~0 — five times that noise, no more.
VALUE_FLOOR = 1e-3


def central_difference(f, x, h=STEP):
    """∂f/∂x_i by central differences, for f returning a scalar or an array."""
    return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])


def assert_gradient(g, g_fd, value):
    floor = max(np.linalg.norm(g_fd), VALUE_FLOOR * abs(value))
    assert np.linalg.norm(g - g_fd) <= RTOL * floor, (g, g_fd)


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(20070607)


def wam_samples(rng, n=N_SAMPLES):
    return rng.uniform(WAM_Q_MIN, WAM_Q_MAX, size=(n, 7))


def test_kappa_is_product_of_singular_values(rng):
    for _ in range(20):
        A = rng.normal(size=(3, 5))
        assert cond.kappa(A) == pytest.approx(np.sqrt(np.linalg.det(A @ A.T)), rel=1e-12)
        axes, directions = cond.ellipsoid(A)
        np.testing.assert_allclose(axes, np.linalg.svd(A, compute_uv=False), rtol=1e-12)
        np.testing.assert_allclose(directions.T @ directions, np.eye(3), atol=1e-12)
        for axis, direction in zip(axes, directions.T, strict=True):
            # Each axis is an eigenpair of A Aᵀ (Fig. 1).
            np.testing.assert_allclose(A @ A.T @ direction, axis**2 * direction, atol=1e-10)


@pytest.mark.parametrize(
    "A",
    [
        np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]]),  # duplicate (scaled) rows
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),  # a zero row
        np.zeros((6, 7)),
        np.ones((4, 2)),  # tall: A Aᵀ is singular
    ],
)
def test_kappa_of_rank_deficient_matrix_is_zero(A):
    assert cond.kappa(A) == 0.0
    gradient = cond.kappa_gradient(A, np.ones((3, *A.shape)))
    assert np.all(np.isfinite(gradient))


def test_kappa_gradient_is_finite_at_a_wam_singularity():
    q = np.zeros(7)  # stretched out, J2 and J4 at zero: rank-deficient Jacobian
    J = geometric_jacobian(q)
    assert cond.manipulability(J) == 0.0
    assert np.all(np.isfinite(cond.manipulability_gradient(J, cond.revolute_chain_hessian(J))))


def test_revolute_chain_hessian_matches_finite_differences(rng):
    for q in wam_samples(rng, 200):
        H = cond.revolute_chain_hessian(geometric_jacobian(q))
        H_fd = central_difference(geometric_jacobian, q)
        np.testing.assert_allclose(H, H_fd, rtol=0, atol=1e-8)


def test_revolute_chain_hessian_ignores_joints_outside_the_chain(rng):
    q = rng.uniform(WAM_Q_MIN, WAM_Q_MAX)
    J = geometric_jacobian(q)
    J_padded = np.zeros((6, 10))
    chain = [0, 2, 3, 5, 6, 8, 9]  # three joints of some other limb interleaved, zero columns
    J_padded[:, chain] = J
    H_padded = cond.revolute_chain_hessian(J_padded)
    H = cond.revolute_chain_hessian(J)
    np.testing.assert_allclose(H_padded[np.ix_(chain, range(6), chain)], H)
    others = [1, 4, 7]
    assert not H_padded[others].any() and not H_padded[:, :, others].any()


def test_manipulability_gradient_matches_finite_differences(rng):
    def manipulability(q):
        return cond.manipulability(geometric_jacobian(q))

    for q in wam_samples(rng):
        J = geometric_jacobian(q)
        g = cond.manipulability_gradient(J, cond.revolute_chain_hessian(J))
        assert_gradient(g, central_difference(manipulability, q), manipulability(q))


def test_manipulability_gradient_from_jacobian_equals_hessian_contraction(rng):
    for q in wam_samples(rng):
        J = geometric_jacobian(q)
        g = cond.manipulability_gradient(J, cond.revolute_chain_hessian(J))
        g_direct = cond.manipulability_gradient_from_jacobian(J)
        assert np.abs(g_direct - g).max() <= 1e-12 * np.abs(g).max(), (g_direct, g)


def test_manipulability_gradient_from_jacobian_of_a_padded_or_singular_chain(rng):
    J = geometric_jacobian(rng.uniform(WAM_Q_MIN, WAM_Q_MAX))
    chain = [0, 2, 3, 5, 6, 8, 9]  # other joints interleaved as zero columns
    J_padded = np.zeros((6, 10))
    J_padded[:, chain] = J
    g_padded = cond.manipulability_gradient_from_jacobian(J_padded)
    np.testing.assert_allclose(g_padded[chain], cond.manipulability_gradient_from_jacobian(J),
                               rtol=1e-12, atol=0)
    assert not g_padded[[1, 4, 7]].any()
    J0 = geometric_jacobian(np.zeros(7))  # rank-deficient: the SVD branch of kappa_weight
    np.testing.assert_allclose(cond.manipulability_gradient_from_jacobian(J0),
                               cond.manipulability_gradient(J0, cond.revolute_chain_hessian(J0)),
                               rtol=0, atol=1e-15)
    assert not cond.manipulability_gradient_from_jacobian(np.ones((6, 4))).any()  # tall: κ ≡ 0


def stereo_pair_2d(rng):
    """Two cameras in the pan plane, a random baseline apart, around a random head position."""
    baseline = rng.uniform(0.05, 0.3)
    centre = rng.uniform(-0.2, 0.2, size=2)
    return centre + np.array([[-baseline / 2, 0.0], [baseline / 2, 0.0]])


def test_localizability_2d_gradient_matches_finite_differences(rng):
    for _ in range(N_SAMPLES):
        cameras = stereo_pair_2d(rng)
        p = rng.uniform([-1.0, 0.3], [1.0, 2.0])

        def mol(x, cameras=cameras):
            return cond.localizability_2d(x, cameras)

        g = cond.localizability_2d_gradient(p, cameras)
        assert_gradient(g, central_difference(mol, p), mol(p))


def test_localizability_2d_falls_as_baseline_over_depth_cubed():
    baseline = 0.12
    cameras = np.array([[-baseline / 2, 0.0], [baseline / 2, 0.0]])
    depths = np.array([0.5, 0.75, 1.0, 1.5, 2.0])
    mol = np.array([cond.localizability_2d([0.0, d], cameras) for d in depths])
    np.testing.assert_allclose(mol, [cond.mol_2d_ahead(d, baseline) for d in depths], rtol=1e-12)
    assert np.all(np.diff(mol) < 0)
    np.testing.assert_allclose(mol * depths**3 / baseline, 1.0, rtol=4 * (baseline / 0.5) ** 2)
    # Table I's depth ratios: 100 cm → 50 cm multiplies the MoL by about 2³.
    assert mol[2] / mol[0] == pytest.approx(0.5**3, rel=0.05)


def test_localization_covariance_2d_is_radially_elongated():
    cameras = np.array([[-0.06, 0.0], [0.06, 0.0]])
    semi_axes, directions = cond.ellipsoid(
        np.linalg.cholesky(cond.localization_covariance_2d([0.0, 1.0], cameras))
    )
    assert semi_axes[0] > 10 * semi_axes[1]
    assert abs(directions[1, 0]) == pytest.approx(1.0)  # the long axis is the depth axis z


def random_rotation(rng):
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def stereo_head_3d(rng):
    """Two parallel cameras a random baseline apart along the head's x axis, random head pose."""
    R_WH, p_WH = random_rotation(rng), rng.uniform(-1.0, 1.0, size=3)
    baseline = rng.uniform(0.05, 0.3)
    return R_WH, p_WH, [(R_WH, p_WH + R_WH @ [s * baseline / 2, 0.0, 0.0]) for s in (-1, 1)]


def test_localizability_3d_gradient_matches_finite_differences(rng):
    for _ in range(N_SAMPLES):
        R_WH, p_WH, cameras = stereo_head_3d(rng)
        p_W = p_WH + R_WH @ rng.uniform([-0.4, -0.4, 0.4], [0.4, 0.4, 2.0])

        def mol(x, cameras=cameras):
            return cond.localizability_3d(x, cameras)

        g = cond.localizability_3d_gradient(p_W, cameras)
        assert_gradient(g, central_difference(mol, p_W), mol(p_W))


def test_image_angle_jacobian_matches_finite_differences(rng):
    for _ in range(50):
        _, p_WH, cameras = stereo_head_3d(rng)
        p_W = p_WH + rng.uniform(-1.0, 1.0, size=3)
        G_fd = central_difference(lambda x, c=cameras: cond.image_angles(x, c), p_W).T
        np.testing.assert_allclose(cond.image_angle_jacobian(p_W, cameras), G_fd, atol=1e-7)


def test_localizability_3d_falls_with_depth():
    cameras = [(np.eye(3), np.array([s * 0.06, 0.0, 0.0])) for s in (-1, 1)]
    depths = np.array([0.5, 0.75, 1.0, 1.5])
    mol = np.array([cond.localizability_3d([0.0, 0.1, d], cameras) for d in depths])
    assert np.all(np.diff(mol) < 0)
    covariance = cond.localization_covariance_3d([0.0, 0.0, 1.0], cameras)
    assert np.argmax(np.diag(covariance)) == 2  # depth is the worst-localized direction


def test_rom_gradient_matches_finite_differences(rng):
    def c_rom(q):
        return cond.rom_potential(q, WAM_Q_MIN, WAM_Q_MAX)

    for q in wam_samples(rng):
        g = cond.rom_gradient(q, WAM_Q_MIN, WAM_Q_MAX)
        assert_gradient(g, central_difference(c_rom, q), c_rom(q))


def test_rom_potential_is_minimal_at_the_range_centre(rng):
    centre = 0.5 * (WAM_Q_MIN + WAM_Q_MAX)
    np.testing.assert_allclose(centre[[3, 4]], [1.1, -1.76])  # WAM J4 and J5 (docs/design.md)
    assert cond.rom_potential(centre, WAM_Q_MIN, WAM_Q_MAX) == pytest.approx(-7.0)
    np.testing.assert_allclose(cond.rom_gradient(centre, WAM_Q_MIN, WAM_Q_MAX), 0.0, atol=1e-15)
    for q in wam_samples(rng, 100):
        assert cond.rom_potential(q, WAM_Q_MIN, WAM_Q_MAX) > -7.0
        # −dc/dq (Eq. 8) points toward the centre on every joint.
        step = -cond.rom_gradient(q, WAM_Q_MIN, WAM_Q_MAX)
        assert np.all(step * (centre - q) >= 0)


@pytest.mark.parametrize("sigma_min", [1e-1, 1e-3, 1e-5, 1e-7, 1e-10])
def test_kappa_gradient_across_conditioning(rng, sigma_min):
    """Whichever path kappa_gradient takes (explicit inverse when well conditioned, SVD otherwise)
    it equals Σ_ab W_ab B_ab with W = U diag(Π_{j≠l} σ_j) Vᵀ, evaluated here from its definition."""
    U = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    V = np.linalg.qr(rng.normal(size=(7, 6)))[0]
    sigma = np.append(np.geomspace(1.0, 0.1, 5), sigma_min)
    B = rng.normal(size=(5, 6, 7))
    others = np.array([np.prod(np.delete(sigma, l)) for l in range(6)])
    expected = np.einsum("ab,iab->i", (U * others) @ V.T, B)
    g = cond.kappa_gradient((U * sigma) @ V.T, B)
    np.testing.assert_allclose(g, expected, rtol=1e-6, atol=1e-12 * np.linalg.norm(expected))
