"""One update of each controller against numpy written from the ACPP paper's equations."""

import numpy as np
import pytest
from pydrake.systems.controllers import InverseDynamicsController
from reference import ROOT_ARM3, christoffel_matrix, gravity

from acpp_drake import arms
from acpp_drake.adaptation.update_rules import acpp_euler_step
from acpp_drake.controllers import (
    AdaptiveActuatorInertiaController,
    IDFLController,
    JointSpaceController,
    PDController,
    SampledInverseDynamicsController,
)

PERIOD = 0.025


def random_inputs(n, seed):
    rng = np.random.default_rng(seed)
    q, v, q_d, v_d, a_d = rng.uniform(-1.5, 1.5, (5, n))
    return q, v, q_d, v_d, a_d


def spd(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n)


def one_update(system, q, v, q_d, v_d, a_d=None, estimate=None):
    context = system.CreateDefaultContext()
    if estimate is not None:
        context.get_mutable_discrete_state(1).SetFromVector(estimate)
    system.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, v]))
    system.GetInputPort("desired_state").FixValue(context, np.concatenate([q_d, v_d]))
    if a_d is not None:
        system.GetInputPort("desired_acceleration").FixValue(context, a_d)
    values = system.EvalUniquePeriodicDiscreteUpdate(context)
    return [values.get_vector(i).CopyToVector() for i in range(values.num_groups())]


def reference_model(model):
    plant = arms.make_control_plant(model)
    context = plant.CreateDefaultContext()

    def terms(q, v):
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        return plant.CalcMassMatrix(context), christoffel_matrix(plant, q, v), gravity(plant, q)

    return plant, terms


MODELS = ["lbr4p", ROOT_ARM3]


@pytest.mark.parametrize("model", MODELS)
def test_idfl_is_equations_3_and_4(model):
    plant, terms = reference_model(model)
    n = plant.num_velocities()
    B = plant.MakeActuationMatrix()
    Kp, Kv = spd(n, 1), spd(n, 2)
    controller = IDFLController(arms.make_control_plant(model), kp=Kp, kv=Kv, period=PERIOD)
    for seed in range(3):
        q, v, q_d, v_d, a_d = random_inputs(n, seed)
        M, C, g = terms(q, v)
        a_q = a_d - Kv @ (v - v_d) - Kp @ (q - q_d)  # (4), qtilde = q - q_d
        u = M @ a_q + C @ v + g  # (3)
        (torque,) = one_update(controller, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(B @ torque, u, atol=1e-6)


@pytest.mark.parametrize("model", MODELS)
def test_pd_is_equation_5_plus_acceleration_feedforward(model):
    plant, terms = reference_model(model)
    n = plant.num_velocities()
    B = plant.MakeActuationMatrix()
    Kp, Kv = spd(n, 3), np.arange(1.0, n + 1)
    controller = PDController(arms.make_control_plant(model), kp=Kp, kv=Kv, period=PERIOD)
    for seed in range(3):
        q, v, q_d, v_d, a_d = random_inputs(n, seed)
        M, C, g = terms(q, v)
        u = -Kp @ (q - q_d) - np.diag(Kv) @ (v - v_d) + C @ v + g  # (5)
        (torque,) = one_update(controller, q, v, q_d, v_d)  # set-point use: desired_acceleration unconnected
        np.testing.assert_allclose(B @ torque, u, atol=1e-6)
        (torque,) = one_update(controller, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(B @ torque, u + M @ a_d, atol=1e-6)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("projection", ["none", "positive", "box", "natural"])
def test_adaptive_law_is_equations_9_and_10_with_errata_a1_a2(model, projection):
    plant, terms = reference_model(model)
    n = plant.num_velocities()
    B = plant.MakeActuationMatrix()
    Kp, Kv, alpha = spd(n, 4), spd(n, 5), 1.5
    gamma = np.linspace(0.1, 0.3, n)
    a_hat = np.linspace(0.02, 0.2, n)
    beta = 0.015 if projection in ("positive", "box") else None
    beta_max = 0.21 if projection == "box" else None
    max_step = 0.05 if projection == "natural" else None
    controller = AdaptiveActuatorInertiaController(
        arms.make_control_plant(model),
        kp=Kp,
        kv=Kv,
        alpha=alpha,
        adaptation_gain=gamma,
        initial_estimate=a_hat,
        period=PERIOD,
        projection=projection,
        beta=beta,
        beta_max=beta_max,
        max_step=max_step,
    )
    for seed in range(3):
        q, v, q_d, v_d, a_d = random_inputs(n, seed)
        M, C, g = terms(q, v)
        q_t, qd_t = q - q_d, v - v_d
        qdot_r = v_d - alpha * q_t  # (6)
        qddot_r = a_d - alpha * qd_t
        s = v - qdot_r
        rate = -np.diag(gamma) @ np.diag(qddot_r) @ s  # (10); it does not depend on a_hat
        estimate = a_hat.copy()
        down, up = np.flatnonzero(rate <= 0), np.flatnonzero(rate > 0)
        estimate[down[0]] = 0.015  # on beta, pushed down: (16)-(17) restore it exactly
        estimate[up[0]] = 0.5 * 0.015  # below beta but rising: the nominal step
        if projection == "box":
            estimate[up[0]] = 0.2099  # near beta_max, rising: clipped to it if the step is large enough
        u = -Kv @ qd_t - Kp @ q_t + M @ qddot_r + C @ qdot_r + g + np.diag(qddot_r) @ estimate  # (9), A1
        expected = estimate + PERIOD * rate
        if projection == "positive":
            expected = np.array(
                [beta if (a <= beta and r <= 0) else a + PERIOD * r for a, r in zip(estimate, rate)]
            )  # (16)-(17)
            # The projected and the nominal step differ by far more than the tolerance below.
            assert PERIOD * abs(rate[down[0]]) > 1e-9
        if projection == "box":
            expected = np.minimum(np.maximum(estimate + PERIOD * rate, beta), beta_max)
            assert expected[down[0]] == beta and expected[up[0]] == beta_max  # both bounds are exercised
        if projection == "natural":  # da/dt = (a / a0)^2 rate, exponential step, exponent within +-0.05
            exponent = PERIOD * estimate * rate / a_hat**2
            expected = estimate * np.exp(np.clip(exponent, -0.05, 0.05))
            assert np.all(expected > 0)
        torque, next_estimate = one_update(controller, q, v, q_d, v_d, a_d, estimate=estimate)
        np.testing.assert_allclose(B @ torque, u, atol=1e-6)
        np.testing.assert_allclose(next_estimate, expected, rtol=1e-12, atol=1e-15)
        # ERRATA A1: the printed -K_v qdot differs from -K_v qtilde_dot when tracking (v_d != 0).
        printed = u + Kv @ qd_t - Kv @ v
        assert np.abs(B @ torque - printed).max() > 1e-2


def test_idfl_equals_drakes_inverse_dynamics_controller():
    n = 7
    kp, kv = np.linspace(5, 11, n), np.linspace(2, 8, n)
    control_plant = arms.make_control_plant("lbr4p")
    ours = IDFLController(control_plant, kp=kp, kv=kv, period=PERIOD)
    drake = InverseDynamicsController(control_plant, kp=kp, ki=np.zeros(n), kd=kv, has_reference_acceleration=True)
    sampled = SampledInverseDynamicsController(arms.make_control_plant("lbr4p"), kp=kp, kv=kv, period=PERIOD)
    for seed in range(5):
        q, v, q_d, v_d, a_d = random_inputs(n, seed)
        context = drake.CreateDefaultContext()
        drake.get_input_port_estimated_state().FixValue(context, np.concatenate([q, v]))
        drake.get_input_port_desired_state().FixValue(context, np.concatenate([q_d, v_d]))
        drake.get_input_port_desired_acceleration().FixValue(context, a_d)
        expected = drake.get_output_port_control().Eval(context)
        (torque,) = one_update(ours, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(torque, expected, rtol=1e-12, atol=1e-10)
        (held,) = one_update(sampled, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(held, expected, rtol=1e-12, atol=1e-10)


def test_acpp_projection_step():
    """ERRATA A7 / Remark 3: lands exactly on beta when at or below it and pushed down; else nominal."""
    beta, T = 0.015, 0.025
    a_hat = np.array([0.016, 0.015, 0.010, 0.010, 0.5])
    nu = np.array([-1.0, -0.1, -0.1, 0.1, -1.0])
    step = acpp_euler_step(a_hat, nu, beta, T)
    assert step[0] == pytest.approx(0.016 - 0.025)  # above beta: nominal step, may go below (Remark 3)
    assert step[1] == beta and step[2] == beta  # at / below beta, rate pointing down: exactly beta
    assert step[3] == pytest.approx(0.010 + 0.0025)  # below beta but rising: nominal
    assert step[4] == pytest.approx(0.475)
    assert acpp_euler_step(step, nu, beta, T)[0] == beta  # restored on the next step


def test_projection_in_the_controller_keeps_beta_where_the_plain_law_goes_negative():
    beta = 0.015
    q_d, v_d = np.zeros(7), np.zeros(7)
    q, v = -np.ones(7), np.full(7, 0.1)  # s = 0.1 - 1.5 < 0 and qddot_r = -0.15 < 0: nu = -gamma qddot_r s < 0
    gains = dict(kp=9, kv=6, alpha=1.5, adaptation_gain=0.15, period=PERIOD)
    acpp = AdaptiveActuatorInertiaController(
        arms.make_control_plant("lbr4p"), initial_estimate=beta, projection="positive", beta=beta, **gains
    )
    plain = AdaptiveActuatorInertiaController(
        arms.make_control_plant("lbr4p"), initial_estimate=5e-4, projection="none", **gains
    )
    _, estimate = one_update(acpp, q, v, q_d, v_d)
    np.testing.assert_array_equal(estimate, np.full(7, beta))
    _, estimate = one_update(plain, q, v, q_d, v_d)
    nu = -0.15 * (-1.5 * 0.1) * (0.1 - 1.5)
    np.testing.assert_allclose(estimate, 5e-4 + PERIOD * nu)
    assert np.all(estimate < 0)


def test_non_finite_input_is_reported_at_that_sample():
    controller = IDFLController(arms.make_control_plant("lbr4p"), kp=9, kv=6, period=PERIOD)
    q = np.zeros(7)
    q[3] = np.nan
    with pytest.raises(RuntimeError, match=r"IDFLController: input port 'estimated_state'.*t = 0 s"):
        one_update(controller, q, np.zeros(7), np.zeros(7), np.zeros(7))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(kp=-1.0), "kp"),
        (dict(kv=np.ones(6)), "kv"),
        (dict(kp=np.eye(7) + np.triu(np.ones((7, 7)), 1)), "kp"),  # not symmetric
        (dict(period=0.0), "period"),
        (dict(alpha=0.0), "alpha"),
        (dict(adaptation_gain=[0.1] * 6 + [-0.1]), "adaptation_gain"),
        (dict(beta=0.0), "beta"),
        (dict(initial_estimate=0.01), "initial_estimate"),
        (dict(initial_estimate=[np.nan] * 7), "initial_estimate"),
        (dict(projection="bogus"), "projection"),
        (dict(projection="box"), "beta_max"),
        (dict(projection="box", beta_max=0.01), "beta_max"),
        (dict(projection="box", beta_max=0.04), "initial_estimate"),
        (dict(beta_max=1.0), "beta_max"),
        (dict(projection="natural"), "beta"),
        (dict(projection="natural", beta=None, initial_estimate=[0.1] * 6 + [0.0]), "initial_estimate"),
        (dict(projection="natural", beta=None, max_step=0.0), "max_step"),
        (dict(max_step=0.1), "max_step"),
    ],
)
def test_bad_gains_are_rejected_at_construction(kwargs, match):
    arguments = dict(
        kp=9,
        kv=6,
        alpha=1.5,
        adaptation_gain=0.15,
        initial_estimate=0.05,
        period=PERIOD,
        projection="positive",
        beta=0.015,
    )
    arguments.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match) as error:
        AdaptiveActuatorInertiaController(arms.make_control_plant("lbr4p"), **arguments)
    if "kp" in kwargs and np.ndim(kwargs["kp"]) == 2:
        assert "symmetric" in str(error.value)


class _GravityCompensatedPD(JointSpaceController):
    """A law written the way the README says: u = g(q) - K_p qtilde - K_v qtilde_dot + qddot_d, with a
    state group counting samples."""

    def __init__(self, plant, Kp, Kv):
        super().__init__(plant, PERIOD)
        self._map = self.input_map(-Kp, -Kv, Kp, Kv, 1.0)
        self._count = self.declare_state([0.0], output="samples")

    def _control(self, context, u):
        self._terms.set_full_state(u[: 2 * self._n])
        count = context.get_discrete_state(self._count).get_value()
        return self._map @ u + self._terms.gravity(), [count + 1.0]


def test_a_user_law_on_the_base_class():
    """The extension point: stacked inputs, _input_map, an extra state group, the actuator order."""
    plant = arms.make_control_plant(ROOT_ARM3)
    n = plant.num_velocities()
    Kp, Kv = spd(n, 1), spd(n, 2)
    law = _GravityCompensatedPD(plant, Kp, Kv)
    q, v, q_d, v_d, a_d = random_inputs(n, 3)
    torque, samples = one_update(law, q, v, q_d, v_d, a_d)
    expected = gravity(plant, q) - Kp @ (q - q_d) - Kv @ (v - v_d) + a_d
    np.testing.assert_allclose(plant.MakeActuationMatrix() @ torque, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(samples, [1.0])
    torque, _ = one_update(law, q, v, q_d, v_d)  # desired_acceleration unconnected reads as zero
    np.testing.assert_allclose(plant.MakeActuationMatrix() @ torque, expected - a_d, rtol=1e-12, atol=1e-12)


def test_a_torque_beyond_the_divergence_bound_raises_naming_the_joint_and_the_time():
    """DIVERGENCE_FACTOR times the control plant's effort limit: a PD law with an absurd gain exceeds it on
    its first sample (limits of the LBR4+ URDF: 176 N m on joint 1)."""
    from acpp_drake.controllers._base import DIVERGENCE_FACTOR

    plant = arms.make_control_plant("lbr4p")
    law = PDController(plant, kp=DIVERGENCE_FACTOR * 176.0 * 10, kv=1.0, period=0.01)
    context = law.CreateDefaultContext()
    law.GetInputPort("estimated_state").FixValue(context, np.zeros(14))
    law.GetInputPort("desired_state").FixValue(context, np.concatenate([[0.2], np.zeros(13)]))
    with pytest.raises(
        RuntimeError,
        match=r"torque of generalized velocity 0 ran away at t = 0 s: 3.52e\+06, beyond 10000 x its effort limit 176",
    ):
        law.EvalUniquePeriodicDiscreteUpdate(context)
    law.GetInputPort("desired_state").FixValue(context, np.concatenate([[1e-6], np.zeros(13)]))  # 35 N m: fine
    assert law.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()[0] > 0
