"""ERRATA A2: the polarised C(q, v) w is the Christoffel form, so Mdot - 2C is skew."""

import numpy as np
import pytest
from reference import ROOT_ARM3, christoffel_matrix, gravity, mass_matrix_partials

from acpp_drake import arms
from acpp_drake.arms.dynamics import RigidBodyTerms


@pytest.mark.parametrize("model", ["lbr4p", ROOT_ARM3])
def test_polarised_coriolis_is_christoffel_form(model):
    plant = arms.make_control_plant(model)
    terms = RigidBodyTerms(plant)
    n = plant.num_velocities()
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v, w, a = rng.uniform(-2, 2, (4, n))
        C = christoffel_matrix(plant, q, v)
        g = gravity(plant, q)
        terms.set_state(q, v)
        M = terms.mass_matrix()
        np.testing.assert_allclose(terms.inverse_dynamics(a), M @ a + C @ v + g, atol=1e-7)
        np.testing.assert_allclose(terms.passivity_terms(np.concatenate([q, v]), a, w), M @ a + C @ w + g, atol=1e-7)
        # Column j of the polarised C(q, v) is C(q, v) e_j: the whole matrix, then the skew property.
        C_columns = np.column_stack(
            [terms.passivity_terms(np.concatenate([q, v]), np.zeros(n), e) - g for e in np.eye(n)]
        )
        np.testing.assert_allclose(C_columns, C, atol=1e-7)
        Mdot = np.einsum("kij,k->ij", mass_matrix_partials(plant, q), v)
        skew = Mdot - 2 * C_columns
        np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-7)
        assert np.abs(skew).max() > 1e-3  # not trivially zero
