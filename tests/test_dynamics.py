"""ERRATA A2: the polarised C(q, v) w is the Christoffel form, so Mdot - 2C is skew."""

import numpy as np
import pytest

from acpp_drake import models
from acpp_drake.dynamics import RigidBodyTerms
from reference import ROOT_ARM3, christoffel_matrix, gravity, mass_matrix_partials


@pytest.mark.parametrize("model", ["lbr4p", ROOT_ARM3])
def test_polarised_coriolis_is_christoffel_form(model):
    plant = models.make_control_plant(model)
    terms = RigidBodyTerms(plant)
    n = plant.num_velocities()
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v, w, a = rng.uniform(-2, 2, (4, n))
        terms.set_state(q, v)
        C = christoffel_matrix(plant, q, v)
        np.testing.assert_allclose(terms.coriolis(w), C @ w, atol=1e-7)
        M = terms.mass_matrix()
        np.testing.assert_allclose(terms.mass_times_plus_coriolis(a, w), M @ a + C @ w, atol=1e-7)
        np.testing.assert_allclose(terms.inverse_dynamics(a), M @ a + C @ v + gravity(plant, q), atol=1e-7)
        np.testing.assert_allclose(terms.passivity_terms(q, v, a, w), M @ a + C @ w + gravity(plant, q), atol=1e-7)
        terms.set_state(q, v)
        # C(q, v) w is not C(q, w) v: the two arguments are not interchangeable for a general C.
        C_columns = np.column_stack([terms.coriolis(e) for e in np.eye(n)])
        np.testing.assert_allclose(C_columns, C, atol=1e-7)
        Mdot = np.einsum("kij,k->ij", mass_matrix_partials(plant, q), v)
        skew = Mdot - 2 * C_columns
        np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-7)
        assert np.abs(skew).max() > 1e-3  # not trivially zero


def test_state_is_restored_after_polarisation():
    plant = models.make_control_plant("lbr4p")
    terms = RigidBodyTerms(plant)
    q, v = np.full(7, 0.3), np.linspace(-1, 1, 7)
    terms.set_state(q, v)
    before = terms.inverse_dynamics(np.zeros(7))
    terms.coriolis(np.ones(7))
    np.testing.assert_array_equal(terms.inverse_dynamics(np.zeros(7)), before)
