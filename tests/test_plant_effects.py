"""The real arm's imperfections: each option changes the closed loop as physics predicts."""

import numpy as np
import pytest

from acpp_drake import arms
from acpp_drake.arms.effects import MeasuredState, PlantEffects
from acpp_drake.controllers import JointSpaceController, PDController
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.studies.specs import JointSpaceRun

Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])
QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])


def pd(kp=9.0, kv=6.0, period=0.01, model="lbr4p"):
    return PDController(arms.make_control_plant(model), kp=kp, kv=kv, period=period)


def test_a_saturated_torque_equals_the_limit_and_the_run_says_so():
    effects = PlantEffects(effort_limits=True)
    logs = simulate(build_joint_space_loop(pd(kp=400.0, kv=40.0), QD, effects=effects, monitor_plant=False), Q0, 1.0)
    limits = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])  # the URDF's effort
    np.testing.assert_array_equal(logs["applied_torque"], np.clip(logs["torque"], -limits, limits))
    assert np.abs(logs["torque"]).max(axis=0)[1] > limits[1]  # the law asks for more than joint 2 can give
    assert logs["saturated_samples"][1] > 0 and np.abs(logs["applied_torque"]).max(axis=0)[1] == limits[1]
    run = JointSpaceRun(
        name="pd",
        controller="pd",
        q0=tuple(Q0),
        q_d=tuple(QD),
        duration=0.5,
        period=0.01,
        kp=400.0,
        kv=40.0,
        effects=effects,
    )
    assert "SATURATED" in run.describe(run.execute())


def test_without_limits_the_plant_applies_the_commanded_torque_and_the_run_counts_what_a_real_arm_would_clip():
    """Drake's MultibodyPlant clamps at a URDF's effort in every mode: the true plant must not."""
    limits = arms.rated_effort_limits("lbr4p")
    np.testing.assert_array_equal(limits, [176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])
    plant = arms.make_true_plant("lbr4p")
    assert all(np.isinf(plant.get_joint_actuator(i).effort_limit()) for i in plant.GetJointActuatorIndices())
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q0)
    tau = np.full(7, 500.0)  # beyond every limit
    plant.get_actuation_input_port().FixValue(context, tau)
    zero = plant.CreateDefaultContext()
    plant.SetPositions(zero, Q0)
    plant.get_actuation_input_port().FixValue(zero, np.zeros(7))
    M = plant.CalcMassMatrix(context)
    dv = plant.EvalTimeDerivatives(context).CopyToVector()[7:] - plant.EvalTimeDerivatives(zero).CopyToVector()[7:]
    np.testing.assert_allclose(M @ dv, tau, rtol=1e-9)  # all of tau reached the joints
    for effects in (None, PlantEffects()):  # limits off, either way
        logs = simulate(
            build_joint_space_loop(pd(kp=400.0, kv=40.0, period=0.001), QD, effects=effects, monitor_plant=False),
            Q0,
            0.3,
            speed_limit_factor=None,
        )
        np.testing.assert_array_equal(logs["applied_torque"], logs["torque"])
        assert np.abs(logs["torque"]).max(axis=0)[1] > limits[1]
        np.testing.assert_array_equal(
            logs["saturated_samples"], np.count_nonzero(np.abs(logs["torque"]) > limits, axis=0)
        )
        assert logs["saturated_samples"][1] > 0


def test_the_delay_is_one_control_sample_whatever_the_log_period():
    fine = build_joint_space_loop(
        pd(period=0.01), QD, effects=PlantEffects(delay=True), monitor_plant=False, log_period=0.001
    )
    assert fine.diagram.GetSubsystemByName("measured_state")._period == 0.01


def test_a_delay_shifts_the_torque_by_one_sample():
    """With the delay, the torque computed at t_k is the law applied to the state of t_k-1."""
    period = 0.01
    logs = simulate(
        build_joint_space_loop(pd(period=period), QD, effects=PlantEffects(delay=True), monitor_plant=False), Q0, 0.2
    )
    law = pd(period=period)
    context = law.CreateDefaultContext()
    law.GetInputPort("desired_state").FixValue(context, np.concatenate([QD, np.zeros(7)]))
    for k in range(1, 15):  # the log at t_k+1 holds the torque computed at t_k
        law.GetInputPort("estimated_state").FixValue(context, np.concatenate([logs["q"][k - 1], logs["v"][k - 1]]))
        expected = law.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
        np.testing.assert_allclose(logs["torque"][k + 1], expected, rtol=1e-12, atol=1e-12)
    undelayed = simulate(build_joint_space_loop(pd(period=period), QD, monitor_plant=False), Q0, 0.2)
    np.testing.assert_array_equal(logs["torque"][:2], undelayed["torque"][:2])  # the first sample sees the exact x0
    assert np.abs(logs["torque"][5] - undelayed["torque"][5]).max() > 1e-3


def test_noise_is_seeded_reproducible_and_zero_noise_is_exact():
    x = np.linspace(-1.0, 1.0, 14)
    quiet = MeasuredState(7, 7, 0.01, PlantEffects())
    assert np.array_equal(quiet.measure(x, 0.37), x)  # bit for bit
    noisy = MeasuredState(7, 7, 0.01, PlantEffects(position_noise=1e-3, velocity_noise=1e-2, seed=4))
    again = MeasuredState(7, 7, 0.01, PlantEffects(position_noise=1e-3, velocity_noise=1e-2, seed=4))
    other = MeasuredState(7, 7, 0.01, PlantEffects(position_noise=1e-3, velocity_noise=1e-2, seed=5))
    assert np.array_equal(noisy.measure(x, 0.37), again.measure(x, 0.37))
    assert not np.array_equal(noisy.measure(x, 0.37), other.measure(x, 0.37))
    samples = np.array([noisy.measure(x, k * 0.01) - x for k in range(2000)])
    # Sample k's noise is row k of the seeded stream times the deviations, whatever order the samples come in.
    stream = np.random.default_rng(4).standard_normal((2500, 14)) * np.repeat([1e-3, 1e-2], 7)
    np.testing.assert_array_equal(samples, (x + stream[:2000]) - x)
    late = MeasuredState(7, 7, 0.01, PlantEffects(position_noise=1e-3, velocity_noise=1e-2, seed=4))
    np.testing.assert_array_equal(late.measure(x, 24.99) - x, (x + stream[2499]) - x)
    np.testing.assert_array_equal(late.measure(x, 0.37) - x, samples[37])
    with pytest.raises(ValueError, match="time"):
        late.measure(x, -0.02)
    np.testing.assert_allclose(samples[:, :7].std(), 1e-3, rtol=0.05)
    np.testing.assert_allclose(samples[:, 7:].std(), 1e-2, rtol=0.05)
    effects = PlantEffects(position_noise=1e-4, velocity_noise=1e-3, seed=1)
    one = simulate(build_joint_space_loop(pd(), QD, effects=effects, monitor_plant=False), Q0, 0.5)
    two = simulate(build_joint_space_loop(pd(), QD, effects=effects, monitor_plant=False), Q0, 0.5)
    clean = simulate(build_joint_space_loop(pd(), QD, monitor_plant=False), Q0, 0.5)
    assert np.array_equal(one["q"], two["q"]) and not np.array_equal(one["q"], clean["q"])
    # Through a live sensor: noise on v only leaves the measured q exactly the plant's.
    law = pd()
    loop = build_joint_space_loop(law, QD, effects=PlantEffects(velocity_noise=1e-3, seed=2), monitor_plant=False)
    sensor = loop.diagram.GetSubsystemByName("measured_state")
    context = loop.diagram.CreateDefaultContext()
    loop.plant.SetPositionsAndVelocities(
        loop.plant.GetMyMutableContextFromRoot(context), np.concatenate([Q0, np.zeros(7)])
    )
    context.SetTime(0.05)
    measured = sensor.get_output_port().Eval(sensor.GetMyContextFromRoot(context))
    assert np.array_equal(measured[:7], Q0) and np.abs(measured[7:]).max() > 0
    assert sensor._period == law.period  # noise per control sample, whatever the log period


def test_encoder_quantisation_rounds_q_to_its_counts():
    sensor = MeasuredState(7, 7, 0.01, PlantEffects(encoder_counts=4096))
    x = np.random.default_rng(0).uniform(-2, 2, 14)
    measured = sensor.measure(x, 0.0)
    resolution = 2 * np.pi / 4096
    np.testing.assert_allclose(measured[:7] / resolution, np.round(measured[:7] / resolution), atol=1e-9)
    assert np.abs(measured[:7] - x[:7]).max() <= resolution / 2 + 1e-15 and np.array_equal(measured[7:], x[7:])


class _Coast(JointSpaceController):
    """Commands zero torque."""

    def _control(self, context, u):
        return np.zeros(self._n), []


def test_damping_dissipates_the_kinetic_energy_it_should():
    """Planar arm coasting (zero torque, no gravity in its plane): d KE/dt = -v^T D v."""
    damping = (0.3, 0.2, 0.1)
    law = _Coast(arms.make_control_plant("planar3"), 1e-3)
    loop = build_joint_space_loop(
        law, np.zeros(3), model="planar3", effects=PlantEffects(damping=damping), monitor_plant=False
    )
    logs = simulate(loop, np.array([0.3, 0.2, 0.1]), 1.0, v0=np.array([1.0, -0.5, 0.8]), accuracy=1e-10)
    plant = arms.make_control_plant("planar3")
    context = plant.CreateDefaultContext()
    energy = []
    for q, v in zip(logs["q"], logs["v"]):
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        energy.append(plant.CalcKineticEnergy(context))
    dissipated = np.trapezoid((logs["v"] ** 2 * np.array(damping)).sum(axis=1), logs["t"])
    np.testing.assert_allclose(energy[0] - energy[-1], dissipated, rtol=1e-3)
    assert energy[-1] < 0.9 * energy[0]  # 15 % of the energy goes in 1 s


@pytest.mark.parametrize(
    "effects, match",
    [
        (PlantEffects(effort_limits=(1.0, 2.0)), "effort_limits"),
        (PlantEffects(damping=(-1.0,) * 7), "damping"),
        (PlantEffects(position_noise=-1.0), "position_noise"),
        (PlantEffects(velocity_noise=float("nan")), "velocity_noise"),
        (PlantEffects(encoder_counts=0), "encoder_counts"),
        (PlantEffects(delay=1), "delay"),
        (PlantEffects(seed=-1), "seed"),
    ],
)
def test_bad_effects_are_refused_with_their_name(effects, match):
    with pytest.raises((ValueError, TypeError), match=rf"^{match}:"):
        build_joint_space_loop(pd(), QD, effects=effects)
