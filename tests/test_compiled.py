"""Compiled laws (Drake C++ systems only) against the Python LeafSystems they are compiled from, and their
AutoDiff and symbolic forms."""

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.symbolic import Evaluate, Expression, Jacobian, MakeVectorContinuousVariable
from pydrake.systems.framework import DiagramBuilder
from reference import ROOT_ARM3

from acpp_drake import arms
from acpp_drake.controllers import AdaptiveOperationalSpaceController, InertialParameterAdaptiveController
from acpp_drake.controllers.compiled import compile_controller
from acpp_drake.diagrams import build_joint_space_loop, simulate
from acpp_drake.studies.specs import JointSpaceRun

LAWS = ["idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive"]
CASES = {  # model: (q0, q_d)
    "lbr4p": ((0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0), (0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0)),
    "planar3": ((0.3, 0.5, -0.4), (0.9, -0.2, 0.6)),
    str(ROOT_ARM3): ((0.1, 0.2, -0.3), (0.6, -0.5, 0.4)),
}


def run_spec(law, model, period, duration):
    q0, q_d = CASES[model]
    n = len(q0)
    return JointSpaceRun(
        name=law,
        controller=law,
        q0=q0,
        q_d=q_d,
        duration=duration,
        period=period,
        kp=9.0,
        kv=6.0,
        initial_estimate=tuple(np.linspace(0.05, 0.1, n)),
        model=model,
        beta=0.015,
        beta_max=3.0,
    )


@pytest.mark.parametrize("model", list(CASES))
@pytest.mark.parametrize("period, duration", [(1e-3, 3.0), (0.025, 3.0)])
def test_compiled_law_equals_the_python_law(model, period, duration):
    for law in LAWS:
        spec = run_spec(law, model, period, duration)
        python = simulate(
            build_joint_space_loop(spec.make_controller(), np.array(spec.q_d), model=model, monitor_plant=False),
            np.array(spec.q0),
            duration,
        )
        compiled = compile_controller(spec.make_controller())
        logs = simulate(
            build_joint_space_loop(compiled, np.array(spec.q_d), model=model, monitor_plant=False),
            np.array(spec.q0),
            duration,
        )
        assert np.abs(python["q"] - python["q"][0]).max() > 1e-2  # the arm moves
        for key in ("q", "v", "torque") + (("estimate",) if "estimate" in python else ()):
            np.testing.assert_allclose(
                logs[key], python[key], rtol=0, atol=1e-10 * max(1.0, np.abs(python[key]).max()), err_msg=f"{law} {key}"
            )


@pytest.mark.parametrize("model", list(CASES))
def test_compiled_law_equals_the_python_law_along_a_moving_reference(model):
    """v_d and qddot_d enter every law: a cubic trajectory exercises those columns of the input maps."""
    from pydrake.trajectories import PiecewisePolynomial

    q0, q_d = (np.array(x) for x in CASES[model])
    times = np.linspace(0.0, 1.0, 6)
    samples = np.outer(q0, 1 - times) + np.outer(q_d, times) + 0.1 * np.sin(3 * times)
    trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, samples, np.zeros(len(q0)), np.zeros(len(q0))
    )
    for law in LAWS:
        spec = run_spec(law, model, 0.005, 1.0)
        python = simulate(
            build_joint_space_loop(spec.make_controller(), trajectory, model=model, monitor_plant=False), q0, 1.0
        )
        compiled = simulate(
            build_joint_space_loop(spec.make_controller(), trajectory, model=model, monitor_plant=False, compiled=True),
            q0,
            1.0,
        )
        np.testing.assert_allclose(
            compiled["torque"],
            python["torque"],
            rtol=0,
            atol=1e-10 * max(1.0, np.abs(python["torque"]).max()),
            err_msg=law,
        )


@pytest.mark.parametrize("law", LAWS)
def test_compiled_law_equals_the_python_law_with_one_gain_per_joint(law):
    """The rule's gains are one per joint: the compiled input maps carry the diagonal gains as they are."""
    q0, q_d = CASES["lbr4p"]
    kv = (60.1, 95.6, 56.7, 39.0, 17.7, 17.7, 17.4)
    spec = JointSpaceRun(
        name=law,
        controller=law,
        q0=q0,
        q_d=q_d,
        duration=1.0,
        period=0.005,
        kp=tuple(1.5 * np.array(kv)),
        kv=kv,
        initial_estimate=tuple(np.linspace(0.05, 0.1, 7)),
        beta=0.015,
        beta_max=3.0,
    )
    python = simulate(
        build_joint_space_loop(spec.make_controller(), np.array(q_d), monitor_plant=False), np.array(q0), 1.0
    )
    compiled = simulate(
        build_joint_space_loop(spec.make_controller(), np.array(q_d), monitor_plant=False, compiled=True),
        np.array(q0),
        1.0,
    )
    np.testing.assert_allclose(
        compiled["torque"], python["torque"], rtol=0, atol=1e-10 * max(1.0, np.abs(python["torque"]).max())
    )
    scalar = simulate(
        build_joint_space_loop(
            run_spec(law, "lbr4p", 0.005, 1.0).make_controller(), np.array(q_d), monitor_plant=False
        ),
        np.array(q0),
        1.0,
    )
    assert np.abs(scalar["torque"] - python["torque"]).max() > 1.0  # the per-joint gains do change the law


def test_ports_names_and_the_optional_acceleration():
    spec = run_spec("acpp", "lbr4p", 0.025, 1.0)
    compiled = compile_controller(spec.make_controller())
    assert [compiled.get_input_port(i).get_name() for i in range(compiled.num_input_ports())] == [
        "estimated_state",
        "desired_state",
        "desired_acceleration",
    ]
    assert [compiled.get_output_port(i).get_name() for i in range(compiled.num_output_ports())] == [
        "actuation",
        "actuator_inertia_estimate",
    ]
    assert compiled.period == 0.025
    without = compile_controller(spec.make_controller(), has_desired_acceleration=False)
    assert not without.HasInputPort("desired_acceleration")
    a = simulate(
        build_joint_space_loop(spec.make_controller(), np.array(spec.q_d), monitor_plant=False), np.array(spec.q0), 1.0
    )
    b = simulate(build_joint_space_loop(without, np.array(spec.q_d), monitor_plant=False), np.array(spec.q0), 1.0)
    np.testing.assert_allclose(b["torque"], a["torque"], atol=1e-10)  # a set-point: the Python law reads zero there


def discrete_update(system, state, desired, desired_acceleration=None) -> np.ndarray:
    """Every discrete state group after one update at the given inputs, concatenated."""
    context = system.CreateDefaultContext()
    system.GetInputPort("estimated_state").FixValue(context, state)
    system.GetInputPort("desired_state").FixValue(context, desired)
    if desired_acceleration is not None:
        system.GetInputPort("desired_acceleration").FixValue(context, desired_acceleration)
    values = system.EvalUniquePeriodicDiscreteUpdate(context)
    return np.concatenate([values.get_vector(i).CopyToVector() for i in range(values.num_groups())])


@pytest.mark.parametrize("model", list(CASES))
def test_without_the_acceleration_port_every_law_reads_zero_there(model):
    """Compiled without ``desired_acceleration``, the matrices lose its columns: one update equals the Python
    law's with its optional port unconnected, at random states and moving references (``v_d`` != 0)."""
    rng = np.random.default_rng(3)
    for law in LAWS:
        spec = run_spec(law, model, 0.01, 1.0)
        n = len(spec.q0)
        without = compile_controller(spec.make_controller(), has_desired_acceleration=False)
        python = spec.make_controller()
        for _ in range(3):
            state, desired = rng.uniform(-1, 1, 2 * n), rng.uniform(-1, 1, 2 * n)
            expected = discrete_update(python, state, desired)
            np.testing.assert_allclose(
                discrete_update(without, state, desired),
                expected,
                rtol=0,
                atol=1e-12 * max(1.0, np.abs(expected).max()),
                err_msg=law,
            )


def test_laws_that_cannot_be_compiled_are_refused():
    plant = arms.make_control_plant("lbr4p")
    with pytest.raises(
        TypeError, match="^controller: only IDFLController, PDController, AdaptiveActuatorInertiaController"
    ):
        compile_controller(InertialParameterAdaptiveController(plant, kp=9, kv=6, alpha=1.5, period=0.01))
    with pytest.raises(TypeError, match="^controller: "):
        compile_controller(
            AdaptiveOperationalSpaceController(
                arms.make_control_plant("planar3"),
                frame="planar3_tip",
                task_rows=(0, 1),
                kz=2,
                knu=4,
                gamma=0.5,
                gamma_d=0.1,
                gamma_n=0.8,
                epsilon=1.6,
                initial_beta=0.01,
                initial_phi_d=0.5,
                phi_d_min=0.01,
            )
        )


def autodiff_update_gradient(compiled, x, desired, a_d) -> np.ndarray:
    """d(every discrete state group after one update) / d(estimated_state), from the law's AutoDiff form."""
    n = len(x) // 2
    autodiff = compiled.ToAutoDiffXd()
    context = autodiff.CreateDefaultContext()
    autodiff.GetInputPort("estimated_state").FixValue(context, InitializeAutoDiff(x))
    autodiff.GetInputPort("desired_state").FixValue(context, InitializeAutoDiff(desired, np.zeros((2 * n, 2 * n))))
    autodiff.GetInputPort("desired_acceleration").FixValue(context, InitializeAutoDiff(a_d, np.zeros((n, 2 * n))))
    values = autodiff.EvalUniquePeriodicDiscreteUpdate(context)
    return np.vstack([ExtractGradient(values.get_vector(i).CopyToVector()) for i in range(values.num_groups())])


@pytest.mark.parametrize("law", ["idfl", "pd", "acpp", "acpp_box", "acpp_natural"])
def test_autodiff_torque_derivative_equals_finite_differences(law):
    spec = run_spec(law, "lbr4p", 0.025, 1.0)
    compiled = compile_controller(spec.make_controller())
    n = 7
    rng = np.random.default_rng(3)
    x, desired, a_d = rng.uniform(-1, 1, 2 * n), rng.uniform(-1, 1, 2 * n), rng.uniform(-1, 1, n)

    def torque(state):
        return discrete_update(compiled, state, desired, a_d)

    step = 1e-6
    finite = np.column_stack([(torque(x + step * e) - torque(x - step * e)) / (2 * step) for e in np.eye(2 * n)])
    exact = autodiff_update_gradient(compiled, x, desired, a_d)
    rows = finite.shape[0]
    np.testing.assert_allclose(exact[:rows], finite, atol=1e-5 * max(1.0, np.abs(finite).max()))
    # The torque's velocity columns in closed form, at qdot = 0 with qdot_d = alpha qtilde (so qdot_r = 0: the
    # terms C(q, qdot) qdot and C(q, qdot) qdot_r have zero velocity derivative there), with M(q) from a
    # separate plant and the laws' gains K_v = 6, alpha = 1.5 and initial estimate a_hat (run_spec):
    #   PD   u = -K_p qtilde - K_v qtilde_dot + M qddot_d + C qdot + g           -> du/dqdot = -K_v I
    #   IDFL u = M (qddot_d - K_v qtilde_dot - K_p qtilde) + C qdot + g          -> du/dqdot = -K_v M
    #   ACPP u = ... + (M + diag(a_hat)) (qddot_d - alpha qtilde_dot) + C qdot_r -> du/dqdot = -K_v I - alpha (M + diag(a_hat))
    q, q_d = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    plant = arms.make_control_plant("lbr4p")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    M = plant.CalcMassMatrix(context)
    kv, alpha, a_hat = 6.0, 1.5, np.linspace(0.05, 0.1, n)
    expected = {"pd": -kv * np.eye(n), "idfl": -kv * M}.get(law, -kv * np.eye(n) - alpha * (M + np.diag(a_hat)))
    at_rest = autodiff_update_gradient(
        compiled, np.concatenate([q, np.zeros(n)]), np.concatenate([q_d, alpha * (q - q_d)]), a_d
    )
    np.testing.assert_allclose(at_rest[:n, n:], expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_the_closed_loop_converts_to_autodiff_and_symbolic():
    spec = run_spec("acpp", "lbr4p", 0.025, 1.0)
    builder = DiagramBuilder()
    plant = builder.AddSystem(arms.make_true_plant("lbr4p"))
    controller = builder.AddSystem(compile_controller(spec.make_controller(), has_desired_acceleration=False))
    from pydrake.systems.primitives import ConstantVectorSource

    target = builder.AddSystem(ConstantVectorSource(np.concatenate([spec.q_d, np.zeros(7)])))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(target.get_output_port(), controller.GetInputPort("desired_state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    diagram = builder.Build()
    # Each scalar type evaluates the same loop: the arm's state derivative and the law's one update at a moving
    # state, against the double diagram (value), the kinematics d qdot / dx = [0 I] (known), finite
    # differences of the double update (AutoDiff) and the AutoDiff gradient (symbolic, with qdot as variables).
    x = np.concatenate([spec.q0, np.linspace(-0.3, 0.3, 7)])
    context = diagram.CreateDefaultContext()

    def update(state):
        context.SetContinuousState(state)
        return diagram.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()

    step = 1e-6
    finite = np.column_stack([(update(x + step * e) - update(x - step * e)) / (2 * step) for e in np.eye(14)])
    expected_update = update(x)
    expected_derivatives = diagram.EvalTimeDerivatives(context).CopyToVector()
    autodiff = diagram.ToAutoDiffXd()
    autodiff_context = autodiff.CreateDefaultContext()
    autodiff_context.SetContinuousState(InitializeAutoDiff(x))
    derivatives = autodiff.EvalTimeDerivatives(autodiff_context).CopyToVector()
    np.testing.assert_allclose(ExtractValue(derivatives)[:, 0], expected_derivatives, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(ExtractGradient(derivatives)[:7], np.hstack([np.zeros((7, 7)), np.eye(7)]))
    updated = autodiff.EvalUniquePeriodicDiscreteUpdate(autodiff_context).get_vector(0).CopyToVector()
    np.testing.assert_allclose(ExtractValue(updated)[:, 0], expected_update, rtol=1e-12, atol=1e-12)
    gradient = ExtractGradient(updated)
    np.testing.assert_allclose(gradient, finite, rtol=0, atol=1e-6 * np.abs(finite).max())
    symbolic = diagram.ToSymbolic()
    symbolic_context = symbolic.CreateDefaultContext()
    velocities = MakeVectorContinuousVariable(7, "v")
    symbolic_context.SetContinuousState(np.concatenate([[Expression(value) for value in x[:7]], velocities]))
    at = dict(zip(velocities, x[7:]))
    symbolic_update = symbolic.EvalUniquePeriodicDiscreteUpdate(symbolic_context).get_vector(0).CopyToVector()
    np.testing.assert_allclose(Evaluate(symbolic_update, at)[:, 0], expected_update, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        Evaluate(Jacobian(symbolic_update, velocities), at),
        gradient[:, 7:],
        rtol=0,
        atol=1e-12 * np.abs(gradient).max(),
    )
    symbolic_derivatives = symbolic.EvalTimeDerivatives(symbolic_context).CopyToVector()
    np.testing.assert_allclose(Evaluate(symbolic_derivatives, at)[:, 0], expected_derivatives, rtol=1e-12, atol=1e-12)
    # The law adds no continuous state to the loop (its symbolic update is stateless): only the arm's.
    assert diagram.CreateDefaultContext().num_continuous_states() == 14
    assert controller.CreateDefaultContext().num_continuous_states() == 0


def test_a_compiled_law_fails_where_its_python_law_does():
    """Drake's systems cannot raise: simulate checks the torque a compiled law holds after every step, so a run
    whose torque runs away (ACPP natural with an absurd gain at T = 10 ms: 1e4 x the effort limit at
    t = 1.23 s) fails at the same sample with the Python law's message, instead of running on until NaN."""
    from acpp_drake.arms.effects import PlantEffects

    spec = dict(
        name="runaway",
        controller="acpp_natural",
        q0=(0.0, 0.52, 0.0, -1.75, 0.0, 0.0, 0.0),
        q_d=(0.0, 1.57, -1.57, -1.75, 0.0, 0.0, 0.0),
        duration=3.0,
        period=0.01,
        kp=9.0,
        kv=6.0,
        adaptation_gain=50.0,
        initial_estimate=(0.1, 0.05, 0.04, 0.03, 0.02, 0.02, 0.02),
        monitor=False,
        effects=PlantEffects(effort_limits=True),
    )
    messages = {}
    for compiled in (False, True):
        with pytest.raises(
            RuntimeError,
            match=r"runaway: simulation failed at t = 1\.23[0-9]* s: runaway: the torque of generalized velocity \d ran away at t = 1\.23 s",
        ) as failure:
            JointSpaceRun(**spec, compiled=compiled).execute()
        messages[compiled] = str(failure.value).split(" s: ", 1)[1]
    assert messages[True] == messages[False]
