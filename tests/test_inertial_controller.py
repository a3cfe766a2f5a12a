"""The full-parameter adaptive law: one update against the equation written with Drake's own dynamics of
the estimated model, the update rules, physical consistency at every sample, short closed loops."""

import numpy as np
import pytest
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.trajectories import PiecewisePolynomial
from reference import ROOT_ARM3

from acpp_drake import adaptation, arms
from acpp_drake.controllers import InertialParameterAdaptiveController
from acpp_drake.diagrams import build_joint_space_loop, simulate

T = 0.005
GAINS = dict(kp=100.0, kv=20.0, alpha=2.0, period=T)


def estimated_dynamics(plant, bodies, pi_hat, q, v, w, a, step=1e-6):
    """M_hat a + C_hat(q, v) w + g_hat of the model whose ``bodies`` carry the parameters ``pi_hat``: Drake's
    mass matrix and gravity of a context with those spatial inertias, C by central differences of M."""
    context = plant.CreateDefaultContext()
    for name, pi_i in zip(bodies, np.reshape(pi_hat, (-1, 10))):
        G = adaptation.rotational_inertia_matrix(pi_i) / pi_i[0]
        unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
        plant.GetBodyByName(name).SetSpatialInertiaInBodyFrame(
            context, SpatialInertia(pi_i[0], pi_i[1:4] / pi_i[0], unit, True)
        )

    def mass(qq):
        plant.SetPositions(context, qq)
        return plant.CalcMassMatrix(context)

    d = np.array([(mass(q + step * e) - mass(q - step * e)) / (2 * step) for e in np.eye(len(q))])
    c = 0.5 * (np.einsum("kij->ijk", d) + np.einsum("jik->ijk", d) - d)
    plant.SetPositions(context, q)
    return mass(q) @ a + np.einsum("ijk,j,k->i", c, v, w) - plant.CalcGravityGeneralizedForces(context)


def one_update(controller, q, v, q_d, v_d, a_d, pi_hat=None, a_hat=None):
    context = controller.CreateDefaultContext()
    controller.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, v]))
    controller.GetInputPort("desired_state").FixValue(context, np.concatenate([q_d, v_d]))
    controller.GetInputPort("desired_acceleration").FixValue(context, a_d)
    if pi_hat is not None:
        context.SetDiscreteState(1, pi_hat)
    if a_hat is not None:
        context.SetDiscreteState(2, a_hat)
    values = controller.EvalUniquePeriodicDiscreteUpdate(context)
    return [values.get_vector(i).CopyToVector() for i in range(4)]


def random_case(n, seed):
    rng = np.random.default_rng(seed)
    q, q_d = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    return q, rng.uniform(-1, 1, n), q_d, rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng


@pytest.mark.parametrize("model", ["lbr4p", ROOT_ARM3])
@pytest.mark.parametrize("rule", ["gradient", "natural"])
def test_one_update_is_slotine_li_with_the_estimated_model(model, rule):
    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    B = plant.MakeActuationMatrix()
    controller = InertialParameterAdaptiveController(
        arms.make_control_plant(model), **GAINS, rule=rule, parameter_gain=0.3, rotor_gain=0.2
    )
    bodies = controller.adapted_bodies
    assert (
        len(controller.parameter_names)
        == 10 * len(bodies)
        == controller.GetOutputPort("inertial_parameter_estimate").size()
    )
    q, v, q_d, v_d, a_d, rng = random_case(n, 4)
    pi_nominal = controller.regressor.parameters()
    # A wrong but physical model: each body scaled, plus a point mass somewhere (P += m [r; 1] [r; 1]^T).
    points = [0.3 * np.outer(np.append(r, 1.0), np.append(r, 1.0)) for r in rng.uniform(-0.1, 0.1, (len(bodies), 3))]
    pi_hat = (
        pi_nominal.reshape(-1, 10) * rng.uniform(0.7, 1.3, (len(bodies), 1))
        + adaptation.parameters_from_pseudo_inertias(np.array(points))
    ).reshape(-1)
    assert all(adaptation.is_physically_consistent(p) for p in pi_hat.reshape(-1, 10))
    a_hat = rng.uniform(0.1, 1.0, n)
    torque, pi_next, a_next, limited = one_update(controller, q, v, q_d, v_d, a_d, pi_hat, a_hat)
    qdot_r, qddot_r = v_d - 2.0 * (q - q_d), a_d - 2.0 * (v - v_d)
    s = v - qdot_r
    u = (
        estimated_dynamics(plant, bodies, pi_hat, q, v, qdot_r, qddot_r)
        + qddot_r * a_hat
        - 20.0 * (v - v_d)
        - 100.0 * (q - q_d)
    )
    np.testing.assert_allclose(B @ torque, u, atol=2e-6 * (1 + np.abs(u).max()))
    y = controller.regressor.regressor(q, v, qdot_r, qddot_r).T @ s  # Y^T s, the regressor tested on its own
    if rule == "gradient":
        np.testing.assert_allclose(pi_next, pi_hat - T * 0.3 * y, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a_next, a_hat - T * 0.2 * qddot_r * s, rtol=1e-12, atol=1e-15)
    else:
        P, P_next = adaptation.pseudo_inertias(pi_hat), adaptation.pseudo_inertias(pi_next)
        assert np.linalg.eigvalsh(P_next)[:, 0].min() > 0
        for i in range(len(bodies)):  # the step's first-order term: dP = -gamma T P S P with <S, V_k> = y_k
            S = adaptation.dual_matrix(y[10 * i : 10 * i + 10])
            np.testing.assert_allclose(
                P_next[i] - P[i],
                -0.3 * T * P[i] @ S @ P[i],
                atol=0.05 * T * 0.3 * np.abs(P[i] @ S @ P[i]).max() + 1e-15,
            )
        a0 = 0.05  # the default initial rotor inertia sets the natural rotor gain: 0.2 / 0.05^2
        np.testing.assert_allclose(
            a_next, a_hat * np.exp(np.clip(-T * 0.2 / a0**2 * a_hat * qddot_r * s, -0.2, 0.2)), rtol=1e-12
        )
    assert (
        limited[0] == float(np.count_nonzero(np.abs(T * 0.2 / 0.05**2 * a_hat * qddot_r * s) > 0.2))
        if rule == "natural"
        else limited[0] == 0.0
    )


def test_adapting_named_bodies_only_and_rotors_only():
    plant = arms.make_control_plant("lbr4p")
    one = InertialParameterAdaptiveController(plant, **GAINS, bodies=["lbr4p_link_7"])
    assert one.adapted_bodies == ("lbr4p_link_7",) and one.parameter_names[0] == "lbr4p_link_7.m"
    rotors = InertialParameterAdaptiveController(arms.make_control_plant("lbr4p"), **GAINS, bodies=())
    assert rotors.GetOutputPort("inertial_parameter_estimate").size() == 0 and rotors.parameter_names == ()
    q, v, q_d, v_d, a_d, _ = random_case(7, 1)
    _torque, pi_next, a_next, _ = one_update(rotors, q, v, q_d, v_d, a_d)
    assert pi_next.size == 0 and np.all(a_next > 0)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(rule="euler"), "rule"),
        (dict(bodies="links"), "bodies"),
        (dict(bodies=["no_such_link"]), "bodies"),
        (dict(bodies=["lbr4p_link_7", "lbr4p_link_7"]), "bodies"),
        (dict(parameter_gain=-1.0), "parameter_gain"),
        (dict(parameter_gain=[1.0, 1.0]), "parameter_gain"),
        (dict(initial_parameters=np.zeros(70)), "initial_parameters"),
        (dict(initial_parameters=np.zeros(3)), "initial_parameters"),
        (dict(initial_rotor_inertia=0.0), "initial_rotor_inertia"),
        (dict(rule="gradient", initial_rotor_inertia=-1.0), "initial_rotor_inertia"),
        (dict(max_step=0.0), "max_step"),
        (dict(adapt_rotor_inertia=1), "adapt_rotor_inertia"),
        (dict(alpha=0.0), "alpha"),
    ],
)
def test_bad_arguments_are_refused_with_their_name(change, match):
    with pytest.raises((ValueError, TypeError), match=rf"^{match}:"):
        InertialParameterAdaptiveController(arms.make_control_plant("lbr4p"), **{**GAINS, **change})


def exciting_trajectory(duration, amplitude=0.4):
    times = np.linspace(0.0, duration, int(duration / 0.05) + 1)
    q_d = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
    phases = np.arange(7)[:, None]
    samples = q_d[:, None] + amplitude * np.sin(1.3 * times[None, :] + phases) * np.cos(0.7 * times[None, :])
    return PiecewisePolynomial.CubicShapePreserving(times, samples, zero_end_point_derivatives=False)


def test_exact_model_without_adaptation_tracks_to_the_sampling_floor():
    """bodies=() and adapt_rotor_inertia=False with the true rotor inertias: the exact Slotine-Li law, whose
    only error is the zero-order hold's (first order in T: halving T halves it)."""
    trajectory = exciting_trajectory(1.5)
    peaks = []
    for period in (2e-3, 1e-3):
        controller = InertialParameterAdaptiveController(
            arms.make_control_plant("lbr4p"),
            **{**GAINS, "period": period},
            bodies=(),
            adapt_rotor_inertia=False,
            initial_rotor_inertia=arms.true_reflected_inertia("lbr4p"),
        )
        loop = build_joint_space_loop(controller, trajectory, monitor_plant=False)
        logs = simulate(
            loop, trajectory.value(0).ravel(), 1.5, v0=trajectory.EvalDerivative(0, 1).ravel(), accuracy=1e-10
        )
        peaks.append(np.linalg.norm(logs["q"] - logs["desired_state"][:, :7], axis=1).max())
    assert peaks[1] < 5e-4 and 1.8 < peaks[0] / peaks[1] < 2.2


def test_natural_rule_keeps_every_sample_physically_consistent_where_the_gradient_does_not():
    trajectory = exciting_trajectory(2.0)
    logs = {}
    for rule, gain in (("natural", 50.0), ("gradient", 50.0)):
        controller = InertialParameterAdaptiveController(
            arms.make_control_plant("lbr4p"), **GAINS, rule=rule, parameter_gain=gain
        )
        loop = build_joint_space_loop(controller, trajectory, monitor_plant=False)
        logs[rule] = simulate(loop, trajectory.value(0).ravel(), 2.0, v0=trajectory.EvalDerivative(0, 1).ravel())
    natural = logs["natural"]["inertial_parameter_estimate"].reshape(len(logs["natural"]["t"]), -1, 10)
    gradient = logs["gradient"]["inertial_parameter_estimate"].reshape(len(logs["gradient"]["t"]), -1, 10)
    smallest = lambda estimates: np.linalg.eigvalsh(adaptation.pseudo_inertias(estimates.reshape(-1, 10)))[:, 0]  # noqa: E731
    assert smallest(natural).min() > 0
    assert np.count_nonzero(smallest(gradient) <= 0) > 0


def test_a_trust_region_per_second_scales_with_the_period():
    plant = arms.make_control_plant("lbr4p")
    for period in (1e-3, 5e-3):
        controller = InertialParameterAdaptiveController(plant, **{**GAINS, "period": period}, max_rate=4.0)
        assert controller.max_step == pytest.approx(4.0 * period)
    with pytest.raises(ValueError, match="^max_rate:"):
        InertialParameterAdaptiveController(plant, **GAINS, max_rate=0.0)


@pytest.mark.parametrize("rule", ["gradient", "natural"])
def test_bounds_keep_every_estimate_inside_over_a_closed_loop(rule):
    """A gain that makes the unbounded law leave its set: with upper_parameters and rotor_bounds every sample
    stays inside them (lower_fraction P_up <= P <= P_up, rotors in [low, high]), and the bound acts."""
    trajectory = exciting_trajectory(1.0)
    plant = arms.make_control_plant("lbr4p")
    prior = adaptation.InertialRegressor(plant).parameters()
    upper, floor, low, high = 1.3 * prior, 0.5, 0.01, 0.2
    controller = InertialParameterAdaptiveController(
        plant,
        **GAINS,
        rule=rule,
        parameter_gain=50.0,
        rotor_gain=50.0,
        upper_parameters=upper,
        lower_fraction=floor,
        rotor_bounds=(low, high),
    )
    logs = simulate(
        build_joint_space_loop(controller, trajectory, monitor_plant=False),
        trajectory.value(0).ravel(),
        1.0,
        v0=trajectory.EvalDerivative(0, 1).ravel(),
    )
    P_up = adaptation.pseudo_inertias(upper)
    estimates = logs["inertial_parameter_estimate"].reshape(len(logs["t"]), -1, 10)
    ratios = []
    for sample in estimates[:: max(1, len(estimates) // 50)]:
        P = adaptation.pseudo_inertias(sample.reshape(-1))
        ratios += [np.linalg.eigvals(np.linalg.solve(P_up[b], P[b])).real for b in range(len(P))]
    ratios = np.array(ratios)
    assert ratios.min() >= floor * (1 - 1e-9) and ratios.max() <= 1 + 1e-9
    assert np.isclose(ratios.min(), floor) or np.isclose(ratios.max(), 1.0)  # the bound acted
    assert logs["estimate"].min() >= low and logs["estimate"].max() <= high
    assert logs["limited_steps"][-1] > 0


def test_a_runaway_estimate_raises_naming_it_and_the_time():
    """The natural rule with a huge gain and no bound: its rotor estimates grow with the square of themselves
    until the guard stops the run (before the estimate is non-finite)."""
    trajectory = exciting_trajectory(2.0)
    controller = InertialParameterAdaptiveController(
        arms.make_control_plant("lbr4p"), **GAINS, bodies=(), rotor_gain=1e4, max_step=5.0, initial_rotor_inertia=0.05
    )
    with pytest.raises(
        RuntimeError, match=r"rotor-inertia estimate of lbr4p_motor_\d ran away at t = [0-9.]+ s: [0-9.e+]+ kg m\^2"
    ):
        simulate(
            build_joint_space_loop(controller, trajectory, monitor_plant=False),
            trajectory.value(0).ravel(),
            2.0,
            v0=trajectory.EvalDerivative(0, 1).ravel(),
            speed_limit_factor=None,
        )


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(upper_parameters=np.zeros(3)), "upper_parameters"),
        (dict(upper_parameters=np.zeros(70)), "upper_parameters"),  # not positive definite
        (
            dict(upper_parameters=0.5 * adaptation.InertialRegressor(arms.make_control_plant("lbr4p")).parameters()),
            "upper_parameters",
        ),
        (
            dict(
                upper_parameters=2 * adaptation.InertialRegressor(arms.make_control_plant("lbr4p")).parameters(),
                lower_fraction=1.5,
            ),
            "lower_fraction",
        ),
        (dict(rotor_bounds=(0.1, 0.01)), "rotor_bounds"),
        (dict(rotor_bounds=(0.1, 1.0), initial_rotor_inertia=0.05), "rotor_bounds"),
        (dict(rotor_bounds=(0.01, 1.0), adapt_rotor_inertia=False), "rotor_bounds"),
        (dict(rotor_bounds=(0.01,)), "rotor_bounds"),
    ],
)
def test_bad_bounds_are_refused_with_their_name(change, match):
    with pytest.raises((ValueError, TypeError), match=rf"^{match}:"):
        InertialParameterAdaptiveController(arms.make_control_plant("lbr4p"), **{**GAINS, **change})


@pytest.mark.parametrize("model", ["lbr4p", ROOT_ARM3])
def test_the_upper_metric_gradient_step_is_gamma_times_the_inverse_log_det_metric_at_the_bound(model):
    """metric='upper': pi+ = pi - T gamma_b G_b^-1 (Y_b^T s), G_kl = tr(P_up^-1 V_k P_up^-1 V_l) written here from
    its definition; inside the bounds nothing is clipped."""
    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    prior = adaptation.InertialRegressor(plant).parameters()
    upper = 3.0 * prior
    controller = InertialParameterAdaptiveController(
        plant,
        **GAINS,
        rule="gradient",
        parameter_gain=0.01,
        upper_parameters=upper,
        lower_fraction=0.01,
        metric="upper",
    )
    q, v, q_d, v_d, a_d, _ = random_case(n, 7)
    _, pi_next, _, limited = one_update(controller, q, v, q_d, v_d, a_d)
    qdot_r, qddot_r = v_d - 2.0 * (q - q_d), a_d - 2.0 * (v - v_d)
    y = controller.regressor.regressor(q, v, qdot_r, qddot_r).T @ (v - qdot_r)
    units = [adaptation.pseudo_inertia(e) for e in np.eye(10)]
    expected = []
    for b, P_up in enumerate(adaptation.pseudo_inertias(upper)):
        inverse = np.linalg.inv(P_up)
        G = np.array([[np.trace(inverse @ Vk @ inverse @ Vl) for Vl in units] for Vk in units])
        expected.append(prior[10 * b : 10 * b + 10] - T * 0.01 * np.linalg.solve(G, y[10 * b : 10 * b + 10]))
    np.testing.assert_allclose(pi_next, np.concatenate(expected), rtol=1e-9, atol=1e-14)
    assert limited[0] == 0.0
    with pytest.raises(ValueError, match="^metric:"):
        InertialParameterAdaptiveController(plant, **GAINS, rule="natural", upper_parameters=upper, metric="upper")
    with pytest.raises(ValueError, match="^metric:"):
        InertialParameterAdaptiveController(plant, **GAINS, rule="gradient", metric="upper")
    with pytest.raises(ValueError, match="^metric:"):
        InertialParameterAdaptiveController(plant, **GAINS, rule="gradient", metric="fisher")


@pytest.mark.parametrize("rule", ["gradient", "natural"])
def test_rotor_bounds_per_joint_clip_each_joint_at_its_own_bounds(rule):
    """(low, high) one per joint: the joints whose bounds pin their estimate at a_hat[0] keep it exactly, the others
    move; a bound pair that excludes a joint's initial estimate is refused naming rotor_bounds."""
    a0 = np.full(7, 0.5)
    low, high = np.full(7, 0.01), np.full(7, 50.0)
    low[[1, 4]] = high[[1, 4]] = 0.5
    law = InertialParameterAdaptiveController(
        arms.make_control_plant("lbr4p"),
        **{**GAINS, "rule": rule},
        bodies=(),
        initial_rotor_inertia=a0,
        rotor_bounds=(low, high),
    )
    q = np.array([0.1, 0.5, -0.2, -1.2, 0.3, 0.4, 0.1])
    _, _, a_next, _ = one_update(law, q, np.full(7, 0.3), q + 0.2, np.zeros(7), np.full(7, 1.0))
    assert a_next[1] == a_next[4] == 0.5 and np.all(np.delete(a_next, [1, 4]) != 0.5)
    high[3] = 0.4
    with pytest.raises(
        ValueError,
        match=r"^rotor_bounds: expected \(low, high\) with 0 < low <= initial_rotor_inertia <= high on every joint",
    ):
        InertialParameterAdaptiveController(
            arms.make_control_plant("lbr4p"), **GAINS, bodies=(), initial_rotor_inertia=a0, rotor_bounds=(low, high)
        )
    with pytest.raises(ValueError, match=r"^rotor_bounds: expected \(low, high\)"):
        InertialParameterAdaptiveController(
            arms.make_control_plant("lbr4p"), **GAINS, bodies=(), initial_rotor_inertia=a0, rotor_bounds=(0.1, 1.0, 2.0)
        )
