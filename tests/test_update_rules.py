"""Seeded property tests of both projection laws (ACPP eqs 16-17 / ERRATA A7; AOSC box, ERRATA B3)."""

import numpy as np

from acpp_drake.adaptation.update_rules import acpp_euler_step, box_euler_step

RNG = np.random.default_rng(20261213)


def test_acpp_step_properties():
    for _ in range(2000):
        n = RNG.integers(1, 10)
        beta, T = 10 ** RNG.uniform(-4, -1), 10 ** RNG.uniform(-3, -0.5)
        a = beta + RNG.normal(0, 5 * beta, n)
        nu = RNG.normal(0, 1, n)
        nu[RNG.random(n) < 0.1] = 0.0
        step = acpp_euler_step(a, nu, beta, T)
        restore = (a <= beta) & (nu <= 0)
        assert np.all(step[restore] == beta)  # exactly on the bound, in one step
        np.testing.assert_array_equal(step[~restore], a[~restore] + T * nu[~restore])  # nominal otherwise
        assert np.all(step >= np.minimum(a + T * nu, beta))  # never below what the nominal law gives
    assert acpp_euler_step(0.01, -1.0, 0.015, 1e-3) == 0.015  # scalars work too
    assert acpp_euler_step(0.02, -1.0, 0.015, 1e-3) == 0.02 - 1e-3


def test_acpp_estimates_below_beta_never_persist_while_pushed_down():
    """Remark 3: an estimate may dip below beta for one sample; with the rate still pointing down, the
    next step restores it to beta, so two consecutive samples below beta need a rising rate in between."""
    for _ in range(200):
        beta, T = 0.015, 0.025
        a = np.full(3, 0.05)
        for nu in RNG.normal(0, 0.5, (100, 3)):
            below_before = a < beta
            a = acpp_euler_step(a, nu, beta, T)
            assert np.all(~(below_before & (nu <= 0)) | (a == beta))


def test_box_step_properties():
    for _ in range(2000):
        n = RNG.integers(1, 12)
        lower = 10 ** RNG.uniform(-3, 0, n)
        phi = lower + np.abs(RNG.normal(0, 1, n))
        rate, T = RNG.normal(0, 10, n), 10 ** RNG.uniform(-4, -1)
        step = box_euler_step(phi, rate, lower, T)
        nominal = phi + T * rate
        assert np.all(step >= lower)
        inside = nominal >= lower
        np.testing.assert_array_equal(step[inside], nominal[inside])
        # Non-expansive towards any point of the box (e.g. the true parameters): the argument of (46).
        truth = lower + np.abs(RNG.normal(0, 1, n))
        assert np.linalg.norm(step - truth) <= np.linalg.norm(nominal - truth) + 1e-15
