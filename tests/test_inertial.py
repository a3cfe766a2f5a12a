"""The full inertial regressor against independent math: Drake's own dynamics, finite differences in each
parameter, and the planar arm's Lagrangian written out by hand; pseudo-inertias and the natural steps."""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces, SpatialInertia, UnitInertia
from reference import ROOT_ARM3

from acpp_drake import adaptation, arms
from acpp_drake.adaptation import update_rules
from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.arms.dynamics import RigidBodyTerms

MODELS = ["lbr4p", "planar3", ROOT_ARM3]


def random_state(n, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1.5, 1.5, n) for _ in range(4))


@pytest.mark.parametrize("model", MODELS)
def test_regressor_times_the_plants_parameters_is_the_passivity_form(model):
    """``Y pi = M a + C(q, v) w + g`` (Christoffel C, ERRATA A2) with the plant's own parameters."""
    plant = arms.make_control_plant(model)
    regressor, terms = InertialRegressor(plant), RigidBodyTerms(plant)
    pi = regressor.parameters()
    n = plant.num_velocities()
    assert regressor.regressor(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)).shape == (
        n,
        10 * regressor.num_bodies,
    )
    for seed in range(4):
        q, v, w, a = random_state(n, seed)
        expected = terms.passivity_terms(np.concatenate([q, v]), a, w)
        np.testing.assert_allclose(
            regressor.regressor(q, v, w, a) @ pi, expected, atol=1e-12 * (1 + np.abs(expected).max())
        )


def test_bodies_are_those_a_joint_moves():
    assert InertialRegressor(arms.make_control_plant("lbr4p")).body_names() == tuple(
        f"lbr4p_link_{i}" for i in range(1, 8)
    )
    names = InertialRegressor(arms.make_control_plant("planar3")).body_names()
    assert names == ("planar3_link_1", "planar3_link_2", "planar3_link_3", "planar3_tip")  # the tip is welded to link 3
    regressor = InertialRegressor(arms.make_control_plant("lbr4p"))
    assert regressor.parameter_names()[:10] == tuple(f"lbr4p_link_1.{name}" for name in adaptation.PARAMETER_NAMES)


def _dynamics(plant, context, q, v, w, a, step=1e-6):
    """M a + C(q, v) w + g from Drake's mass matrix (C by central differences of M, Christoffel symbols)."""
    n = len(q)

    def mass(qq):
        plant.SetPositions(context, qq)
        return plant.CalcMassMatrix(context)

    d = np.array([(mass(q + step * e) - mass(q - step * e)) / (2 * step) for e in np.eye(n)])  # d[k] = dM/dq_k
    c = 0.5 * (np.einsum("kij->ijk", d) + np.einsum("jik->ijk", d) - d)
    plant.SetPositions(context, q)
    return mass(q) @ a + np.einsum("ijk,j,k->i", c, v, w) - plant.CalcGravityGeneralizedForces(context)


@pytest.mark.parametrize("model", ["lbr4p", ROOT_ARM3])
def test_each_column_is_the_change_of_the_dynamics_with_that_parameter(model):
    plant = arms.make_control_plant(model)
    regressor = InertialRegressor(plant)
    n = plant.num_velocities()
    q, v, w, a = random_state(n, 7)
    Y = regressor.regressor(q, v, w, a)
    bodies = [plant.GetBodyByName(name) for name in regressor.body_names()]
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for body_number, body in enumerate(bodies):
        nominal = adaptation.parameters_from_spatial_inertia(body.CalcSpatialInertiaInBodyFrame(context))
        for k in rng.choice(10, 4, replace=False):  # four parameters of every body
            h = 1e-3 * max(1.0, abs(nominal[k]))
            sides = []
            for sign in (1.0, -1.0):
                changed = nominal.copy()
                changed[k] += sign * h
                body.SetSpatialInertiaInBodyFrame(context, _unchecked_spatial_inertia(changed))
                sides.append(_dynamics(plant, context, q, v, w, a))
            body.SetSpatialInertiaInBodyFrame(context, _unchecked_spatial_inertia(nominal))
            np.testing.assert_allclose(Y[:, 10 * body_number + k], (sides[0] - sides[1]) / (2 * h), atol=2e-6)


def _unchecked_spatial_inertia(pi_i):
    """A SpatialInertia from the 10 parameters, also where a perturbation makes it slightly unphysical."""
    m, G = pi_i[0], adaptation.rotational_inertia_matrix(pi_i) / pi_i[0]
    unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
    return SpatialInertia(m, pi_i[1:4] / m, unit, skip_validity_check=True)


def planar_mass_matrices(q):
    """The planar arm's M(q) per parameter, from its Lagrangian written out by hand (links of 1 m along
    each body's x axis, joints about z): for body i with origin p_i, angle theta_i = q_1 + ... + q_i,
    KE_i = m |pdot|^2 / 2 + thetadot (pdot . R(theta) [-h_y, h_x]) + I_zz thetadot^2 / 2. Returns
    {(body, parameter): M_k} for m, mcx, mcy, Izz of the bodies link_1..3 and the tip."""
    theta = np.cumsum(q)
    out = {}
    for body in range(4):  # link_1, link_2, link_3, tip (welded at 1 m along link_3)
        angle = theta[min(body, 2)]
        Jo = np.zeros((2, 3))  # d p_body / dq: p = sum over the links before it of [cos, sin](theta_j)
        for j in range(body):
            for k in range(j + 1):
                Jo[:, k] += [-np.sin(theta[j]), np.cos(theta[j])]
        Jt = np.array([1.0 if k <= min(body, 2) else 0.0 for k in range(3)])
        u_x, u_y = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
        out[body, "m"] = Jo.T @ Jo
        out[body, "mcx"] = np.outer(Jt, u_y @ Jo) + np.outer(Jo.T @ u_y, Jt)
        out[body, "mcy"] = -(np.outer(Jt, u_x @ Jo) + np.outer(Jo.T @ u_x, Jt))
        out[body, "Izz"] = np.outer(Jt, Jt)
    return out


def test_planar_regressor_equals_the_hand_written_lagrangian():
    plant = arms.make_control_plant("planar3")
    regressor = InertialRegressor(plant)
    q, v, w, a = random_state(3, 11)
    Y = regressor.regressor(q, v, w, a)
    step = 1e-6
    partials = [
        {
            key: (M_plus - planar_mass_matrices(q - step * e)[key]) / (2 * step)
            for key, M_plus in planar_mass_matrices(q + step * e).items()
        }
        for e in np.eye(3)
    ]
    for key, M_k in planar_mass_matrices(q).items():
        d = np.array([partials[k][key] for k in range(3)])  # d[k] = dM_k/dq_k
        c = 0.5 * (np.einsum("kij->ijk", d) + np.einsum("jik->ijk", d) - d)
        expected = M_k @ a + np.einsum("ijk,j,k->i", c, v, w)  # no gravity in the horizontal plane
        column = 10 * key[0] + adaptation.PARAMETER_NAMES.index(key[1])
        np.testing.assert_allclose(Y[:, column], expected, atol=1e-8)
    in_plane = [10 * b + adaptation.PARAMETER_NAMES.index(p) for b in range(4) for p in ("m", "mcx", "mcy", "Izz")]
    others = np.setdiff1d(np.arange(40), in_plane)
    np.testing.assert_array_equal(Y[:, others], 0.0)  # out-of-plane moments do no work on this arm


def test_pseudo_inertia_and_spatial_inertia_conversions():
    plant = arms.make_control_plant("lbr4p")
    regressor = InertialRegressor(plant)
    context = plant.CreateDefaultContext()
    for number, pi_i in enumerate(regressor.parameters().reshape(-1, 10)):
        P = adaptation.pseudo_inertia(pi_i)
        np.testing.assert_allclose(adaptation.parameters_from_pseudo_inertia(P), pi_i, atol=1e-15)
        body = plant.GetBodyByName(regressor.body_names()[number])
        M = body.CalcSpatialInertiaInBodyFrame(context)
        np.testing.assert_allclose(
            adaptation.spatial_inertia(pi_i).CopyToFullMatrix6(), M.CopyToFullMatrix6(), atol=1e-15
        )
        # Sigma = integral of r r^T dm about Bo: for the body's own point masses, it is the second moment.
        m, c = pi_i[0], pi_i[1:4] / pi_i[0]
        I_cm = M.Shift(c).CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(P[:3, :3], 0.5 * np.trace(I_cm) * np.eye(3) - I_cm + m * np.outer(c, c), atol=1e-14)
        assert adaptation.is_physically_consistent(pi_i)


def test_physical_consistency_is_the_pseudo_inertia_being_positive_definite():
    ball = np.array([2.0, 0.0, 0.0, 0.0, 0.08, 0.08, 0.08, 0.0, 0.0, 0.0])  # 2 kg, I = 2/5 m r^2, r = 0.316 m
    assert adaptation.is_physically_consistent(ball)
    assert not adaptation.is_physically_consistent(ball * [-1, 1, 1, 1, 1, 1, 1, 1, 1, 1])  # negative mass
    triangle = ball.copy()
    triangle[4] = 0.2  # I_xx > I_yy + I_zz: no mass distribution has it, though every entry is positive
    assert np.all(np.linalg.eigvalsh(adaptation.rotational_inertia_matrix(triangle)) > 0)
    assert not adaptation.is_physically_consistent(triangle)
    far = ball.copy()
    far[1] = 2.0 * 1.0  # centre of mass 1 m away but the inertia of a 0.3 m ball about Bo: impossible
    assert not adaptation.is_physically_consistent(far)
    with pytest.raises(ValueError, match="^pi_i: expected the 10 parameters"):
        adaptation.pseudo_inertia(np.zeros(9))
    with pytest.raises(ValueError, match="^pi_i: not a physically valid spatial inertia"):
        adaptation.spatial_inertia(triangle)


def test_dual_matrix_pairs_with_the_unit_pseudo_inertias():
    y = np.random.default_rng(0).normal(size=10)
    S = adaptation.dual_matrix(y)
    np.testing.assert_allclose(S, S.T)
    np.testing.assert_allclose([np.trace(S @ adaptation.pseudo_inertia(e)) for e in np.eye(10)], y, atol=1e-13)


def test_natural_step_keeps_the_pseudo_inertia_positive_definite_and_follows_the_law():
    rng = np.random.default_rng(5)
    for _ in range(50):
        A = rng.normal(size=(4, 4))
        P = A @ A.T + 1e-6 * np.eye(4)
        B = rng.normal(size=(4, 4))
        S = 1e3 * (B + B.T)  # a huge gradient
        P_next, limited = update_rules.natural_pseudo_inertia_step(P, S, 1.0, 0.5)
        assert limited and np.linalg.eigvalsh(P_next)[0] > 0
        # No direction grows or shrinks by more than exp(max_step): P^-1/2 P+ P^-1/2 = expm(E), |E| <= 0.5.
        w, U = np.linalg.eigh(P)
        inverse_root = (U / np.sqrt(w)) @ U.T
        ratio = np.linalg.eigvalsh(inverse_root @ P_next @ inverse_root)
        assert np.exp(-0.5) * (1 - 1e-9) <= ratio.min() and ratio.max() <= np.exp(0.5) * (1 + 1e-9)
    # First order in T: (P+ - P) / T -> -gamma P S P.
    A = rng.normal(size=(4, 4))
    P, S = A @ A.T + np.eye(4), np.diag([1.0, -2.0, 0.5, 3.0])
    for T in (1e-4, 1e-5):
        P_next, limited = update_rules.natural_pseudo_inertia_step(P, S, 2.0 * T, 10.0)
        assert not limited
        np.testing.assert_allclose(
            (P_next - P) / T,
            -2.0 * P @ S @ P,
            rtol=0,
            atol=200 * T * np.abs(P @ S @ P).max() * np.abs(S).max() * np.abs(P).max(),
        )
    # With P = I it is expm(-gamma T S) exactly.
    P_next, _ = update_rules.natural_pseudo_inertia_step(np.eye(4), S, 0.1, 10.0)
    np.testing.assert_allclose(P_next, np.diag(np.exp(-0.1 * np.diag(S))), atol=1e-15)


def test_natural_positive_step():
    a, gradient = np.array([0.5, 2.0, 1e-3]), np.array([1.0, -0.1, 1e6])
    a_next, limited = update_rules.natural_positive_step(a, gradient, 0.01, 0.2)
    np.testing.assert_allclose(a_next[:2], a[:2] * np.exp(-0.01 * a[:2] * gradient[:2]))
    assert list(limited) == [False, False, True] and a_next[2] == pytest.approx(1e-3 * np.exp(-0.2))


@pytest.mark.parametrize("model", MODELS)
def test_mass_matrix_of_the_parameters_is_drakes(model):
    plant = arms.make_control_plant(model)
    regressor = InertialRegressor(plant)
    context = plant.CreateDefaultContext()
    for seed in range(3):
        q, _, _, _ = random_state(plant.num_velocities(), seed)
        plant.SetPositions(context, q)
        np.testing.assert_allclose(
            regressor.mass_matrix(q, regressor.parameters()), plant.CalcMassMatrix(context), atol=1e-13
        )


@pytest.mark.parametrize("backend", ["drake", "numba"])
def test_mass_matrices_batch_the_mass_matrix(backend):
    """The batched M(q_k, pi_k) of a run's logs: Drake's CalcMassMatrix at the model's parameters, and the
    one-sample mass_matrix at perturbed ones; a bad shape names the arguments."""
    plant = arms.make_control_plant("lbr4p")
    regressor, context = InertialRegressor(plant, backend=backend), plant.CreateDefaultContext()
    rng = np.random.default_rng(2)
    q = rng.uniform(-2, 2, (4, 7))
    pi = np.tile(regressor.parameters(), (4, 1))
    pi[2:] *= rng.uniform(0.5, 1.5, pi[2:].shape)
    batched = regressor.mass_matrices(q, pi)
    for k in range(2):
        plant.SetPositions(context, q[k])
        np.testing.assert_allclose(batched[k], plant.CalcMassMatrix(context), atol=1e-13)
    for k in range(2, 4):
        np.testing.assert_allclose(batched[k], regressor.mass_matrix(q[k], pi[k]), rtol=1e-14, atol=1e-14)
    with pytest.raises(ValueError, match="q, pi"):
        regressor.mass_matrices(q, pi[:3])


def test_batched_conversions_equal_the_single_ones():
    rng = np.random.default_rng(8)
    pi = rng.normal(size=(5, 10))
    P = adaptation.pseudo_inertias(pi.reshape(-1))
    np.testing.assert_allclose(P, [adaptation.pseudo_inertia(row) for row in pi], atol=1e-15)
    np.testing.assert_allclose(adaptation.parameters_from_pseudo_inertias(P), pi, atol=1e-14)
    np.testing.assert_allclose(adaptation.dual_matrices(pi), [adaptation.dual_matrix(row) for row in pi], atol=1e-14)
    A = rng.normal(size=(5, 4, 4))
    S = rng.normal(size=(5, 4, 4))
    stacked, limited = update_rules.natural_pseudo_inertia_step(
        A @ np.swapaxes(A, 1, 2) + np.eye(4), S + np.swapaxes(S, 1, 2), np.linspace(0.1, 2, 5), 0.8
    )
    for i in range(5):
        one, one_limited = update_rules.natural_pseudo_inertia_step(
            A[i] @ A[i].T + np.eye(4), S[i] + S[i].T, np.linspace(0.1, 2, 5)[i], 0.8
        )
        np.testing.assert_allclose(stacked[i], one, atol=1e-13)
        assert limited[i] == one_limited


def log_det_divergence(X, P):
    """D(X || P) = tr(P^-1 X) - log det(P^-1 X) - 4, written from its definition."""
    R = np.linalg.solve(P, X)
    return np.trace(R) - np.log(np.linalg.det(R)) - 4.0


def test_the_projection_lands_in_the_bounds_leaves_inside_points_alone_and_is_the_bregman_one():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((4, 4, 4))
    P0 = A @ A.transpose(0, 2, 1) + np.eye(4)
    L0 = np.linalg.cholesky(P0)
    B = rng.standard_normal((4, 4, 4))
    P = 40.0 * B @ B.transpose(0, 2, 1) + 1e-3 * np.eye(4)  # far outside, in both directions
    low, high = np.exp(-1.0), np.exp(1.0)
    X, projected = update_rules.project_pseudo_inertias(P, L0, low, high)
    assert projected.all()
    for k in range(4):  # e^-1 P0 <= X <= e P0: the generalized eigenvalues of (X, P0) lie in [e^-1, e]
        ratios = np.sort(np.linalg.eigvals(np.linalg.solve(P0[k], X[k])).real)
        assert ratios[0] >= low * (1 - 1e-9) and ratios[-1] <= high * (1 + 1e-9)
    inside = P0 * 1.5
    same, moved = update_rules.project_pseudo_inertias(inside, L0, low, high)
    assert not moved.any() and np.array_equal(same, inside)
    for k in range(4):  # the projection minimises D(. || P) over the set: no other point of the set is closer
        best = log_det_divergence(X[k], P[k])
        for _ in range(200):
            C = rng.standard_normal((4, 4))
            mu, V = np.linalg.eigh(C + C.T)
            candidate = L0[k] @ V @ np.diag(np.exp(np.tanh(mu))) @ V.T @ L0[k].T  # a random point of the set
            assert log_det_divergence(candidate, P[k]) >= best - 1e-9
            # and the generalized Pythagorean inequality: the set's points get no farther by the projection
            assert log_det_divergence(candidate, X[k]) <= log_det_divergence(candidate, P[k]) + 1e-9


def test_the_stacked_regressor_times_the_parameters_is_drakes_inverse_dynamics():
    plant = arms.make_control_plant("lbr4p")
    regressor = InertialRegressor(plant)
    rng = np.random.default_rng(4)
    states = [tuple(rng.uniform(-1, 1, (3, 7))) for _ in range(3)]
    rotors = rng.uniform(0.1, 2.0, 7)
    W = adaptation.stacked_regressor(regressor, states)
    assert W.shape == (21, regressor.parameters().size + 7)
    context = plant.CreateDefaultContext()
    expected = []
    for q, v, a in states:
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        forces = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, forces)
        expected.append(plant.CalcInverseDynamics(context, a, forces) + rotors * a)
    np.testing.assert_allclose(
        W @ np.hstack([regressor.parameters(), rotors]), np.hstack(expected), rtol=1e-10, atol=1e-9
    )
    assert adaptation.stacked_regressor(regressor, states, rotor_columns=False).shape == (
        21,
        regressor.parameters().size,
    )


def test_identifiability_is_the_distance_from_the_row_space():
    W = np.array([[1.0, 1.0, 0.0], [2.0, 2.0, 3.0], [0.0, 0.0, 1.0]])  # columns 0 and 1 always move together
    lumped = adaptation.identifiability(W, [0, 1, 2], 0)
    assert lumped["rank"] == 2 and lumped["columns"] == 3 and lumped["residual"] == pytest.approx(np.sqrt(0.5))
    assert adaptation.identifiability(W, [0, 1, 2], 2)["residual"] == pytest.approx(0.0, abs=1e-12)
    assert adaptation.identifiability(W, [0, 2], 0) == {
        "columns": 2,
        "rank": 2,
        "residual": pytest.approx(0.0, abs=1e-12),
    }
