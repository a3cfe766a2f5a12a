"""The gain rule of acpp_drake.gains against its stated formulas, with the gravity error computed independently."""

import numpy as np
import pytest

from acpp_drake import gains, models

QD = np.array([0, np.pi / 2, -np.pi / 2, -5 * np.pi / 9, 0, 0, 0])
Q0 = np.array([0, np.pi / 6, 0, -5 * np.pi / 9, 0, 0, 0])


def gravity(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def test_the_gravity_error_bound_is_reached_at_the_corner_of_the_model_error():
    """The bound is the error of the true plant with every mass x (1 + spread) and the heaviest payload on
    the joints where both errors have the same sign, and no corner exceeds it."""
    bound = gains.gravity_error_bound("lbr4p", QD, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05))
    nominal = gravity(models.make_control_plant("lbr4p"), QD)
    corners = []
    for scale in (0.8, 1.2):
        heavy = models.make_control_plant("lbr4p", mass_scale=scale)  # g depends on masses and first moments only
        for mass in (0.0, 3.0):
            payload = gravity(models.make_true_plant("lbr4p", payload=models.Payload(mass, (0, 0, 0.05))), QD) - nominal if mass else 0.0
            corners.append(np.abs(gravity(heavy, QD) - nominal + payload))
    corners = np.array(corners)
    assert np.all(corners <= bound + 1e-9)
    np.testing.assert_allclose(corners.max(axis=0), bound, rtol=1e-9, atol=1e-9)
    assert bound.max() == pytest.approx(17.41, abs=0.01)  # joint 3: the dg_max the diagnosis found


@pytest.mark.parametrize("period", [0.001, 0.005, 0.05])
def test_kv_is_the_smaller_of_the_accuracy_and_the_sampling_bounds_and_kp_is_alpha_kv(period):
    dg_max = gains.gravity_error_bound("lbr4p", QD, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05)).max()
    chosen = gains.rule_gains("lbr4p", QD, period, inertia_lower_bound=0.348, mass_spread=0.2, payload_mass=3.0,
                              payload_center_of_mass=(0, 0, 0.05), accepted_error=0.05, alpha=1.5, margin=0.25)  # fmt: skip
    expected_kv = min(dg_max / (1.5 * 0.05), 0.25 * 0.348 / period)
    assert chosen.kv == pytest.approx(expected_kv, rel=1e-12)
    assert chosen.kp == pytest.approx(1.5 * expected_kv, rel=1e-12)
    assert set(chosen.reasons) == {"kp", "kv", "alpha", "adaptation_gain", "parameter_gain", "max_rate"}
    assert ("sampling bound" if expected_kv < dg_max / 0.075 else "accuracy bound") in chosen.reasons["kv"].split(",")[0]


def test_a_loose_sampling_bound_gives_the_accuracy_bound_and_the_first_torque_is_reported():
    chosen = gains.rule_gains("lbr4p", QD, 1e-5, inertia_lower_bound=0.348, mass_spread=0.2, payload_mass=3.0,
                              payload_center_of_mass=(0, 0, 0.05), q0=Q0)  # fmt: skip
    assert chosen.kv == pytest.approx(17.4113 / 0.075, rel=1e-4)
    assert chosen.reasons["kv"].startswith("accuracy bound")
    assert "saturates at first" in chosen.reasons["kp"]
    assert chosen.as_dict()["kv"] == chosen.kv


@pytest.mark.parametrize("period", [0.001, 0.01, 0.05])
def test_the_rules_adaptation_gain_is_proportional_to_kv(period):
    """gamma = parameter_rate K_v: the same rate of the linearised adaptation gamma |Y|^2 / K_v at every period;
    with parameter_rate None the given gamma passes through; the default rate is 0.35."""
    options = dict(inertia_lower_bound=0.348, mass_spread=0.2, payload_mass=3.0, payload_center_of_mass=(0, 0, 0.05))
    chosen = gains.rule_gains("lbr4p", QD, period, parameter_rate=0.35, parameter_gain=10.0, **options)
    assert chosen.parameter_gain == pytest.approx(0.35 * chosen.kv, rel=1e-12)
    assert chosen.reasons["parameter_gain"].startswith(f"parameter_rate K_v = 0.35 x {chosen.kv:.3g}")
    assert gains.rule_gains("lbr4p", QD, period, parameter_rate=None, parameter_gain=10.0, **options).parameter_gain == 10.0
    assert gains.rule_gains("lbr4p", QD, period, **options).parameter_gain == pytest.approx(0.35 * chosen.kv, rel=1e-12)
    with pytest.raises(ValueError, match="parameter_rate"):
        gains.rule_gains("lbr4p", QD, period, parameter_rate=0.0, **options)


def test_the_paper_gains_stay_available():
    assert gains.PAPER_GAINS == {"kp": 9.0, "kv": 6.0, "alpha": 1.5, "adaptation_gain": 0.15}


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(period=0.0), "period"),
        (dict(inertia_lower_bound=-1.0), "inertia_lower_bound"),
        (dict(accepted_error=0.0), "accepted_error"),
        (dict(margin=1.5), "margin"),
        (dict(mass_spread=-0.1), "mass_spread"),
        (dict(payload_mass=500.0), "q_d: joint"),  # the effort limits cannot hold the target
    ],
)
def test_bad_input_is_refused_naming_the_parameter(options, message):
    arguments = dict(period=0.005, inertia_lower_bound=0.348) | options
    with pytest.raises(ValueError, match=message):
        gains.rule_gains("lbr4p", QD, arguments.pop("period"), **arguments)
