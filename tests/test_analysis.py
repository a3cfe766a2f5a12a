"""The one-period map of the sampled loop: AutoDiff against finite differences of one simulated period, its
structure at a set-point, and its verdict against simulation."""

import numpy as np
import pytest

from acpp_drake import analysis
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.runs import JointSpaceRun

QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
A0 = (0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02)


def law(name, period):
    return JointSpaceRun(name=name, controller=name, q0=tuple(QD), q_d=tuple(QD), duration=1.0, period=period,
                         kp=9.0, kv=6.0, initial_estimate=A0).make_controller()  # fmt: skip


@pytest.mark.parametrize("name", ["pd", "acpp"])
def test_one_period_jacobian_equals_finite_differences_of_one_simulated_period(name):
    loop = analysis.SampledLoop(law(name, 0.2), QD)
    result = loop.one_period_map()
    assert result.residual < 1e-12  # z* is a fixed point
    N = loop.z_star.size
    step = 1e-6
    rng = np.random.default_rng(0)
    for i in rng.choice(N, 6, replace=False):
        e = np.zeros(N)
        e[i] = step
        column = (loop.step(loop.z_star + e) - loop.step(loop.z_star - e)) / (2 * step)
        np.testing.assert_allclose(result.jacobian[:, i], column, atol=2e-6 * max(1.0, np.abs(column).max()))


def test_the_estimates_are_neutral_at_a_set_point():
    result = analysis.one_period_map(law("acpp", 0.025), QD)
    n = 7
    estimates = slice(3 * n, 4 * n)
    np.testing.assert_allclose(result.jacobian[estimates, estimates], np.eye(n), atol=1e-12)  # eigenvalue 1
    np.testing.assert_allclose(result.jacobian[estimates, : 3 * n], 0.0, atol=1e-12)
    np.testing.assert_allclose(result.jacobian[: 3 * n, estimates], 0.0, atol=1e-12)  # block triangular
    assert result.arm_block.shape == (3 * n, 3 * n) and result.spectral_radius < 1.0


def test_the_predicted_largest_stable_period_of_pd_separates_decay_from_divergence():
    critical = analysis.largest_stable_period(lambda T: law("pd", T), QD, 0.2, 0.6, tolerance=0.01)
    assert 0.3 < critical < 0.55
    q0 = QD + 0.01
    for factor, stable in ((0.9, True), (1.1, False)):
        controller = law("pd", factor * critical)
        loop = build_joint_space_loop(controller, QD, monitor_plant=False)
        try:
            logs = simulate(loop, q0, 40.0)
            error = np.linalg.norm(logs["q"] - QD, axis=1)
            decayed = error[-1] < 0.1 * error[0]
        except RuntimeError as failure:
            assert "diverging run" in str(failure)
            decayed = False
        assert decayed == stable, factor
