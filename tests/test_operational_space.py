"""One update of each operational-space controller against numpy written from Tee & Yan's equations,
with the planar arm's kinematics and inertia written out by hand (ERRATA B7)."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from reference import christoffel_matrix

from acpp_drake import adaptation, arms
from acpp_drake.adaptation.operational_space import OperationalSpaceRegressors
from acpp_drake.controllers import AdaptiveOperationalSpaceController, OperationalSpaceController
from acpp_drake.diagrams import build_operational_space_loop, simulate
from acpp_drake.trajectories import CircleTaskTrajectory, SinusoidalTorque

T = 1e-3
PAPER = dict(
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
TASK = dict(frame="planar3_tip", task_rows=(0, 1))
ARM3_SPATIAL = Path(__file__).resolve().parent / "data" / "arm3_spatial.urdf"


def kinematics(q):
    s1, s12, s123 = np.sin(np.cumsum(q))
    c1, c12, c123 = np.cos(np.cumsum(q))
    x = np.array([c1 + c12 + c123, s1 + s12 + s123])
    J = np.array([[-s1 - s12 - s123, -s12 - s123, -s123], [c1 + c12 + c123, c12 + c123, c123]])
    return x, J


def jdot_v(q, v):
    w = np.cumsum(v)
    angles = np.cumsum(q)
    return np.array([-(np.cos(angles) * w**2).sum(), -(np.sin(angles) * w**2).sum()])


def basis(q):
    """M = sum_k pi_k M_k with pi = (I1, m2, I2, m3, I3): CoM at each proximal joint, lengths 1."""
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    J2 = np.array([[-s1, 0, 0], [c1, 0, 0]])
    J3 = np.array([[-s1 - s12, -s12, 0], [c1 + c12, c12, 0]])
    e = np.array
    return {
        "planar3_link_1.Izz": np.outer(e([1, 0, 0]), e([1, 0, 0])),
        "planar3_link_2.mass": J2.T @ J2,
        "planar3_link_2.Izz": np.outer(e([1, 1, 0]), e([1, 1, 0])),
        "planar3_link_3.mass": J3.T @ J3,
        "planar3_link_3.Izz": np.ones((3, 3)),
    }


def robust_regressor(nu, qdot, alphadot):
    """Eqs 29-30 with ERRATA B6, written out for m = 2, n = 3."""
    a = np.kron(nu, qdot)
    psi_A = np.block([[a, np.zeros(6)], [np.zeros(6), a]])
    quad = np.concatenate([qdot**2, [qdot[0] * qdot[1], qdot[0] * qdot[2], qdot[1] * qdot[2]]])
    psi_B = np.block([[quad, np.zeros(6)], [np.zeros(6), quad]])
    psi_C = np.array([[alphadot[0], alphadot[1], 0.0], [0.0, alphadot[0], alphadot[1]]])
    return np.hstack([psi_A, psi_B, psi_C])


def fix_inputs(controller, q, v, trajectory, tau_n):
    context = controller.CreateDefaultContext()
    controller.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, v]))
    controller.GetInputPort("desired_task_trajectory").FixValue(context, trajectory)
    controller.GetInputPort("nullspace_torque").FixValue(context, tau_n)
    return context


def random_case(seed):
    rng = np.random.default_rng(seed)
    q = np.array([0.6, 0.9, 0.7]) + rng.uniform(-0.3, 0.3, 3)
    v = rng.uniform(-0.5, 0.5, 3)
    trajectory = np.concatenate([[0.1, 2.0], rng.uniform(-0.1, 0.1, 4)])
    tau_n = rng.uniform(-0.1, 0.1, 3)
    return q, v, trajectory, tau_n


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_adaptive_update_is_equations_37_and_41_to_44(seed):
    controller = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER)
    names = controller.parameter_names
    assert sorted(names) == sorted(basis(np.zeros(3)))
    q, v, trajectory, tau_n = random_case(seed)
    context = fix_inputs(controller, q, v, trajectory, tau_n)
    rng = np.random.default_rng(10 + seed)
    l = len(names)
    beta, phi_d, phi_n = 0.3, rng.uniform(0.2, 2.0, l), rng.uniform(-0.5, 0.5, l)
    phi_d[0] = 0.0105  # next to the bound phi_d_min = 0.01
    context.get_mutable_discrete_state(2).SetFromVector(np.concatenate([[beta], phi_d, phi_n]))
    values = controller.EvalUniquePeriodicDiscreteUpdate(context)
    torque, task_error, estimates = (values.get_vector(i).CopyToVector() for i in range(3))

    x, J = kinematics(q)
    M_k = [basis(q)[name] for name in names]
    z = x - trajectory[:2]
    xdot = J @ v
    alpha = trajectory[2:4] - 2.0 * z  # (19)
    nu = xdot - alpha
    alphadot = trajectory[4:6] - 2.0 * (xdot - trajectory[2:4])
    nv = np.cross(J[0], J[1])  # J nv = 0, |nv|^2 = det(J J^T)
    JJt = J @ J.T
    adj = np.array([[JJt[1, 1], -JJt[0, 1]], [-JJt[1, 0], JJt[0, 0]]])
    psi_d = np.array([np.linalg.det(JJt) * nv @ Mk @ nv for Mk in M_k])  # (13), B2

    def jbar_n(phi):
        M = sum(p * Mk for p, Mk in zip(phi, M_k))
        return ((nv @ M @ nv) * np.eye(3) - np.outer(nv, nv) @ M) @ J.T @ adj  # B2

    psi_n = np.column_stack([jbar_n(e).T @ tau_n for e in np.eye(l)])  # (15)
    psi = robust_regressor(nu, v, alphadot)
    assert psi.shape == (2, 27)
    w = psi.T @ nu
    robust = psi @ psi.T @ nu * beta**2 / (np.linalg.norm(w) * beta + 1.6 * nu @ nu)
    d_hat = psi_d @ phi_d
    f_u = (-4.0 * nu - z - psi_n @ phi_n - robust) / d_hat  # (37), no gravity
    tau = J.T @ f_u + tau_n
    np.testing.assert_allclose(task_error, np.concatenate([z, nu]), atol=1e-12)
    np.testing.assert_allclose(torque, tau, rtol=1e-9, atol=1e-12)
    # ERRATA B4: eq (10) with f from (22) is the same torque; the estimated inverse cancels.
    jbar_hat = jbar_n(phi_n) / d_hat
    f = jbar_hat.T @ tau_n + f_u
    np.testing.assert_allclose(J.T @ f + (np.eye(3) - J.T @ jbar_hat.T) @ tau_n, tau, rtol=1e-9, atol=1e-12)
    beta_next = beta + T * 0.5 * np.linalg.norm(w)  # (41)
    phi_d_next = np.maximum(phi_d + T * 0.1 * psi_d * (nu @ f_u), 0.01)  # (42) with the B3 box
    phi_n_next = phi_n + T * 0.8 * psi_n.T @ nu  # (44)
    np.testing.assert_allclose(estimates, np.concatenate([[beta_next], phi_d_next, phi_n_next]), rtol=1e-9, atol=1e-14)
    slices = controller.estimate_slices
    assert estimates[slices["phi_d_hat"]].min() >= 0.01
    np.testing.assert_allclose(values.get_vector(3).CopyToVector(), [d_hat], rtol=1e-12)  # denominator_estimate


def test_phi_d_on_its_bound_stays_there_when_pushed_down():
    """With z = 0, tau_n = 0 and phi_n_hat = 0, nu^T f_u = -(K_nu |nu|^2 + nu^T robust) / d_hat < 0, so every
    phi_d rate points down (psi_d >= 0): entries on the bound stay exactly on it, the others step down."""
    controller = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER)
    q, v = np.array([0.7, 0.8, 0.6]), np.array([0.2, -0.1, 0.3])
    x, _J = kinematics(q)
    trajectory = np.concatenate([x, [0.0, 0.0, 0.0, 0.0]])
    context = fix_inputs(controller, q, v, trajectory, np.zeros(3))
    phi_d = np.array([0.01, 0.5, 0.01, 0.8, 0.3])
    context.get_mutable_discrete_state(2).SetFromVector(np.concatenate([[0.2], phi_d, np.zeros(5)]))
    estimates = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector(2).CopyToVector()
    next_phi_d = estimates[controller.estimate_slices["phi_d_hat"]]
    assert next_phi_d[0] == 0.01 and next_phi_d[2] == 0.01
    assert np.all(next_phi_d[[1, 3, 4]] < phi_d[[1, 3, 4]])


def test_frozen_adaptation_keeps_the_initial_estimates():
    controller = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), adapt=False, **TASK, **PAPER)
    q, v, trajectory, tau_n = random_case(3)
    context = fix_inputs(controller, q, v, trajectory, tau_n)
    initial = context.get_discrete_state(2).CopyToVector()
    estimates = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector(2).CopyToVector()
    np.testing.assert_array_equal(estimates, initial)
    np.testing.assert_array_equal(initial, np.concatenate([[0.01], np.full(5, 0.5), np.zeros(5)]))


@pytest.mark.parametrize("mass_scale, inertia_scale", [(1.0, 1.0), (1.5, 0.5)])
def test_classic_osc_update_is_khatibs_law(mass_scale, inertia_scale):
    model = arms.make_control_plant("planar3", mass_scale=mass_scale, inertia_scale=inertia_scale)
    controller = OperationalSpaceController(model, **TASK, kz=2.0, knu=4.0)
    q, v, trajectory, tau_n = random_case(4)
    context = fix_inputs(controller, q, v, trajectory, tau_n)
    torque = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    x, J = kinematics(q)
    pi = {
        "planar3_link_1.Izz": 1.5,
        "planar3_link_2.mass": 0.5,
        "planar3_link_2.Izz": 1.0,
        "planar3_link_3.mass": 0.5,
        "planar3_link_3.Izz": 0.5,
    }
    M = sum((mass_scale if "mass" in k else inertia_scale) * p * basis(q)[k] for k, p in pi.items())
    Lambda = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)  # (7)
    Jbar = np.linalg.inv(M) @ J.T @ Lambda  # (5)
    z = x - trajectory[:2]
    nu = J @ v - (trajectory[2:4] - 2 * z)
    alphadot = trajectory[4:6] - 2 * (J @ v - trajectory[2:4])
    f = Lambda @ (alphadot - 4 * nu - z - jdot_v(q, v)) + Jbar.T @ christoffel_matrix(model, q, v) @ v
    np.testing.assert_allclose(torque, J.T @ f + (np.eye(3) - J.T @ Jbar.T) @ tau_n, rtol=1e-6, atol=1e-9)


def test_near_singular_denominator_is_a_clear_error_not_a_huge_torque():
    """d vanishes like det(J J^T)^2: at det(J J^T) = 5e-4 the torque would reach 1e9 N m."""
    controller = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER)
    context = fix_inputs(
        controller, np.array([0.4, 5e-3, 5e-3]), np.zeros(3), np.array([0.0, 2.0, 0, 0, 0, 0]), np.zeros(3)
    )
    with pytest.raises(RuntimeError, match=r"d_hat = psi_d phi_d_hat = .* < denominator_tolerance at t = 0 s"):
        controller.EvalUniquePeriodicDiscreteUpdate(context)


def test_singular_jacobian_is_a_clear_error():
    for controller in (
        AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER),
        OperationalSpaceController(arms.make_control_plant("planar3"), **TASK, kz=2, knu=4),
    ):
        context = fix_inputs(controller, np.zeros(3), np.zeros(3), np.array([3.0, 0, 0, 0, 0, 0]), np.zeros(3))
        with pytest.raises(RuntimeError, match=r"kinematic singularity at t = 0 s"):
            controller.EvalUniquePeriodicDiscreteUpdate(context)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(epsilon=4.0), "epsilon"),
        (dict(knu=[[4.0, 0.0], [0.0, 1.0]]), "epsilon"),  # lambda_min(K_nu) = 1 < eps = 1.6
        (dict(gamma=-0.5), "gamma"),
        (dict(gamma_d=[0.1, 0.1]), "gamma_d"),
        (dict(initial_beta=0.0), "initial_beta"),
        (dict(initial_phi_d=0.001), "initial_phi_d"),
        (dict(phi_d_min=0.0), "phi_d_min"),
        (dict(kz=[[1.0, 2.0], [2.0, 1.0]]), "kz"),
        (dict(period=-1e-3), "period"),
        (dict(task_rows=(0, 1, 2)), "task_rows"),
        (dict(frame="no_such_frame"), "frame"),
    ],
)
def test_bad_adaptive_gains_are_rejected(change, match):
    arguments = {**TASK, **PAPER, **change}
    with pytest.raises((ValueError, TypeError), match=match):
        AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **arguments)


def test_short_closed_loops_stay_bounded_and_osc_tracks():
    torque = lambda: SinusoidalTorque([0.1, 0.1, 0.02], 1.0, [0.0, np.pi / 2, np.pi / 2])  # noqa: E731
    adaptive = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER)
    logs = simulate(
        build_operational_space_loop(adaptive, CircleTaskTrajectory(), torque(), log_period=0.01), [np.pi / 4] * 3, 3.0
    )
    z = np.linalg.norm(logs["task_error"][:, :2], axis=1)
    assert z[-1] < z[1] and np.abs(logs["torque"]).max() < 5.0
    assert logs["parameter_estimates"][:, 1:6].min() >= 0.01
    osc = OperationalSpaceController(arms.make_control_plant("planar3"), **TASK, kz=2, knu=4)
    logs = simulate(
        build_operational_space_loop(osc, CircleTaskTrajectory(), torque(), log_period=0.01), [np.pi / 4] * 3, 6.0
    )
    assert np.linalg.norm(logs["task_error"][-1, :2]) < 1e-4


# A 3-DoF spatial arm with gravity doing work, products of inertia, rotor inertia (the "known" parameter)
# and an actuator order that is not the joint order; matrix gains. Built from Drake's own M, J, Jdot v,
# C qdot, G and the library's explicit (separately tested) psi_n, psi_g and robust regressor matrices.
ARM3 = dict(frame="arm3_link_3", task_rows=(0, 2))
KZ, KNU = np.array([[2.0, 0.3], [0.3, 1.5]]), np.array([[4.0, 0.5], [0.5, 3.0]])


def arm3_case(seed):
    rng = np.random.default_rng(seed)
    q = np.array([0.3, 0.8, 0.6]) + rng.uniform(-0.3, 0.3, 3)
    return q, rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 6), rng.uniform(-0.3, 0.3, 3)


def arm3_drake_terms(plant, q, v):
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
    frame, world = plant.GetFrameByName(ARM3["frame"]), plant.world_frame()
    rows = list(ARM3["task_rows"])
    x = plant.CalcPointsPositions(context, frame, np.zeros(3), world)[rows, 0]
    J = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)[rows]
    Jdot_v = plant.CalcBiasTranslationalAcceleration(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)[
        rows, 0
    ]
    h = plant.CalcBiasTerm(context) - plant.CalcGravityGeneralizedForces(context)  # C qdot + G
    return x, J, Jdot_v, plant.CalcMassMatrix(context), h


@pytest.mark.parametrize("seed", [0, 1])
def test_adaptive_update_on_a_spatial_arm_with_gravity(seed):
    plant = arms.make_true_plant(ARM3_SPATIAL)
    controller = AdaptiveOperationalSpaceController(
        plant,
        **ARM3,
        kz=KZ,
        knu=KNU,
        gamma=0.5,
        gamma_d=0.15,
        gamma_n=0.8,
        gamma_g=0.3,
        epsilon=1.0,
        initial_beta=0.3,
        initial_phi_d=0.5,
        phi_d_min=0.01,
        period=1e-2,
        denominator_tolerance=1e-9,
    )
    names, slices = controller.parameter_names, controller.estimate_slices
    assert "known" in names and slices["phi_g_hat"].stop > slices["phi_g_hat"].start  # gravity does work
    reference = OperationalSpaceRegressors(arms.make_true_plant(ARM3_SPATIAL), ARM3["frame"], ARM3["task_rows"])
    q, v, trajectory, tau_n = arm3_case(seed)
    context = fix_inputs(controller, q, v, trajectory, tau_n)
    rng = np.random.default_rng(20 + seed)
    estimates = rng.uniform(0.05, 1.0, slices["phi_g_hat"].stop)
    adapted = np.array([name != "known" for name in names])
    for key in ("phi_d_hat", "phi_n_hat"):
        estimates[slices[key]][~adapted] = 1.0  # the known coefficient
    estimates[slices["phi_d_hat"].start] = 0.0100001  # next to the bound
    context.get_mutable_discrete_state(2).SetFromVector(estimates)
    values = controller.EvalUniquePeriodicDiscreteUpdate(context)
    torque, task_error, next_estimates, d_hat_out = (values.get_vector(i).CopyToVector() for i in range(4))

    x, J, _, _, _ = arm3_drake_terms(plant, q, v)
    beta, phi_d, phi_n, phi_g = (estimates[slices[key]] for key in ("beta_hat", "phi_d_hat", "phi_n_hat", "phi_g_hat"))
    beta = float(beta[0])
    z = x - trajectory[:2]
    nu = J @ v - (trajectory[2:4] - KZ @ z)  # (18)-(19)
    alphadot = trajectory[4:] - KZ @ (J @ v - trajectory[2:4])
    reference.set_state(q, v)
    nv = np.cross(J[0], J[1])
    psi_d = np.array([np.linalg.det(J @ J.T) * nv @ Mk @ nv for Mk in reference.M_k])  # (13), B2
    psi_n, psi_g = reference.psi_n(tau_n), -reference.psi_g()
    psi = adaptation.robust_regressor(nu, v, alphadot)
    w = psi.T @ nu
    d_hat = psi_d @ phi_d
    robust = psi @ w * beta**2 / (np.linalg.norm(w) * beta + 1.0 * nu @ nu)
    f_u = (-KNU @ nu - z - psi_n @ phi_n - psi_g @ phi_g - robust) / d_hat  # (37) with eq 25's gravity
    np.testing.assert_allclose(plant.MakeActuationMatrix() @ torque, J.T @ f_u + tau_n, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(task_error, np.concatenate([z, nu]), atol=1e-12)
    np.testing.assert_allclose(d_hat_out, [d_hat], rtol=1e-12)
    gamma_d, gamma_n = np.where(adapted, 0.15, 0.0), np.where(adapted, 0.8, 0.0)  # the known coefficient stays 1
    expected = np.concatenate(
        [
            [beta + 1e-2 * 0.5 * np.linalg.norm(w)],  # (41)
            np.maximum(phi_d + 1e-2 * gamma_d * psi_d * (nu @ f_u), np.where(adapted, 0.01, -np.inf)),  # (42), box
            phi_n + 1e-2 * gamma_n * (psi_n.T @ nu),  # (44)
            phi_g + 1e-2 * 0.3 * (psi_g.T @ nu),  # (43)
        ]
    )
    np.testing.assert_allclose(next_estimates - estimates, expected - estimates, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("seed", [0, 1])
def test_classic_osc_on_a_spatial_arm_with_gravity(seed):
    plant = arms.make_true_plant(ARM3_SPATIAL)
    controller = OperationalSpaceController(plant, **ARM3, kz=KZ, knu=KNU)
    q, v, trajectory, tau_n = arm3_case(seed)
    context = fix_inputs(controller, q, v, trajectory, tau_n)
    torque = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    x, J, Jdot_v, M, h = arm3_drake_terms(plant, q, v)
    Lambda = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)  # (7)
    Jbar = np.linalg.inv(M) @ J.T @ Lambda  # (5)
    z = x - trajectory[:2]
    nu = J @ v - (trajectory[2:4] - KZ @ z)
    alphadot = trajectory[4:] - KZ @ (J @ v - trajectory[2:4])
    f = Lambda @ (alphadot - KNU @ nu - z - Jdot_v) + Jbar.T @ h
    expected = J.T @ f + (np.eye(3) - J.T @ Jbar.T) @ tau_n  # (4)
    np.testing.assert_allclose(plant.MakeActuationMatrix() @ torque, expected, rtol=1e-9, atol=1e-12)


def test_logs_read_the_initial_state_at_sample_0():
    """An initialization event stores the reported outputs at t = 0: the first logged d_hat is the one
    the first torque divides by, the first task error that of q0 (no placeholder zeros); the torque held
    before t_0 is zero, as with Drake's ZeroOrderHold, and the estimates are the initial ones."""
    q0 = np.array([np.pi / 4] * 3)
    controller = AdaptiveOperationalSpaceController(arms.make_control_plant("planar3"), **TASK, **PAPER)
    loop = build_operational_space_loop(controller, CircleTaskTrajectory(center=(0.0, 2.0), radius=0.1), log_period=T)
    logs = simulate(loop, q0, 5 * T)
    x, J = kinematics(q0)
    names = controller.parameter_names
    nv = np.cross(J[0], J[1])
    JJt = J @ J.T
    d0 = sum(0.5 * np.linalg.det(JJt) * nv @ basis(q0)[name] @ nv for name in names)  # phi_d_hat(0) = 0.5
    z0 = x - np.array([0.1, 2.0])  # the circle starts at centre + (radius, 0)
    nu0 = J @ np.zeros(3) - (np.array([0.0, 0.1 * 0.25]) - 2.0 * z0)  # xdot_d(0) = radius * omega along y
    assert logs["denominator_estimate"][0] == pytest.approx(d0, rel=1e-12)
    assert logs["denominator_estimate"].min() > 0.5 * d0
    np.testing.assert_allclose(logs["task_error"][0], np.concatenate([z0, nu0]), atol=1e-12)
    np.testing.assert_array_equal(logs["task_error"][1], logs["task_error"][0])  # the update at t_0
    np.testing.assert_array_equal(logs["torque"][0], np.zeros(3))
    np.testing.assert_array_equal(
        logs["parameter_estimates"][0],
        controller.GetOutputPort("parameter_estimates").Eval(controller.CreateDefaultContext()),
    )


def test_a_nullspace_source_with_a_state_input_is_fed_the_measured_state():
    from pydrake.systems.framework import LeafSystem

    class JointDamping(LeafSystem):  # tau_n = -D qdot, a feedback on the measured state
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("estimated_state", 6)
            self.DeclareVectorOutputPort(
                "nullspace_torque",
                3,
                lambda context, out: out.SetFromVector(-2.0 * self.get_input_port().Eval(context)[3:]),
            )

    controller = OperationalSpaceController(
        arms.make_control_plant("planar3"), frame="planar3_tip", task_rows=(0, 1), kz=2.0, knu=4.0
    )
    loop = build_operational_space_loop(controller, CircleTaskTrajectory(), JointDamping(), model="planar3")
    logs = simulate(loop, np.full(3, np.pi / 4), 0.05)
    np.testing.assert_allclose(logs["nullspace_torque"], -2.0 * logs["v"], atol=1e-15)
    assert np.abs(logs["v"]).max() > 1e-3
