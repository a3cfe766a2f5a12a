"""The task-space Slotine-Li law: Jdot against Drake's bias acceleration and finite differences, one update
against numpy written from the equations (numpy's pseudo-inverse, Drake's mass matrix and gravity, the
Christoffel C from finite differences of M), qddot_r against finite differences of qdot_r along a motion,
the singularity handling, and short closed loops."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from reference import ROOT_ARM3, christoffel_matrix

from acpp_drake import arms
from acpp_drake.adaptation.parameters import pseudo_inertias
from acpp_drake.adaptation.task_kinematics import TaskKinematics
from acpp_drake.controllers import TaskSpaceAdaptiveController
from acpp_drake.diagrams import build_operational_space_loop, simulate
from acpp_drake.trajectories import CircleTaskTrajectory

LINKS3 = ["planar3_link_1", "planar3_link_2", "planar3_link_3"]
LBR_LINKS = [f"lbr4p_link_{i}" for i in range(1, 8)]
PLANAR = dict(frame="planar3_tip", task_rows=(0, 1), joint_limits=([0.0] * 3, [np.pi / 2] * 3), bodies=LINKS3)
LBR = dict(frame="lbr4p_link_7", task_rows=(0, 1, 2), bodies=LBR_LINKS)
CASES = {"planar3": PLANAR, "lbr4p": LBR}


@pytest.mark.parametrize(
    "model, frame, rows",
    [("lbr4p", "lbr4p_link_7", (0, 1, 2)), ("planar3", "planar3_tip", (0, 1)), (ROOT_ARM3, "arm3_link_3", (0, 2))],
)
def test_jacobian_derivative_is_drakes_bias_acceleration_polarised_and_the_derivative_of_j(model, frame, rows):
    plant = arms.make_control_plant(model)
    kinematics = TaskKinematics(plant, frame, rows)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    n = plant.num_velocities()
    q, v = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    plant.SetPositions(context, q)
    J, Jdot = kinematics.jacobian_and_derivative(context, v)

    def bias(w):  # Drake's Jdot(q, w) w: a symmetric bilinear form in w (x is a function of q alone)
        plant.SetVelocities(context, w)
        a = plant.CalcBiasTranslationalAcceleration(
            context, JacobianWrtVariable.kV, kinematics.frame, np.zeros(3), plant.world_frame(), plant.world_frame()
        )
        return a[list(rows), 0]

    polarised = np.column_stack([(bias(v + e) - bias(v - e)) / 4 for e in np.eye(n)])
    np.testing.assert_allclose(Jdot, polarised, atol=1e-12)
    step = 1e-6
    plant.SetPositions(context, q + step * v)
    ahead = kinematics.jacobian(context)
    plant.SetPositions(context, q - step * v)
    behind = kinematics.jacobian(context)
    np.testing.assert_allclose(Jdot, (ahead - behind) / (2 * step), atol=1e-8)
    plant.SetPositions(context, q)
    np.testing.assert_allclose(J, kinematics.jacobian(context), atol=1e-15)


def make(model, plant=None, **change):
    options = dict(task_gain=10.0, kd=50.0, period=1e-3, nullspace_gain=0.5, **CASES[model])
    options.update(change)
    return TaskSpaceAdaptiveController(plant or arms.make_control_plant(model), **options)


def update(controller, state, trajectory, tau_n=None, a_hat=None):
    context = controller.CreateDefaultContext()
    controller.GetInputPort("estimated_state").FixValue(context, state)
    controller.GetInputPort("desired_task_trajectory").FixValue(context, trajectory)
    if tau_n is not None:
        controller.GetInputPort("nullspace_torque").FixValue(context, tau_n)
    if a_hat is not None:
        context.SetDiscreteState(2, a_hat)
    values = controller.EvalUniquePeriodicDiscreteUpdate(context)
    return [values.get_vector(i).CopyToVector() for i in range(values.num_groups())]


def numpy_reference(plant, frame, rows, q, v, trajectory, Lambda, weights, centre):
    """qdot_r = J^+ (xdot_d - Lambda e) + (I - J^+ J) nu_0 with numpy's pseudo-inverse, nu_0 the centring."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    F = plant.GetFrameByName(frame)
    p = plant.CalcPointsPositions(context, F, np.zeros(3), plant.world_frame())[list(rows), 0]
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, F, np.zeros(3), plant.world_frame(), plant.world_frame()
    )[list(rows)]
    m = len(rows)
    Jp = np.linalg.pinv(J)
    nu0 = -weights * (q - centre)
    return Jp @ (trajectory[m : 2 * m] - Lambda * (p - trajectory[:m])) + (np.eye(len(q)) - Jp @ J) @ nu0, p, J


@pytest.mark.parametrize("model", ["planar3", "lbr4p"])
def test_one_update_is_the_task_space_slotine_li_law(model):
    plant = arms.make_control_plant(model)
    controller = make(model, plant, rule="gradient", parameter_gain=0.7, rotor_gain=0.3, initial_rotor_inertia=0.02)
    n, m = plant.num_velocities(), len(CASES[model]["task_rows"])
    rng = np.random.default_rng(5)
    q = (
        np.full(n, np.pi / 4) if model == "planar3" else np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.1])
    ) + rng.uniform(-0.1, 0.1, n)
    v = rng.uniform(-0.5, 0.5, n)
    trajectory = rng.uniform(-0.3, 0.3, 3 * m)
    tau_n = rng.uniform(-1, 1, n)
    lower, upper = (
        (np.array(PLANAR["joint_limits"][0]), np.array(PLANAR["joint_limits"][1]))
        if model == "planar3"
        else (plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits())
    )
    weights, centre = 0.5 / (upper - lower) ** 2, 0.5 * (lower + upper)
    qdot_r, x, J = numpy_reference(
        plant, CASES[model]["frame"], CASES[model]["task_rows"], q, v, trajectory, 10.0, weights, centre
    )
    qdot_r2, qddot_r, damping = controller.reference(q, v, trajectory)
    assert damping == 0.0
    np.testing.assert_allclose(qdot_r2, qdot_r, atol=1e-12)
    a_hat = rng.uniform(0.01, 0.05, n)
    torque, pi_next, a_next, _, task_error, s_out, _ = update(
        controller, np.concatenate([q, v]), trajectory, tau_n, a_hat
    )
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    M = plant.CalcMassMatrix(context)
    g = -plant.CalcGravityGeneralizedForces(context)
    s = v - qdot_r
    Jp = np.linalg.pinv(J)
    expected = (
        M @ qddot_r
        + christoffel_matrix(plant, q, v) @ qdot_r
        + g
        + a_hat * qddot_r
        - 50.0 * s
        + (np.eye(n) - Jp @ J).T @ tau_n
    )
    np.testing.assert_allclose(torque, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
    np.testing.assert_allclose(a_next, a_hat - 1e-3 * 0.3 * qddot_r * s, atol=1e-14)
    Y = controller.regressor.regressor(q, v, qdot_r, qddot_r)[:, : 10 * len(CASES[model]["bodies"])]
    pi0 = controller.regressor.parameters()[: 10 * len(CASES[model]["bodies"])]
    np.testing.assert_allclose(pi_next, pi0 - 1e-3 * 0.7 * Y.T @ s, atol=1e-12)
    np.testing.assert_allclose(
        task_error, np.concatenate([x - trajectory[:m], J @ v - trajectory[m : 2 * m]]), atol=1e-14
    )
    np.testing.assert_allclose(s_out, s, atol=1e-12)


@pytest.mark.parametrize("damped", [False, True])
@pytest.mark.parametrize("model", ["planar3", "lbr4p"])
def test_reference_acceleration_is_the_time_derivative_of_the_reference_velocity(model, damped):
    # With damping_threshold above every manipulability the damped pseudo-inverse acts at every sample.
    controller = make(model, **({"damping_threshold": 50.0, "max_damping": 0.3} if damped else {}))
    n, m = controller.control_plant.num_velocities(), len(CASES[model]["task_rows"])
    base = np.full(n, np.pi / 4) if model == "planar3" else np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.1])
    w, phase = np.linspace(0.7, 1.9, n), np.linspace(0, 2, n)

    def q_of(t):
        return base + 0.2 * np.sin(w * t + phase), 0.2 * w * np.cos(w * t + phase)

    circle = np.linspace(0.3, 0.8, m)

    def trajectory(t):  # x_d, xdot_d, xddot_d of sin(circle t)
        return np.concatenate(
            [0.1 * np.sin(circle * t), 0.1 * circle * np.cos(circle * t), -0.1 * circle**2 * np.sin(circle * t)]
        )

    step = 1e-5
    for t in (0.3, 1.1):
        qdot_r = [controller.reference(*q_of(t + sign * step), trajectory(t + sign * step))[0] for sign in (1, -1)]
        _, qddot_r, damping = controller.reference(*q_of(t), trajectory(t))
        assert (damping > 0) == damped
        np.testing.assert_allclose(qddot_r, (qdot_r[0] - qdot_r[1]) / (2 * step), atol=2e-7)


def test_a_singular_configuration_raises_and_the_damped_pseudo_inverse_is_bounded():
    controller = make("planar3", damping_threshold=0.2, max_damping=0.1, singularity_tolerance=1e-3)
    with pytest.raises(RuntimeError, match="kinematic singularity at t = 0 s .*manipulability"):
        update(controller, np.zeros(6), np.array([3.0, 0.0, 0, 0, 0, 0]))
    near = np.array([0.0, 0.02, 0.0])  # manipulability ~0.04: damped
    plant = controller.control_plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, near)
    J = controller.kinematics.jacobian(context)
    w = np.sqrt(np.linalg.det(J @ J.T))
    assert 1e-3 < w < 0.2
    xdot_r = np.array([0.0, 1.0])
    qdot_r, _, damping = controller.reference(
        near, np.zeros(3), np.concatenate([controller.kinematics.position(context), xdot_r, [0, 0]])
    )
    assert damping == pytest.approx(0.1 * (1 - w / 0.2))
    damped_inverse = J.T @ np.linalg.inv(J @ J.T + damping**2 * np.eye(2))
    np.testing.assert_allclose(
        qdot_r,
        damped_inverse @ xdot_r + (np.eye(3) - damped_inverse @ J) @ (-0.5 / (np.pi / 2) ** 2 * (near - np.pi / 4)),
        atol=1e-12,
    )
    assert np.linalg.norm(damped_inverse, 2) <= 1 / (2 * damping)


def test_estimate_outputs_line_up_with_their_names():
    controller = make("lbr4p", rule="natural")
    context = controller.CreateDefaultContext()
    assert (
        controller.GetOutputPort("inertial_parameter_estimate").Eval(context).size
        == len(controller.parameter_names)
        == 70
    )
    assert controller.parameter_names[0] == "lbr4p_link_1.m"
    assert (
        controller.GetOutputPort("actuator_inertia_estimate").Eval(context).size == len(controller.actuator_names) == 7
    )
    assert controller.GetOutputPort("task_error").size() == 6
    assert not controller.HasInputPort("nullspace_reference")
    assert make("lbr4p", nullspace_objective="input", nullspace_gain=None).HasInputPort("nullspace_reference")


def test_the_input_objective_takes_nu0_and_its_derivative_from_its_port():
    controller = make("planar3", nullspace_objective="input", nullspace_gain=None, joint_limits=None)
    centring = make("planar3")
    q, v = np.array([0.7, 0.9, 0.6]), np.array([0.1, -0.2, 0.3])
    trajectory = np.array([0.1, 2.2, 0.0, 0.1, 0.0, 0.0])
    lower, upper = np.zeros(3), np.full(3, np.pi / 2)
    weights = 0.5 / (upper - lower) ** 2
    given = np.concatenate([-weights * (q - np.pi / 4), -weights * v])
    np.testing.assert_allclose(
        controller.reference(q, v, trajectory, given)[:2], centring.reference(q, v, trajectory)[:2], atol=1e-14
    )


@pytest.mark.parametrize(
    "change, pattern",
    [
        (dict(task_gain=-1.0), "^task_gain:"),
        (dict(kd=[1.0, 2.0]), "^kd:"),
        (dict(nullspace_objective="centre"), "^nullspace_objective:"),
        (dict(nullspace_gain=-0.1), "^nullspace_gain:"),
        (
            dict(nullspace_objective="none", joint_limits=None),
            "^nullspace_gain: only the 'joint_limit_centring' objective",
        ),
        (
            dict(rule="gradient", rotor_beta=0.01, adapt_rotor_inertia=False),
            "^rotor_beta: projects adapted rotor estimates",
        ),
        (dict(joint_limits=([0.0] * 3, [-1.0] * 3)), "^joint_limits:"),
        (dict(joint_limits=None), "^nullspace_objective: 'joint_limit_centring' needs finite joint limits"),
        (dict(damping_threshold=1e-5), "^damping_threshold:"),
        (dict(max_damping=0.0), "^max_damping:"),
        (dict(rule="natural", rotor_beta=0.01), "^rotor_beta:"),
        (dict(rule="gradient", rotor_beta=0.1, initial_rotor_inertia=0.05), "^initial_rotor_inertia:"),
        (dict(bodies=["planar3_tip"], rule="natural"), r"^initial_parameters: .*\['planar3_tip'\]"),  # named: refused
        (dict(task_rows=(0, 1, 2)), "^task_rows:"),
    ],
)
def test_bad_input_is_reported_under_its_name(change, pattern):
    with pytest.raises((ValueError, TypeError), match=pattern):
        make("planar3", **change)


def test_with_the_exact_model_and_no_adaptation_it_tracks_the_circle_and_a_wrong_model_does_not():
    def run(plant):
        controller = make("planar3", plant, adapt=False, adapt_rotor_inertia=False, initial_rotor_inertia=0.0)
        loop = build_operational_space_loop(controller, CircleTaskTrajectory((0.0, 2.0), 0.1, 1.0), model="planar3")
        logs = simulate(loop, np.array([0.8, 0.75, 0.8]), 3.0)
        return np.linalg.norm(logs["task_error"][logs["t"] >= 2.5, :2], axis=1).max()

    exact = run(arms.make_control_plant("planar3"))
    wrong = run(arms.make_control_plant("planar3", mass_scale=0.5, inertia_scale=0.5))
    assert exact < 1e-6 < wrong
    assert wrong > 20 * exact


def test_natural_adaptation_keeps_every_estimate_physically_consistent_through_a_start_up_transient():
    # A high gain through the start-up transient (5 cm off the circle at Lambda = 10) moves the masses by
    # factors: each sample's pseudo-inertias must stay positive definite all the same.
    wrong = arms.make_control_plant("planar3", mass_scale=0.5, inertia_scale=0.5)
    controller = make(
        "planar3",
        wrong,
        rule="natural",
        parameter_gain=[20.0, 20.0, 20.0],
        adapt_rotor_inertia=False,
        initial_rotor_inertia=0.0,
    )
    loop = build_operational_space_loop(controller, CircleTaskTrajectory((0.0, 2.0), 0.1, 1.0), model="planar3")
    logs = simulate(loop, np.array([0.8, 0.75, 0.8]), 3.0)
    estimates = logs["inertial_parameter_estimate"]
    assert np.linalg.eigvalsh(pseudo_inertias(estimates.reshape(-1, 10)))[:, 0].min() > 0
    masses = estimates[:, ::10]
    assert np.abs(masses[-1] / masses[0] - 1).max() > 0.5
    assert np.linalg.norm(logs["task_error"][-1, :2]) < 1e-2


def test_estimates_are_held_before_the_adaptation_start_and_move_after_it():
    wrong = arms.make_control_plant("planar3", mass_scale=0.5, inertia_scale=0.5)
    controller = make(
        "planar3",
        wrong,
        rule="natural",
        parameter_gain=1e3,
        adapt_rotor_inertia=False,
        initial_rotor_inertia=0.0,
        adaptation_start=0.05,
    )
    loop = build_operational_space_loop(controller, CircleTaskTrajectory((0.0, 2.0), 0.1, 1.0), model="planar3")
    logs = simulate(loop, np.array([0.8, 0.75, 0.8]), 0.1)
    estimates, t = logs["inertial_parameter_estimate"], logs["t"]
    assert np.array_equal(estimates[t <= 0.05], np.broadcast_to(estimates[0], estimates[t <= 0.05].shape))
    assert not np.array_equal(estimates[-1], estimates[0])
    with pytest.raises(ValueError, match="^adaptation_start:"):
        make("planar3", adaptation_start=-1.0)


def test_tee_yan_estimate_names_line_up_with_its_estimate_output():
    from acpp_drake.controllers import AdaptiveOperationalSpaceController

    controller = AdaptiveOperationalSpaceController(
        arms.make_control_plant("planar3"),
        frame="planar3_tip",
        task_rows=(0, 1),
        kz=2.0,
        knu=4.0,
        gamma=0.5,
        gamma_d=0.1,
        gamma_n=0.8,
        epsilon=1.6,
        initial_beta=0.01,
        initial_phi_d=0.5,
        phi_d_min=0.01,
    )
    size = controller.GetOutputPort("parameter_estimates").Eval(controller.CreateDefaultContext()).size
    assert len(controller.estimate_names) == size > len(controller.parameter_names)
    for key, block in controller.estimate_slices.items():
        assert all(
            name.startswith(key.replace("_hat", "_hat[") if key != "beta_hat" else "beta_hat")
            for name in controller.estimate_names[block]
        )


def test_bodies_all_skips_the_massless_tip_with_a_notice():
    """The planar arm's tip frame is a massless body: 'all' adapts the three links and says so."""
    with pytest.warns(UserWarning, match=r"bodies='all': \['planar3_tip'\] have no mass and are not adapted"):
        law = TaskSpaceAdaptiveController(
            arms.make_control_plant("planar3"),
            **{**PLANAR, "bodies": "all"},
            task_gain=5.0,
            kd=5.0,
            rule="natural",
            adapt_rotor_inertia=False,
        )
    assert "planar3_tip" not in " ".join(law.parameter_names) and len(law.parameter_names) == 30
