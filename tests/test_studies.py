"""acpp_drake.studies against independent math: the Wilson interval and the paired t interval written out, the
draws' ranges and seeds, the records' summaries on hand-made records, the estimate's definiteness against Drake."""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import SpatialInertia, UnitInertia

from acpp_drake import adaptation, arms, studies


def test_the_success_interval_is_wilsons_score_interval():
    z = 1.959963984540054
    for successes, total in [(0, 10), (3, 10), (19, 19), (53, 54), (1, 1)]:
        p = successes / total
        center = (p + z**2 / (2 * total)) / (1 + z**2 / total)
        half = z / (1 + z**2 / total) * math.sqrt(p * (1 - p) / total + z**2 / (4 * total**2))
        np.testing.assert_allclose(
            studies.success_interval(successes, total), [center - half, center + half], rtol=1e-9, atol=1e-12
        )
    assert studies.success_interval(0, 0) == [0.0, 1.0]


def test_the_paired_difference_is_the_t_interval_of_the_mean_over_draws_where_both_settle():
    first = [1.0, 2.0, None, 4.0, 3.5, None]
    second = [2.0, 2.5, 3.0, None, 5.0, None]
    entry = studies.paired_difference(first, second)
    d = np.array([1.0 - 2.0, 2.0 - 2.5, 3.5 - 5.0])
    half = 4.302652729911275 * d.std(ddof=1) / math.sqrt(3)  # t_0.975 with 2 degrees of freedom
    assert (entry["draws_both_settle"], entry["only_first_settles"], entry["only_second_settles"]) == (3, 1, 1)
    assert entry["mean"] == pytest.approx(d.mean()) and entry["median"] == pytest.approx(np.median(d))
    np.testing.assert_allclose(entry["ci95"], [d.mean() - half, d.mean() + half], rtol=1e-9)
    assert studies.paired_difference([1.0], [2.0])["ci95"] is None  # one pair: no interval


def test_paired_answer_reads_the_interval():
    faster = {
        "mean": -1.5,
        "ci95": [-2.0, -1.0],
        "draws_both_settle": 9,
        "only_first_settles": 2,
        "only_second_settles": 0,
    }
    unresolved = dict(faster, mean=0.1, ci95=[-0.5, 0.7])
    none = dict(faster, mean=None, ci95=None, draws_both_settle=1)
    text = studies.paired_answer({"0.001": faster, "0.01": unresolved, "0.05": none}, "ACPP", "PD")
    assert "T = 0.001 s: ACPP settles faster, by 1.5 s" in text and "[1, 2] s" in text
    assert "T = 0.01 s: no difference resolved" in text and "T = 0.05 s: not measurable (1 draw(s)" in text
    assert "only ACPP settles in 2, only PD in 0" in text


def test_draws_are_seeded_in_range_and_exact_links_keep_the_inertia_scales():
    options = dict(inertia_scale_range=[0.25, 4.0], link_scale_spread=0.2, payload_mass_range=[0.0, 3.0])
    draws = studies.draw_true_plants(3, 200, 7, [0.001, 0.01], **options)
    assert draws == studies.draw_true_plants(3, 200, 7, [0.001, 0.01], **options)
    scales = np.array([d["reflected_inertia_scale"] for d in draws])
    assert scales.min() >= 0.25 and scales.max() <= 4.0 and abs(np.log(scales).mean()) < 0.1  # log-uniform about 1
    assert all(
        0.8 <= d["mass_scale"] <= 1.2 and 0 <= d["payload_mass"] <= 3 and d["period"] in (0.001, 0.01) for d in draws
    )
    exact = studies.draw_true_plants(3, 200, 7, [0.001, 0.01], exact_links=True, **options)
    assert [d["reflected_inertia_scale"] for d in exact] == scales.tolist() and [d["period"] for d in exact] == [
        d["period"] for d in draws
    ]
    assert all(d["mass_scale"] == 1.0 and d["payload_mass"] == 0.0 and d["noise_level"] == 0.0 for d in exact)


def record(settling=None, failed=None, eig=None, saturated=0):
    return {
        "success": settling is not None,
        "failed": failed,
        "settling_time": settling,
        "final_error": 0.5 if settling is None else 1e-4,
        "saturated_samples": saturated,
        "min_estimate": None,
        "min_eig_M_plus_estimate": eig,
        "min_pseudo_inertia_eig": None,
    }


def test_summaries_count_hand_made_records():
    draws = [{"draw": i, "period": T} for i, T in enumerate([0.001, 0.001, 0.01, 0.01, 0.01])]
    design = studies.DesignOutcomes(
        "d",
        draws,
        {
            "acpp": [
                record(2.0, eig=0.5),
                record(4.0, eig=-0.1),
                record(None, eig=0.2),
                record(6.0, eig=0.3, saturated=4),
                record(None, failed="diverged"),
            ],
            "pd": [record(3.0), record(None), record(8.0), record(7.0), record(None)],
        },
    )
    summary = studies.summarize_laws(design, [0.001, 0.005, 0.01])
    acpp = summary["per_controller"]["acpp"]
    assert acpp["success_rate"] == 0.6 and acpp["settling_time_median"] == 4.0 and acpp["failed_runs"] == 1
    assert (
        acpp["runs_saturated"] == 1
        and acpp["min_eig_estimate_min"] == -0.1
        and acpp["runs_with_indefinite_estimate"] == 1
    )
    assert summary["per_period"]["acpp"] == [1.0, None, pytest.approx(1 / 3)] and summary["per_period"]["draws"] == [
        2,
        0,
        3,
    ]
    assert summary["per_controller"]["pd"]["min_eig_estimate_min"] is None
    paired = studies.paired_settling_differences(design, [0.001, 0.01], "acpp", ("pd", "idfl"))
    assert list(paired) == ["acpp_minus_pd"] and paired["acpp_minus_pd"]["0.001"]["mean"] == -1.0
    assert (
        paired["acpp_minus_pd"]["0.01"]["draws_both_settle"] == 1
        and paired["acpp_minus_pd"]["0.01"]["only_second_settles"] == 1
    )


@pytest.mark.parametrize(
    ("count", "periods"), [(8, [0.005, 0.01]), (7, [0.001, 0.005, 0.01]), (3, [0.001, 0.005, 0.01, 0.025, 0.05])]
)
def test_draws_take_every_period_equally_often(count, periods):
    draws = studies.draw_true_plants(
        11, count, 6, periods, inertia_scale_range=[0.25, 4.0], link_scale_spread=0.2, payload_mass_range=[0, 1]
    )
    counts = [sum(d["period"] == T for d in draws) for T in periods]
    assert sum(counts) == count and max(counts) - min(counts) <= 1
    assert [d["period"] for d in draws] != sorted(d["period"] for d in draws) or count < 3  # shuffled, not in blocks


def design_of(records_by_law, periods):
    draws = [{"draw": i, "period": T} for i, T in enumerate(periods)]
    return studies.DesignOutcomes("d", draws, records_by_law)


def test_the_recommendation_is_computed_from_the_results():
    """Ranked by the lower end of the Wilson interval, then the median settling time; a law with a failed run or
    below the threshold is not recommended; per period the same over that period's draws."""
    periods = [0.005, 0.005, 0.005, 0.005, 0.01, 0.01, 0.01, 0.01]
    design = design_of(
        {
            "natural": [record(10.0)] * 4 + [record(20.0)] * 3 + [record()],  # 7/8
            "gradient": [record(30.0)] * 4 + [record(25.0)] * 4,  # 8/8, slower
            "fast_but_failed": [record(1.0)] * 7 + [record(failed="diverged")],  # 7/8 with a failed run
            "pd": [record()] * 8,
        },
        periods,
    )
    summary = studies.summarize_laws(design, [0.005, 0.01])
    choice = studies.recommend(summary, design=design)
    assert choice["recommended"] == "gradient" and choice["runner_up"] == "natural"
    assert choice["recommended_ci95"] == studies.success_interval(8, 8)
    assert (
        "gradient: success 1.00" in choice["recommended_reason"] and "runner-up natural" in choice["recommended_reason"]
    )
    # at 5 ms three laws settle 4/4 with no failed run there: the fastest; at 10 ms only gradient settles 4/4
    assert choice["per_period_recommended"] == ["fast_but_failed", "gradient"]
    assert studies.recommend(summary, threshold=1.0, design=design)["runner_up"] is None


def test_no_law_is_recommended_below_the_threshold_and_the_reason_says_why():
    design = design_of(
        {
            "natural": [record(5.0)] * 5 + [record()] * 3,
            "gradient": [record(4.0)] * 7 + [record(failed="torque ran away")],
        },
        [0.005] * 8,
    )
    choice = studies.recommend(studies.summarize_laws(design, [0.005]), design=design)
    assert (
        choice["recommended"] is None
        and choice["recommended_ci95"] is None
        and choice["per_period_recommended"] == [None]
    )
    assert choice["recommended_reason"].startswith("no law qualifies on this arm at these periods")
    assert (
        "natural: success 0.62" in choice["recommended_reason"]
        and "gradient: 1 failed run(s)" in choice["recommended_reason"]
    )
    with pytest.raises(ValueError, match="threshold"):
        studies.recommend(studies.summarize_laws(design, [0.005]), threshold=1.5)


def test_a_failed_run_is_a_record_without_values():
    entry = studies.run_outcome(studies.RunFailure("x", "ValueError: diverged"))
    assert entry["success"] is False and entry["failed"] == "ValueError: diverged" and entry["settling_time"] is None


def test_the_full_estimate_definiteness_counts_the_link_estimates():
    """outcome_arrays' smallest eigenvalue of M(pi_hat) + diag(a_hat), against Drake's mass matrix of a context
    whose bodies carry the estimated parameters (the nominal M + diag(a_hat) would miss a bad link estimate)."""
    plant = arms.make_control_plant("lbr4p")
    pi = adaptation.InertialRegressor(plant).parameters()
    bad = pi.copy()
    bad[50] = bad[60] = -5.0  # links 6 and 7 with negative masses (the gradient law at 50 ms made link 7 -0.32 kg)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, (3, 7))
    rotors = np.full((3, 7), 0.02)
    logs = {
        "t": np.arange(3) * 0.01,
        "q": q,
        "v": np.zeros((3, 7)),
        "desired_state": np.zeros((3, 14)),
        "torque": np.zeros((3, 7)),
        "inertial_parameter_estimate": np.array([pi, bad, pi]),
        "estimate": rotors,
    }
    kept = studies.outcome_arrays(tuple(np.zeros(7)), "lbr4p", logs)
    expected = []
    for k, parameters in enumerate(logs["inertial_parameter_estimate"]):
        context = plant.CreateDefaultContext()
        for name, pi_i in zip(adaptation.InertialRegressor(plant).body_names(), parameters.reshape(-1, 10)):
            G = adaptation.rotational_inertia_matrix(pi_i) / pi_i[0]
            unit = UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2])
            plant.GetBodyByName(name).SetSpatialInertiaInBodyFrame(
                context, SpatialInertia(pi_i[0], pi_i[1:4] / pi_i[0], unit, True)
            )
        plant.SetPositions(context, q[k])
        expected.append(np.linalg.eigvalsh(plant.CalcMassMatrix(context) + np.diag(rotors[k]))[0])
    assert float(kept["min_eig_M_plus_estimate"]) == pytest.approx(min(expected), rel=1e-9)
    assert min(expected) < 0  # the nominal M + diag(a_hat) is positive definite at every sample
    assert float(kept["min_pseudo_inertia_eig"]) < 0


@pytest.mark.parametrize("model", ["lbr4p", "planar3"])
def test_the_actuator_inertia_laws_definiteness_is_drakes_mass_matrix_plus_the_estimate(model):
    """outcome_arrays' smallest eigenvalue of M(q_k) + diag(a_hat_k) for an ACPP law (compiled where numba is
    installed): Drake's CalcMassMatrix per sample, to round-off."""
    plant = arms.make_control_plant(model)
    n = plant.num_velocities()
    rng = np.random.default_rng(3)
    q, rotors = rng.uniform(-2, 2, (40, n)), rng.uniform(-0.5, 0.5, (40, n))  # some estimates below zero
    logs = {
        "t": np.arange(40) * 0.01,
        "q": q,
        "v": np.zeros((40, n)),
        "desired_state": np.zeros((40, 2 * n)),
        "torque": np.zeros((40, n)),
        "estimate": rotors,
    }
    kept = studies.outcome_arrays(tuple(np.zeros(n)), model, logs)
    context = plant.CreateDefaultContext()
    expected = []
    for row, a_hat in zip(q, rotors):
        plant.SetPositions(context, row)
        expected.append(np.linalg.eigvalsh(plant.CalcMassMatrix(context) + np.diag(a_hat))[0])
    assert float(kept["min_eig_M_plus_estimate"]) == pytest.approx(min(expected), rel=1e-12, abs=1e-14)
    assert float(kept["min_estimate"]) == rotors.min() and np.isnan(kept["min_pseudo_inertia_eig"])
