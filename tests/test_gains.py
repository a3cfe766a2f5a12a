"""The gain rule of acpp_drake.analysis against its stated formulas, with the gravity error computed independently."""

from pathlib import Path

import numpy as np
import pytest

from acpp_drake import analysis, arms

ROOT = Path(__file__).resolve().parents[1]

QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])


def gravity(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def test_the_gravity_error_bound_is_reached_at_the_corner_of_the_model_error():
    """The bound is the error of the true plant with every mass x (1 + spread) and the heaviest payload on
    the joints where both errors have the same sign, and no corner exceeds it."""
    bound = analysis.gravity_error_bound(
        "lbr4p", QD, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05)
    )
    nominal = gravity(arms.make_control_plant("lbr4p"), QD)
    corners = []
    for scale in (0.8, 1.2):
        heavy = arms.make_control_plant("lbr4p", mass_scale=scale)  # g depends on masses and first moments only
        for mass in (0.0, 3.0):
            payload = (
                gravity(arms.make_true_plant("lbr4p", payload=arms.Payload(mass, (0, 0, 0.05))), QD) - nominal
                if mass
                else 0.0
            )
            corners.append(np.abs(gravity(heavy, QD) - nominal + payload))
    corners = np.array(corners)
    assert np.all(corners <= bound + 1e-9)
    np.testing.assert_allclose(corners.max(axis=0), bound, rtol=1e-9, atol=1e-9)
    assert bound.max() == pytest.approx(17.41, abs=0.01)  # joint 3: the dg_max the diagnosis found


@pytest.mark.parametrize("period", [0.001, 0.005, 0.05])
def test_kv_is_the_smaller_of_the_accuracy_and_the_sampling_bounds_and_kp_is_alpha_kv(period):
    """With one inertia bound for every joint the rule is the scalar rule: K_v = min(dg_max / (alpha x), margin H / T)."""
    dg_max = analysis.gravity_error_bound(
        "lbr4p", QD, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05)
    ).max()
    chosen = analysis.rule_gains(
        "lbr4p",
        QD,
        period,
        inertia_lower_bound=0.348,
        mass_spread=0.2,
        payload_mass=3.0,
        payload_center_of_mass=(0, 0, 0.05),
        accepted_error=0.05,
        alpha=1.5,
        margin=0.25,
    )
    expected_kv = min(dg_max / (1.5 * 0.05), 0.25 * 0.348 / period)
    np.testing.assert_allclose(chosen.kv, np.full(7, expected_kv), rtol=1e-12)
    np.testing.assert_allclose(chosen.kp, np.full(7, 1.5 * expected_kv), rtol=1e-12)
    assert set(chosen.reasons) == {"kp", "kv", "alpha", "adaptation_gain", "parameter_gain", "max_rate"}
    assert ("sampling bound" if expected_kv < dg_max / 0.075 else "accuracy bound") in chosen.reasons["kv"].split(",")[
        0
    ]


def test_a_loose_sampling_bound_gives_the_accuracy_bound_and_the_first_torque_is_reported():
    chosen = analysis.rule_gains(
        "lbr4p",
        QD,
        1e-5,
        inertia_lower_bound=0.348,
        mass_spread=0.2,
        payload_mass=3.0,
        payload_center_of_mass=(0, 0, 0.05),
        q0=Q0,
    )
    np.testing.assert_allclose(chosen.kv, np.full(7, 17.4113 / 0.075), rtol=1e-4)
    assert chosen.reasons["kv"].startswith("accuracy bound")
    assert "saturates at first" in chosen.reasons["kp"]
    assert chosen.as_dict()["kv"] == list(chosen.kv) and chosen.unmet == ()


def link_mass_matrix(model, q):
    plant = arms.make_control_plant(model)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context)


def test_the_inertia_bounds_are_the_links_diagonal_at_the_postures_plus_the_reflected_inertia():
    postures = analysis.task_postures(QD, Q0, count=5)
    np.testing.assert_allclose(postures[[0, -1]], [Q0, QD], atol=1e-15)
    diagonals = np.array([np.diag(link_mass_matrix("lbr4p", q)) for q in postures])
    reflected = arms.true_reflected_inertia("lbr4p")
    low, high = analysis.joint_inertia_bounds("lbr4p", postures, reflected_inertia_scale=(0.25, 4.0), mass_spread=0.2)
    np.testing.assert_allclose(low, 0.8 * diagonals.min(axis=0) + 0.25 * reflected, rtol=1e-12)
    np.testing.assert_allclose(high, 1.2 * diagonals.max(axis=0) + 4.0 * reflected, rtol=1e-12)
    _, loaded = analysis.joint_inertia_bounds(
        "lbr4p",
        postures,
        reflected_inertia_scale=(0.25, 4.0),
        mass_spread=0.2,
        payload_mass=2.0,
        payload_center_of_mass=(0, 0, 0.05),
    )
    truth = arms.make_true_plant("lbr4p", payload=arms.Payload(2.0, (0, 0, 0.05)), reflected_inertia_scale=0.0)
    context = truth.CreateDefaultContext()
    added = []
    for q in postures:
        truth.SetPositions(context, q)
        added.append(np.diag(truth.CalcMassMatrix(context)) - np.diag(link_mass_matrix("lbr4p", q)))
    np.testing.assert_allclose(loaded - high, np.max(added, axis=0), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("period", [0.005, 0.01])
def test_per_joint_gains_share_one_bandwidth_capped_by_sampling_and_the_coupled_arm(period):
    """K_v,j = lambda H_lo,j with lambda = min(margin / T, max_j dg_j / (alpha x H_lo,j)), then scaled so that the
    coupled arm's T lambda_max(K_v^1/2 H_lo(q)^-1 K_v^1/2) <= coupled_margin; K_p = alpha K_v; the static error
    dg_j / K_p,j of each joint is reported, and a joint above x is named in a warning."""
    options = dict(
        reflected_inertia_scale=(0.25, 4.0),
        mass_spread=0.2,
        payload_mass=3.0,
        payload_center_of_mass=(0, 0, 0.05),
        q0=Q0,
    )
    with pytest.warns(analysis.GainRuleWarning, match="lbr4p_joint_3"):
        chosen = analysis.rule_gains("lbr4p", QD, period, coupled_margin=0.3, **options)  # the LBR4+'s rho is 0.41
    postures = analysis.task_postures(QD, Q0)
    low, high = analysis.joint_inertia_bounds(
        "lbr4p",
        postures,
        reflected_inertia_scale=(0.25, 4.0),
        mass_spread=0.2,
        payload_mass=3.0,
        payload_center_of_mass=(0, 0, 0.05),
    )
    dg = analysis.gravity_error_bound(
        "lbr4p", QD, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05)
    )
    bandwidth = min(0.25 / period, (dg / (1.5 * 0.05 * low)).max())
    kv = bandwidth * low
    reflected = arms.true_reflected_inertia("lbr4p")
    rho = max(
        period
        * np.linalg.eigvalsh(
            np.diag(np.sqrt(kv))
            @ np.linalg.inv(0.8 * link_mass_matrix("lbr4p", q) + np.diag(0.25 * reflected))
            @ np.diag(np.sqrt(kv))
        )[-1]
        for q in postures
    )
    assert rho > 0.3  # the check bites at this margin
    np.testing.assert_allclose(chosen.kv, kv * 0.3 / rho, rtol=1e-9)
    np.testing.assert_allclose(chosen.kp, 1.5 * np.array(chosen.kv), rtol=1e-12)
    np.testing.assert_allclose(chosen.static_error, dg / np.array(chosen.kp), rtol=1e-12)
    assert chosen.coupled_ratio == pytest.approx(0.3) and chosen.time_constant == pytest.approx(
        max(1 / 1.5, (high / np.array(chosen.kv)).max())
    )
    assert set(chosen.unmet) == {chosen.joints[j] for j in np.flatnonzero(dg / np.array(chosen.kp) > 0.05 * (1 + 1e-9))}
    assert chosen.joints == tuple(f"lbr4p_joint_{i}" for i in range(1, 8))


def test_the_stability_check_lowers_gains_that_the_sampled_loop_cannot_take():
    """With the sampling margin at 1 (K_v T / H_lo = 1 on every joint) PD with C qdot + g on the lightest plant is
    stable at 3 T and unstable at 4 T (the velocity loop's limit K_v T / H = 2); the check at 4 T lowers the gains
    by 0.7 until the one-period map's spectral radius is below 1, the check at 3 T leaves them."""
    options = dict(reflected_inertia_scale=(0.25, 4.0), mass_spread=0.2, margin=1.0, coupled_margin=1.0, q0=Q0)
    unchecked = analysis.rule_gains("lbr4p", QD, 0.01, **options)
    assert analysis.rule_gains("lbr4p", QD, 0.01, check_stability=True, period_margin=3.0, **options).kv == unchecked.kv
    checked = analysis.rule_gains("lbr4p", QD, 0.01, check_stability=True, period_margin=4.0, **options)
    ratio = np.array(checked.kv) / np.array(unchecked.kv)
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
    assert ratio[0] < 1 and np.isclose(np.log(ratio[0]) / np.log(0.7), round(np.log(ratio[0]) / np.log(0.7)))
    assert "sampled loop stable at 4 T" in checked.reasons["kv"] and "x 0.7 (spectral radius" in checked.reasons["kv"]


def test_natural_body_gains_give_every_body_one_rate_at_its_prior():
    """gamma_b rho_b = rate, rho_b = max over postures and joints of Y_g,jb G(P_0,b)^-1 Y_g,jb^T / K_v,j, computed
    here from finite differences of Drake's gravity (the regressor's row times the body's parameters is its
    share of g) and the metric written from its definition tr(P^-1 V_k P^-1 V_l)."""
    from acpp_drake.adaptation.parameters import pseudo_inertias
    from acpp_drake.adaptation.regressor import InertialRegressor
    from acpp_drake.adaptation.update_rules import log_det_metrics

    kv = np.linspace(40.0, 10.0, 7)
    postures = analysis.task_postures(QD, Q0, count=3)
    gamma = np.array(analysis.natural_body_gains("lbr4p", kv, postures, 2.0))
    regressor = InertialRegressor(arms.make_control_plant("lbr4p"))
    prior = regressor.parameters().reshape(-1, 10)
    adapted = np.flatnonzero(prior[:, 0] > 0)
    rho = np.zeros(adapted.size)
    for q in postures:
        Y = regressor.regressor_at(np.concatenate([q, np.zeros(7)]), np.zeros(7), np.zeros(7)).reshape(7, -1, 10)
        for i, b in enumerate(adapted):
            metric = np.linalg.inv(log_det_metrics(pseudo_inertias(prior[b][None]))[0])
            rho[i] = max(rho[i], max(Y[j, b] @ metric @ Y[j, b] / kv[j] for j in range(7)))
    reached = rho > 0
    np.testing.assert_allclose(gamma[reached] * rho[reached], 2.0, rtol=1e-9)
    np.testing.assert_allclose(gamma[~reached], np.median(gamma[reached]), rtol=1e-12)
    assert gamma[-1] / gamma[2] > 50  # the light last link (0.11 kg) against a 2.3 kg one


@pytest.mark.parametrize("period", [0.001, 0.01, 0.05])
def test_the_rules_adaptation_gain_is_proportional_to_kv(period):
    """gamma = parameter_rate min_j K_v,j: the same rate of the linearised adaptation gamma |Y|^2 / K_v at every
    period; with parameter_rate None the given gamma passes through; the default rate is 0.35."""
    options = dict(inertia_lower_bound=0.348, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05))
    chosen = analysis.rule_gains("lbr4p", QD, period, parameter_rate=0.35, parameter_gain=10.0, **options)
    assert chosen.parameter_gain == pytest.approx(0.35 * min(chosen.kv), rel=1e-12)
    assert chosen.reasons["parameter_gain"].startswith(f"parameter_rate min_j K_v,j = 0.35 x {min(chosen.kv):.3g}")
    assert (
        analysis.rule_gains("lbr4p", QD, period, parameter_rate=None, parameter_gain=10.0, **options).parameter_gain
        == 10.0
    )
    assert analysis.rule_gains("lbr4p", QD, period, **options).parameter_gain == pytest.approx(
        0.35 * min(chosen.kv), rel=1e-12
    )
    with pytest.raises(ValueError, match="parameter_rate"):
        analysis.rule_gains("lbr4p", QD, period, parameter_rate=0.0, **options)


@pytest.mark.parametrize(
    "config",
    ["acpp_lbr4p", "stability_lbr4p", "robustness_lbr4p", "lcm_loop", "lcm_faults"],
)
def test_the_paper_gains_stay_available_and_are_the_reproductions_gains(config):
    """The ACPP paper's section 4 values (K_p 9, K_v 6, alpha 1.5, L 0.15; K_p = alpha K_v there, 9 = 1.5 x 6) are
    the gains each program on the paper's task ships and each committed run of it was made with (the YAML
    files read as text, not through the library), the config schema's defaults and the rule's default L."""
    import yaml

    from acpp_drake.config import AcppSetPointGains

    paper = {"kp": 9.0, "kv": 6.0, "alpha": 1.5, "adaptation_gain": 0.15}
    assert analysis.PAPER_GAINS == paper and paper["kp"] == paper["alpha"] * paper["kv"]
    for path in (ROOT / "experiments" / "configs" / f"{config}.yaml", ROOT / "docs" / config / "config.yaml"):
        given = yaml.safe_load(path.read_text())
        assert {key: given[key] for key in paper} == paper, path
    assert {key: getattr(AcppSetPointGains(), key) for key in paper} == paper
    chosen = analysis.rule_gains("lbr4p", QD, 1e-5, inertia_lower_bound=0.348)  # loose sampling bound: no warning
    assert chosen.adaptation_gain == paper["adaptation_gain"] and chosen.reasons["adaptation_gain"].startswith("0.15: ")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(period=0.0), "period"),
        (dict(inertia_lower_bound=-1.0), "inertia_lower_bound"),
        (dict(accepted_error=0.0), "accepted_error"),
        (dict(margin=1.5), "margin"),
        (dict(coupled_margin=0.0), "coupled_margin"),
        (dict(period_margin=0.5), "period_margin"),
        (dict(inertia_lower_bound=[0.3] * 6), "inertia_lower_bound"),
        (dict(reflected_inertia_scale=(2.0, 1.0)), "reflected_inertia_scale"),
        (dict(mass_spread=-0.1), "mass_spread"),
        (dict(payload_mass=500.0), "q_d: joint 3 \\(lbr4p_joint_3\\)"),  # the effort limits cannot hold the target
    ],
)
def test_bad_input_is_refused_naming_the_parameter(options, message):
    arguments = dict(period=0.005, inertia_lower_bound=0.348) | options
    with pytest.raises(ValueError, match=message):
        analysis.rule_gains("lbr4p", QD, arguments.pop("period"), **arguments)


def test_the_integral_settling_time_is_when_the_linearised_static_error_falls_below_the_tolerance():
    """Against the matrix exponential (SciPy) of theta' = -alpha Gamma Y_g^T K_p^-1 Y_g theta, Gamma = gain G(P_up)^-1
    block by block: the static error K_p^-1 Y_g theta(t) is above the tolerance just before the time and below
    it from then on."""
    from scipy.linalg import block_diag, expm

    from acpp_drake.adaptation.parameters import pseudo_inertias
    from acpp_drake.adaptation.regressor import InertialRegressor
    from acpp_drake.adaptation.update_rules import log_det_metrics

    upper = analysis.largest_plausible_parameters(
        "lbr4p", mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05), margin=4.0
    )
    regressor = InertialRegressor(arms.make_control_plant("lbr4p"))
    prior = regressor.parameters()
    initial = 0.2 * prior
    initial[-10:] += 3.0 * np.array([1.0, 0, 0, 0.05, 0, 0, 0, 0, 0, 0])  # 3 kg at (0, 0, 0.05): m, m c, and I_o below
    initial[-10:][4:] += 3.0 * np.array(
        [0.05**2, 0.05**2, 0.0, 0.0, 0.0, 0.0]
    )  # I_xx, I_yy of a point mass at z = 0.05
    kp = np.linspace(30.0, 10.0, 7)
    t = analysis.integral_settling_time("lbr4p", QD, kp, 1.5, upper, 0.05, initial, tolerance=1e-4)
    Y = regressor.regressor_at(np.concatenate([QD, np.zeros(7)]), np.zeros(7), np.zeros(7))
    Gamma = 0.05 * block_diag(*np.linalg.inv(log_det_metrics(pseudo_inertias(np.asarray(upper).reshape(-1, 10)))))
    A = 1.5 * Gamma @ Y.T @ np.diag(1 / kp) @ Y

    def error(time):
        return np.linalg.norm(np.diag(1 / kp) @ Y @ expm(-A * time) @ initial)

    assert 0 < t < 1e4 and error(0.99 * t) > 1e-4 > error(t) and error(3 * t) < 1e-4
    assert analysis.integral_settling_time("lbr4p", QD, kp, 1.5, upper, 0.05, initial, tolerance=10.0) == 0.0
