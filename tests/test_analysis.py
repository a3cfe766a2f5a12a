"""The one-period map of the sampled loop: AutoDiff against finite differences of one simulated period, its
structure at a set-point, and its verdict against simulation."""

import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from acpp_drake import analysis, arms
from acpp_drake.arms import setups
from acpp_drake.controllers.compiled import compile_controller
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.studies.specs import JointSpaceRun

QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
A0 = (0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02)


def law(name, period):
    return JointSpaceRun(
        name=name,
        controller=name,
        q0=tuple(QD),
        q_d=tuple(QD),
        duration=1.0,
        period=period,
        kp=9.0,
        kv=6.0,
        initial_estimate=A0,
    ).make_controller()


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
        assert (
            decays(build_joint_space_loop(law("pd", factor * critical), QD, monitor_plant=False), q0, QD) == stable
        ), factor


def decays(loop, q0, q_d) -> bool:
    """Whether the error from ``q0`` falls below a tenth of its start in 40 s (a divergence: False)."""
    try:
        logs = simulate(loop, q0, 40.0)
    except RuntimeError as failure:
        assert "diverging run" in str(failure)
        return False
    error = np.linalg.norm(logs["q"] - q_d, axis=1)
    return bool(error[-1] < 0.1 * error[0])


def damped_arm(tmp_path):
    """tests/data/arm4_limits.urdf with joint damping 3 N m s/rad on every joint (a URDF <dynamics damping>)."""
    text = (Path(__file__).parent / "data" / "arm4_limits.urdf").read_text()
    path = tmp_path / "arm4_damped.urdf"
    path.write_text(
        re.sub(
            r'(<joint name="arm4_joint_\d" type="revolute">.*?)</joint>',
            r'\1<dynamics damping="3.0"/></joint>',
            text,
            flags=re.S,
        )
    )
    return str(path)


@pytest.mark.parametrize("name", ["pd", "idfl"])
def test_the_compiled_law_equals_the_python_law_on_an_arm_with_joint_damping(name, tmp_path):
    """Drake's InverseDynamics adds the joint damping D v; the Python laws (M a + C v + g) do not, and neither
    may the compiled ones (the old compiled law compensated the damping by 3 N m on every moving joint here)."""
    model = damped_arm(tmp_path)
    plant = arms.make_control_plant(model)
    assert [plant.GetJointByName(f"arm4_joint_{i}").default_damping() for i in range(1, 5)] == [3.0] * 4
    q_d = setups.working_posture(model)
    law = JointSpaceRun(
        name=name,
        controller=name,
        q0=tuple(q_d),
        q_d=tuple(q_d),
        duration=1.0,
        period=0.01,
        kp=9.0,
        kv=6.0,
        model=model,
    ).make_controller()
    x, desired = np.concatenate([q_d + 0.05, np.linspace(0.5, 1.0, 4)]), np.concatenate([q_d, np.zeros(4)])
    context = law.CreateDefaultContext()
    law.GetInputPort("estimated_state").FixValue(context, x)
    law.GetInputPort("desired_state").FixValue(context, desired)
    python = law.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()[:4]
    compiled = compile_controller(law, has_desired_acceleration=False)
    root = compiled.CreateDefaultContext()
    compiled.GetInputPort("estimated_state").FixValue(root, x)
    compiled.GetInputPort("desired_state").FixValue(root, desired)
    Simulator(compiled, root).AdvanceTo(0.5 * 0.01)  # the hold samples at t = 0
    np.testing.assert_allclose(compiled.GetOutputPort("actuation").Eval(root), python, rtol=1e-12, atol=1e-12)


def test_the_largest_stable_period_agrees_with_simulation_on_an_arm_with_joint_damping(tmp_path):
    """The one-period map of the plant that runs (its joint damping included) against the Python law in
    simulation, on both sides of the predicted limit (the compiled law that compensated the damping predicted
    0.19 s, where the loop diverges at 0.17 s)."""
    model = damped_arm(tmp_path)
    q_d = setups.working_posture(model)

    def pd(T):
        return JointSpaceRun(
            name="pd",
            controller="pd",
            q0=tuple(q_d),
            q_d=tuple(q_d),
            duration=1.0,
            period=T,
            kp=9.0,
            kv=6.0,
            model=model,
        ).make_controller()

    critical = analysis.largest_stable_period(pd, q_d, 0.05, 0.4, model=model, tolerance=0.01)
    assert 0.06 < critical < 0.09
    for factor, stable in ((0.9, True), (1.1, False)):
        assert (
            decays(
                build_joint_space_loop(pd(factor * critical), q_d, model=model, monitor_plant=False), q_d + 0.01, q_d
            )
            == stable
        ), factor
