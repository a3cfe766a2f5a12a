"""The AOSC parameterisations (acpp_drake.adaptation) and task kinematics against numpy.

References are independent of the module: the planar arm's analytic kinematics and inertia matrices
(ERRATA B7), ``CalcMassMatrix`` / ``CalcGravityGeneralizedForces`` of the plant, and eqs (5), (16), (17),
(27)-(30) of Tee & Yan coded directly.
"""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RotationalInertia, SpatialInertia

from acpp_drake import adaptation as parameters
from acpp_drake import arms
from acpp_drake.adaptation import task_kinematics

ARM3_SPATIAL = Path(__file__).resolve().parent / "data" / "arm3_spatial.urdf"
PLANAR3_TRUE = {
    "planar3_link_1.Izz": 1.5,
    "planar3_link_2.mass": 0.5,
    "planar3_link_2.Izz": 1.0,
    "planar3_link_3.mass": 0.5,
    "planar3_link_3.Izz": 0.5,
}


# ---------------------------------------------------------------------------------------------------------
# Independent references
# ---------------------------------------------------------------------------------------------------------


def planar_kinematics(q, v):
    """Analytic x, J, Jdot v of the planar 3-link arm with unit links (rows x, y)."""
    theta, omega = np.cumsum(q), np.cumsum(v)
    c, s = np.cos(theta), np.sin(theta)
    x = np.array([c.sum(), s.sum()])
    # Column j: sum over links k >= j of d/dtheta_k of (cos, sin).
    J = np.array([[-s[j:].sum() for j in range(3)], [c[j:].sum() for j in range(3)]])
    Jdot_v = -np.array([(c * omega**2).sum(), (s * omega**2).sum()])
    return x, J, Jdot_v


def planar_basis(q):
    """Analytic ``M_k`` of planar3 in the order of PLANAR3_TRUE (CoMs at the proximal joints, ERRATA B7)."""
    theta = np.cumsum(q)
    c, s = np.cos(theta), np.sin(theta)

    def joint_jacobian(k):  # position of joint k (0-based), the CoM of link k
        J = np.zeros((2, 3))
        for i in range(k):  # the joint position sums the links before it
            J[:, : i + 1] += np.array([[-s[i]], [c[i]]])
        return J

    def rotation(k):
        w = np.zeros(3)
        w[: k + 1] = 1.0
        return np.outer(w, w)

    J2, J3 = joint_jacobian(1), joint_jacobian(2)
    return np.array([rotation(0), J2.T @ J2, rotation(1), J3.T @ J3, rotation(2)])


def jbar_reference(M, J):
    """Eq (5): ``M^-1 J^T (J M^-1 J^T)^-1``."""
    Minv = np.linalg.inv(M)
    return Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)


def d_eq17(M, J):
    """Eq (17): ``d = det(J adj(M) J^T)`` (correct, ERRATA B1)."""
    adjM = np.linalg.det(M) * np.linalg.inv(M)
    return np.linalg.det(J @ adjM @ J.T)


def d_property4(M, J):
    """Property 4 / eq (16), as printed: ``det(M)^(n-1) det(J J^T)`` (wrong for m < n, ERRATA B1)."""
    return np.linalg.det(M) ** (M.shape[0] - 1) * np.linalg.det(J @ J.T)


def d_b2(M, J):
    """ERRATA B2 for n = m + 1: ``det(J J^T) nv^T M nv``, ``nv`` the cross product of J's rows (m = 2)."""
    nv = np.cross(J[0], J[1])
    return np.linalg.det(J @ J.T) * nv @ M @ nv


def vertical_planar3() -> MultibodyPlant:
    """planar3 with horizontal joint axes (y): the arm moves in the x-z plane and gravity does work."""
    text = arms.model_file("planar3").read_text().replace('axis xyz="0 0 1"', 'axis xyz="0 1 0"')
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.Finalize()
    return plant


@pytest.fixture(scope="module")
def planar3():
    return arms.make_control_plant("planar3")


@pytest.fixture(scope="module")
def planar3_regressors(planar3):
    return parameters.OperationalSpaceRegressors(planar3, "planar3_tip", (0, 1))


@pytest.fixture(scope="module")
def vertical_regressors():
    return parameters.OperationalSpaceRegressors(vertical_planar3(), "planar3_tip", (0, 2))


@pytest.fixture(scope="module")
def spatial_regressors():
    """A 3-DoF spatial arm with off-axis CoMs, products of inertia, rotor inertia and gravity doing work."""
    return parameters.OperationalSpaceRegressors(arms.make_true_plant(ARM3_SPATIAL), "arm3_link_3", (0, 2))


@pytest.fixture
def arm(request):
    return request.getfixturevalue(f"{request.param}_regressors")


ARMS = pytest.mark.parametrize("arm", ["planar3", "vertical", "spatial"], indirect=True)


def random_states(count, seed, n=3):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)) for _ in range(count)]


# ---------------------------------------------------------------------------------------------------------
# b) Inertial parameter basis
# ---------------------------------------------------------------------------------------------------------


def test_planar3_parameters_are_the_five_of_the_paper(planar3):
    basis = parameters.InertialParameterBasis(planar3)
    assert dict(zip(basis.parameter_names, basis.pi_true)) == pytest.approx(PLANAR3_TRUE, rel=1e-12)
    assert basis.num_parameters == 5 and parameters.KNOWN_PARAMETER not in basis.parameter_names
    assert basis.gravity_parameters.size == 0  # vertical axes: gravity does no work


@pytest.mark.parametrize(
    "make",
    [
        lambda: arms.make_control_plant("planar3"),
        lambda: arms.make_control_plant("lbr4p"),
        lambda: arms.make_true_plant("lbr4p"),
        vertical_planar3,
        lambda: arms.make_true_plant(ARM3_SPATIAL),
    ],
    ids=["planar3", "lbr4p-control", "lbr4p-true", "planar3-vertical", "arm3-spatial"],
)
def test_basis_sums_to_mass_matrix_and_is_psd(make):
    plant = make()
    basis = parameters.InertialParameterBasis(plant)
    context = plant.CreateDefaultContext()
    n = plant.num_velocities()
    for q, _ in random_states(8, 11, n):
        plant.SetPositions(context, q)
        M_k = basis.matrices(context)
        M = plant.CalcMassMatrix(context)
        np.testing.assert_allclose(np.einsum("k,kij->ij", basis.pi_true, M_k), M, rtol=0, atol=1e-12 * np.abs(M).max())
        np.testing.assert_allclose(M_k, np.transpose(M_k, (0, 2, 1)), atol=1e-14)
        # ERRATA B3: every mass / rotational-inertia matrix is PSD (the "known" one need not be).
        inertial = [k for k, name in enumerate(basis.parameter_names) if name != parameters.KNOWN_PARAMETER]
        assert np.linalg.eigvalsh(M_k[inertial]).min() > -1e-12


@pytest.mark.parametrize(
    "make",
    [
        lambda: arms.make_control_plant("planar3"),
        lambda: arms.make_true_plant("lbr4p"),
        lambda: arms.make_true_plant(ARM3_SPATIAL),
    ],
    ids=["planar3", "lbr4p-true", "arm3-spatial"],
)
def test_basis_products_equal_the_matrices_times_u(make):
    """``products`` never forms an M_k: compare with the matrices (incl. the "known" one of the LBR4+)."""
    plant = make()
    basis = parameters.InertialParameterBasis(plant)
    context = plant.CreateDefaultContext()
    n = plant.num_velocities()
    for q, u in random_states(5, 17, n):
        plant.SetPositions(context, q)
        M_k = basis.matrices(context)
        rows, values = basis.products(context, u)
        scale = np.abs(M_k).max() * (u @ u)
        np.testing.assert_allclose(rows, M_k @ u, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(values, M_k @ u @ u, rtol=0, atol=1e-13 * scale)
        inertial = [k for k, name in enumerate(basis.parameter_names) if name != parameters.KNOWN_PARAMETER]
        assert np.all(values[inertial] >= 0.0)  # sums of squares (B3)


def test_planar3_basis_equals_analytic_matrices(planar3):
    basis = parameters.InertialParameterBasis(planar3)
    context = planar3.CreateDefaultContext()
    order = [basis.parameter_names.index(name) for name in PLANAR3_TRUE]
    for q, _ in random_states(5, 3):
        planar3.SetPositions(context, q)
        np.testing.assert_allclose(basis.matrices(context)[order], planar_basis(q), atol=1e-12)


def test_lbr4p_basis_drops_the_fixed_base_and_puts_rotor_inertia_in_known():
    control, true = arms.make_control_plant("lbr4p"), arms.make_true_plant("lbr4p")
    basis_c, basis_t = parameters.InertialParameterBasis(control), parameters.InertialParameterBasis(true)
    assert basis_c.parameter_names == basis_t.parameter_names
    assert not any(name.startswith("lbr4p_link_0.") for name in basis_c.parameter_names)
    assert basis_c.parameter_names[-1] == parameters.KNOWN_PARAMETER and basis_c.pi_true[-1] == 1.0
    q = np.random.default_rng(5).uniform(-2, 2, 7)
    context_c, context_t = control.CreateDefaultContext(), true.CreateDefaultContext()
    control.SetPositions(context_c, q)
    true.SetPositions(context_t, q)
    known_difference = basis_t.matrices(context_t)[-1] - basis_c.matrices(context_c)[-1]
    np.testing.assert_allclose(known_difference, np.diag(arms.true_reflected_inertia("lbr4p")), atol=1e-15)
    np.testing.assert_array_equal(basis_t.matrices(context_t)[:-1], basis_c.matrices(context_c)[:-1])


# ---------------------------------------------------------------------------------------------------------
# a) Task kinematics and c) the n = m + 1 parameterisation
# ---------------------------------------------------------------------------------------------------------


def test_task_kinematics_equal_analytic_planar_arm(planar3_regressors):
    for q, v in random_states(5, 7):
        planar3_regressors.set_state(q, v)
        x, J, Jdot_v = planar_kinematics(q, v)
        np.testing.assert_allclose(planar3_regressors.x, x, atol=1e-13)
        np.testing.assert_allclose(planar3_regressors.J, J, atol=1e-13)
        np.testing.assert_allclose(
            planar3_regressors.kinematics.bias_acceleration(planar3_regressors.context), Jdot_v, atol=1e-12
        )


def test_null_vector_spans_ker_J_with_norm_det_JJt(planar3_regressors):
    for q, v in random_states(10, 8):
        planar3_regressors.set_state(q, v)
        J, nv = planar3_regressors.J, planar3_regressors.nv
        np.testing.assert_allclose(J @ nv, 0.0, atol=1e-13)
        assert nv @ nv == pytest.approx(np.linalg.det(J @ J.T), rel=1e-12, abs=1e-13)
    rng = np.random.default_rng(9)
    for m in (1, 2, 3, 4):
        J = rng.normal(size=(m, m + 1))
        nv = task_kinematics.generalized_cross_product(J)
        np.testing.assert_allclose(J @ nv, 0.0, atol=1e-12)
        assert nv @ nv == pytest.approx(np.linalg.det(J @ J.T), rel=1e-12)
        x = rng.normal(size=m + 1)
        assert x @ nv == pytest.approx(np.linalg.det(np.vstack([x, J])), rel=1e-12)


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_adjugate(m):
    rng = np.random.default_rng(m)
    A = rng.normal(size=(m, m))
    np.testing.assert_allclose(task_kinematics.adjugate(A), np.linalg.det(A) * np.linalg.inv(A), atol=1e-12)
    if m > 1:
        singular = A.copy()
        singular[-1] = singular[0]
        np.testing.assert_allclose(singular @ task_kinematics.adjugate(singular), 0.0, atol=1e-12)


@ARMS
def test_psi_d_nonnegative_and_d_positive(arm):
    psd = np.array([name != parameters.KNOWN_PARAMETER for name in arm.parameter_names])
    for q, v in random_states(20, 12):
        arm.set_state(q, v)
        psi_d = arm.psi_d()
        assert psi_d.shape == (arm.num_parameters,)
        assert psi_d[psd].min() >= 0.0  # ERRATA B3 (the "known" entry may have either sign)
        d = psi_d @ arm.pi_true
        assert d > 0.0
        M = arm.plant.CalcMassMatrix(arm.context)
        assert d == pytest.approx(d_b2(M, arm.J), rel=1e-12)
        assert d == pytest.approx(arm.d(arm.pi_true), rel=1e-14)


def test_psi_d_at_a_kinematic_singularity(planar3_regressors):
    planar3_regressors.set_state(np.array([0.4, 0.0, 0.0]), np.zeros(3))  # arm stretched: rank J = 1
    psi_d = planar3_regressors.psi_d()
    assert psi_d.min() >= 0.0 and psi_d @ planar3_regressors.pi_true < 1e-20


@ARMS
def test_jbar_rebuilt_from_psi_n_and_psi_d_equals_eq5(arm):
    n, m, pi = arm.num_velocities, arm.num_task, arm.pi_true
    for q, v in random_states(10, 13):
        arm.set_state(q, v)
        J = arm.J
        if arm.kinematics.frame.name() == "planar3_tip" and arm.kinematics.task_rows == (0, 1):
            J = planar_kinematics(q, v)[1]  # the analytic Jacobian where there is one
            np.testing.assert_allclose(arm.J, J, atol=1e-13)
        M = arm.plant.CalcMassMatrix(arm.context)
        # Row i of Jbar_n is Jbar_n^T e_i = psi_n(q, e_i) pi (eq 15).
        jbar_n = np.array([arm.psi_n(np.eye(n)[i]) @ pi for i in range(n)])
        assert arm.psi_n(np.eye(n)[0]).shape == (m, arm.num_parameters)
        expected = jbar_reference(M, J)
        np.testing.assert_allclose(jbar_n / (arm.psi_d() @ pi), expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(arm.jbar_n(pi), jbar_n, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(arm.jbar_estimate(pi, pi), expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(arm.jbar_true(), expected, rtol=1e-9, atol=1e-12)
        # An arbitrary rho: psi_n(q, rho) pi = Jbar_n^T rho.
        rho = np.random.default_rng(1).normal(size=n)
        np.testing.assert_allclose(arm.psi_n(rho) @ pi, jbar_n.T @ rho, rtol=1e-12, atol=1e-13)
        # The matrix-free products the controller uses.
        nu = np.random.default_rng(3).normal(size=m)
        np.testing.assert_allclose(arm.psi_n_times(rho, pi), arm.psi_n(rho) @ pi, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(arm.psi_n_transpose_times(rho, nu), arm.psi_n(rho).T @ nu, rtol=1e-12, atol=1e-13)
        # psi_n is linear in pi: another parameter vector gives d * Jbar of its own mass matrix.
        pi_other = pi * np.random.default_rng(2).uniform(0.5, 1.5, pi.size)
        M_other = arm.mass_matrix(pi_other)
        np.testing.assert_allclose(
            np.array([arm.psi_n(np.eye(n)[i]) @ pi_other for i in range(n)]),
            d_b2(M_other, J) * jbar_reference(M_other, J),
            rtol=1e-9,
            atol=1e-12,
        )


def test_property4_is_not_a_valid_denominator(planar3):
    """ERRATA B1: eq (16) scales as k^(n(n-1)), the true d of eq (17) as k^(m(n-1)); only B2's d linearises."""
    n, m, k = 3, 2, 1.7
    context = planar3.CreateDefaultContext()
    links = [planar3.GetBodyByName(f"planar3_link_{i}") for i in (1, 2, 3)]
    rng = np.random.default_rng(21)

    def mass_matrix(masses, izz):
        for body, mass, inertia in zip(links, masses, izz):
            central = RotationalInertia(inertia, inertia, inertia)
            inertia_B = SpatialInertia.MakeFromCentralInertia(mass, np.zeros(3), central)
            body.SetSpatialInertiaInBodyFrame(context, inertia_B)
        return planar3.CalcMassMatrix(context)

    for q, v in random_states(5, 22):
        planar3.SetPositions(context, q)
        J = planar_kinematics(q, v)[1]
        set_a = (rng.uniform(0.2, 1, 3), rng.uniform(0.2, 2, 3))
        set_b = (rng.uniform(0.2, 1, 3), rng.uniform(0.2, 2, 3))
        M_a, M_b = mass_matrix(*set_a), mass_matrix(*set_b)
        M_ab = mass_matrix(set_a[0] + set_b[0], set_a[1] + set_b[1])
        np.testing.assert_allclose(M_ab, M_a + M_b, rtol=1e-12)  # M is linear in the parameters

        # Eq (17) is right: it is the denominator of eq (5); it scales as k^(m(n-1)).
        d17 = d_eq17(M_a, J)
        adjM = np.linalg.det(M_a) * np.linalg.inv(M_a)
        S = J @ adjM @ J.T
        np.testing.assert_allclose(jbar_reference(M_a, J) * d17, adjM @ J.T @ (d17 * np.linalg.inv(S)), rtol=1e-10)
        assert d_eq17(k * M_a, J) / d17 == pytest.approx(k ** (m * (n - 1)), rel=1e-10)
        # Property 4 (eq 16) is a different function: it scales as k^(n(n-1)) and differs from eq (17).
        assert d_property4(k * M_a, J) / d_property4(M_a, J) == pytest.approx(k ** (n * (n - 1)), rel=1e-10)
        assert abs(k ** (n * (n - 1)) - k ** (m * (n - 1))) > 1.0
        assert abs(d_property4(M_a, J) / d17 - 1.0) > 1e-3
        # Eq (17) is det(M)^(m-1) nv^T M nv: a polynomial of degree m^2, not linear either.
        nv = np.cross(J[0], J[1])
        assert d17 == pytest.approx(np.linalg.det(M_a) ** (m - 1) * nv @ M_a @ nv, rel=1e-10)

        # d_prop4 * Jbar is not linear in the parameters; B2's d * Jbar (= Jbar_n) is.
        def numerator(d_fn, M, J=J):
            return d_fn(M, J) * jbar_reference(M, J)

        sum_p4 = numerator(d_property4, M_a) + numerator(d_property4, M_b)
        assert np.abs(numerator(d_property4, M_ab) - sum_p4).max() > 1e-3 * np.abs(sum_p4).max()
        sum_b2 = numerator(d_b2, M_a) + numerator(d_b2, M_b)
        np.testing.assert_allclose(numerator(d_b2, M_ab), sum_b2, rtol=1e-9, atol=1e-12 * np.abs(sum_b2).max())
        assert d_b2(k * M_a, J) == pytest.approx(k * d_b2(M_a, J), rel=1e-12)


def test_no_gravity_regressor_on_a_horizontal_arm(planar3_regressors):
    assert not planar3_regressors.has_gravity and planar3_regressors.psi_g().shape == (2, 0)
    assert planar3_regressors.gravity_parameters(planar3_regressors.pi_true).shape == (0,)


@pytest.mark.parametrize("arm", ["vertical", "spatial"], indirect=True)
def test_gravity_regressor(arm):
    assert arm.has_gravity
    pi = arm.pi_true
    for q, v in random_states(6, 31):
        arm.set_state(q, v)
        G = -arm.plant.CalcGravityGeneralizedForces(arm.context)
        assert np.abs(G).max() > 0.1
        np.testing.assert_allclose(pi @ arm.gravity_vectors(), G, atol=1e-12)
        M = arm.plant.CalcMassMatrix(arm.context)
        jbar_n = d_b2(M, arm.J) * jbar_reference(M, arm.J)
        psi_g, phi_g = arm.psi_g(), arm.gravity_parameters(pi)
        assert psi_g.shape == (2, len(arm.gravity_parameter_names)) == (2, phi_g.size)
        np.testing.assert_allclose(psi_g @ phi_g, jbar_n.T @ G, rtol=1e-9, atol=1e-10)


def test_vertical_and_spatial_parameter_sets(vertical_regressors, spatial_regressors):
    names = vertical_regressors.parameter_names
    assert "planar3_link_2.Iyy" in names and "planar3_link_2.Izz" not in names  # axes along y now
    assert spatial_regressors.parameter_names[-1] == parameters.KNOWN_PARAMETER  # products + rotor inertia


# ---------------------------------------------------------------------------------------------------------
# d) Robust regressor, eqs (28)-(30)
# ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n, m", [(3, 2), (4, 3), (2, 1)])
def test_robust_regressor_reproduces_eq28_forms(n, m):
    rng = np.random.default_rng(40 + n)
    qdot, nu, alphadot = rng.normal(size=n), rng.normal(size=m), rng.normal(size=m)
    psi = parameters.robust_regressor(nu, qdot, alphadot)
    L = m * m * n + m * n * (n + 1) // 2 + m * (m + 1) // 2
    assert psi.shape == (m, L) and parameters.num_robust_parameters(n, m) == L
    if (n, m) == (3, 2):
        assert L == 27  # ERRATA B6

    # A_ij = qdot^T a_ij (eq 27); A nu = psi_A theta_A with theta_A = (a_11, ..., a_1m, a_21, ..., a_mm).
    a = rng.normal(size=(m, m, n))
    A = np.einsum("ijk,k->ij", a, qdot)
    np.testing.assert_allclose(parameters.psi_A(nu, qdot) @ a.reshape(-1), A @ nu, rtol=1e-12)

    # B_ij = qdot^T b_ij (B is m x n): (B qdot)_i = qdot^T Q_i qdot, theta_B per row = (Q_jj, Q_jk + Q_kj).
    b = rng.normal(size=(m, n, n))
    B = np.einsum("ijk,k->ij", b, qdot)
    iu, ju = np.triu_indices(n, 1)
    theta_B = np.concatenate([np.concatenate([np.diag(Q), Q[iu, ju] + Q[ju, iu]]) for Q in b])
    np.testing.assert_allclose(parameters.psi_B(qdot, m) @ theta_B, B @ qdot, rtol=1e-12)

    # Symmetric Mbar, theta_C = upper triangle in row order (11, 12, ..., 1m, 22, ..., mm).
    S = rng.normal(size=(m, m))
    Mbar = S + S.T
    theta_C = np.array([Mbar[i, j] for i in range(m) for j in range(i, m)])
    np.testing.assert_allclose(parameters.psi_C(alphadot) @ theta_C, Mbar @ alphadot, rtol=1e-12)

    theta = np.concatenate([a.reshape(-1), theta_B, theta_C])
    np.testing.assert_allclose(psi @ theta, A @ nu + B @ qdot + Mbar @ alphadot, rtol=1e-12)


@pytest.mark.parametrize("n, m", [(3, 2), (4, 3), (2, 1), (7, 6)])
def test_robust_products_equal_the_explicit_regressor(n, m):
    rng = np.random.default_rng(50 + n)
    for scale in (1.0, 1e-3, 30.0):
        qdot, nu, alphadot = scale * rng.normal(size=n), scale * rng.normal(size=m), scale * rng.normal(size=m)
        psi = parameters.robust_regressor(nu, qdot, alphadot)
        w = psi.T @ nu
        w_norm, psi_w = parameters.robust_products(nu, qdot, alphadot)
        np.testing.assert_allclose(w_norm, np.linalg.norm(w), rtol=1e-12)
        np.testing.assert_allclose(psi_w, psi @ w, rtol=1e-12, atol=1e-14 * np.abs(psi @ w).max())
    assert parameters.robust_products(np.zeros(m), qdot, alphadot)[0] == 0.0


def test_psi_C_layout_matches_eq30():
    alphadot = np.array([1.0, 2.0, 3.0])
    expected = np.array(
        [
            [1, 2, 3, 0, 0, 0],  # alphadot^T
            [0, 1, 0, 2, 3, 0],  # alphadot_1 (3e_2), alphadot_{2:3}^T
            [0, 0, 1, 0, 2, 3],  # alphadot_1 (3e_3), alphadot_2 (2e_2), alphadot_3
        ],
        dtype=float,
    )
    np.testing.assert_array_equal(parameters.psi_C(alphadot), expected)


# ---------------------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------------------


def test_bad_input(planar3, planar3_regressors):
    with pytest.raises(ValueError, match="task_rows"):  # n = 7, m = 3
        parameters.OperationalSpaceRegressors(arms.make_control_plant("lbr4p"), "lbr4p_link_7", (0, 1, 2))
    with pytest.raises(ValueError, match="task_rows"):  # n = 3, m = 3
        parameters.OperationalSpaceRegressors(planar3, "planar3_tip", (0, 1, 2))
    with pytest.raises(ValueError, match="frame"):
        parameters.OperationalSpaceRegressors(planar3, "no_such_frame", (0, 1))
    with pytest.raises(ValueError, match="frame"):
        task_kinematics.TaskKinematics(planar3, "planar3_link_9", (0, 1))
    with pytest.raises(TypeError, match="frame"):
        task_kinematics.TaskKinematics(planar3, 3, (0, 1))
    for rows in [(0, 0), (0, 3), ()]:
        with pytest.raises(ValueError, match="task_rows"):
            task_kinematics.TaskKinematics(planar3, "planar3_tip", rows)
    with pytest.raises(TypeError, match="task_rows"):
        task_kinematics.TaskKinematics(planar3, "planar3_tip", "01")
    with pytest.raises(TypeError, match="plant"):
        parameters.InertialParameterBasis("planar3")
    with pytest.raises(ValueError, match="plant"):
        parameters.InertialParameterBasis(MultibodyPlant(0.0))
    with pytest.raises(ValueError, match="q"):
        planar3_regressors.set_state(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="rho"):
        planar3_regressors.psi_n(np.zeros(2))
    with pytest.raises(ValueError, match="phi_d"):
        planar3_regressors.d(np.ones(4))
    with pytest.raises(ValueError, match="alphadot"):
        parameters.robust_regressor(np.zeros(2), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="m"):
        parameters.psi_B(np.zeros(3), 0)


def test_posture_reaching_puts_the_task_point_on_the_target_and_refuses_an_unreachable_one(planar3):
    kinematics = task_kinematics.TaskKinematics(planar3, "planar3_tip", (0, 1))
    seed = np.array([0.3, 0.8, 0.6])
    context = planar3.CreateDefaultContext()
    planar3.SetPositions(context, seed)
    target = kinematics.position(context) + np.array([0.05, -0.03])
    q = task_kinematics.posture_reaching(kinematics, target, seed)
    planar3.SetPositions(context, q)
    np.testing.assert_allclose(kinematics.position(context), target, atol=1e-12)
    assert np.linalg.norm(q - seed) < 0.5
    with pytest.raises(ValueError, match="^target: no posture reaches"):
        task_kinematics.posture_reaching(kinematics, np.array([10.0, 0.0]), seed)
