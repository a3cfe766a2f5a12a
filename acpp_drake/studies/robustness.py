"""Monte Carlo studies of the joint-space laws over drawn true plants: the draws, what a study keeps of a run,
the summaries (success rates with Wilson intervals, settling times, paired differences), the per-run CSV and
the figures. ``experiments/robustness_lbr4p.py`` is one such study; the functions take any arm.

A study is a set of *designs* (questions), each a list of draws (true plants) crossed with a list of laws.
Each run is reduced where it ran by :func:`outcome_arrays` (the arrays travel back from a worker process or
a Dask worker), then turned into a record by :func:`run_outcome`; a design's records, one per draw and law,
form a :class:`DesignOutcomes`, from which :func:`summarize_laws`, :func:`paired_settling_differences`,
:func:`write_runs_csv` and the ``plot_*`` functions work.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from acpp_drake import arms
from acpp_drake.adaptation.backends import BackendNotice
from acpp_drake.adaptation.parameters import pseudo_inertias
from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.analysis.monitors import estimated_min_eigenvalues
from acpp_drake.studies.executor import RunFailure

__all__ = [
    "MIN_SUCCESS_RATE",
    "RECORD_KEYS",
    "DesignOutcomes",
    "draw_true_plants",
    "outcome_arrays",
    "paired_answer",
    "paired_difference",
    "paired_settling_differences",
    "recommend",
    "run_outcome",
    "success_interval",
    "summarize_laws",
]

RECORD_KEYS = (
    "settling_time",
    "final_error",
    "saturated_samples",
    "min_estimate",
    "min_eig_M_plus_estimate",
    "min_pseudo_inertia_eig",
)
"""What a record keeps of a run besides ``success`` and ``failed`` (:func:`run_outcome`)."""


def draw_true_plants(
    seed: int,
    count: int,
    joints: int,
    periods: Sequence[float],
    *,
    inertia_scale_range: Sequence[float],
    link_scale_spread: float,
    payload_mass_range: Sequence[float],
    exact_links: bool = False,
) -> list[dict]:
    """Seeded draws of true plants, each at one sampling period.

    Per draw, in this order from ``numpy.random.default_rng(seed)``: a reflected-inertia scale per joint
    (log-uniform in ``inertia_scale_range``), a link-mass factor and a link-inertia factor (uniform in ``1 +-
    link_scale_spread``), a payload mass (uniform in ``payload_mass_range``), a noise level (uniform in [0, 1],
    a fraction of the study's largest noise); then the periods: ``count`` entries that take every period
    equally often (counts equal within one; the first ``count mod len(periods)`` periods once more), in an
    order drawn by a permutation from the same generator. The same seed gives the same inertia scales and
    periods with or without ``exact_links``.

    Args:
        seed: the generator's seed.
        count: the number of draws.
        joints: the number of joints (one reflected-inertia scale each).
        periods: the sampling periods [s] a draw picks from.
        inertia_scale_range: ``[low, high]`` of the reflected-inertia scale, ``0 < low <= high``.
        link_scale_spread: the link factors' spread, in [0, 1).
        payload_mass_range: ``[low, high]`` of the payload mass [kg].
        exact_links: keep the links exact (factors 1, no payload, no noise) after drawing them.

    Returns:
        One dict per draw: ``draw`` (its index), ``reflected_inertia_scale`` (a list), ``mass_scale``,
        ``inertia_scale``, ``payload_mass``, ``noise_level``, ``period``.
    """
    rng = np.random.default_rng(seed)
    low, high = np.log(inertia_scale_range)
    spread = link_scale_spread
    draws = []
    for index in range(count):
        draw = {
            "draw": index,
            "reflected_inertia_scale": [float(x) for x in np.exp(rng.uniform(low, high, joints))],
            "mass_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "inertia_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "payload_mass": float(rng.uniform(*payload_mass_range)),
            "noise_level": float(rng.uniform(0.0, 1.0)),
        }
        if exact_links:
            draw.update(mass_scale=1.0, inertia_scale=1.0, payload_mass=0.0, noise_level=0.0)
        draws.append(draw)
    for draw, index in zip(draws, rng.permutation(np.arange(count) % len(periods))):
        draw["period"] = float(periods[index])
    return draws


def outcome_arrays(q_d, model, logs) -> dict[str, np.ndarray]:
    """What a study keeps of one run, computed where the run ran (``execute_all``'s ``reduce``).

    NaN stands for "none" (no settling, no estimate). ``min_eig_M_plus_estimate`` is the smallest eigenvalue
    over every sample of the law's whole estimated inertia: ``M(pi_hat) + diag(a_hat)`` for a full-parameter
    law (its link estimates included), ``M + diag(a_hat)`` with the link-only model of ``model`` for the
    ACPP laws; ``min_pseudo_inertia_eig`` the smallest eigenvalue of any adapted pseudo-inertia over every
    sample.

    Args:
        q_d: the set-point (``n``,) [rad].
        model: the control model (a shipped name or a file), the one the laws use.
        logs: the run's logs (:func:`acpp_drake.diagrams.simulate`).

    Returns:
        0-d arrays by name: ``settling_time`` [s] (to 1e-3 rad), ``final_error`` [rad], ``saturated_samples``,
        ``min_estimate`` [kg m^2], ``min_eig_M_plus_estimate`` [kg m^2], ``min_pseudo_inertia_eig``.

    Raises:
        ValueError: a full-parameter law that does not adapt every body.
    """
    plant = arms.make_control_plant(model)
    eig, pseudo = np.nan, np.nan
    with warnings.catch_warnings():  # the reducer's own backend: compiled where it applies, silently
        warnings.simplefilter("ignore", BackendNotice)
        regressor = InertialRegressor(plant)
    if "inertial_parameter_estimate" in logs:
        model_parameters = regressor.parameters().reshape(-1, 10)
        adapted = np.flatnonzero(model_parameters[:, 0] > 0)  # bodies="all": every body with a mass
        if logs["inertial_parameter_estimate"].shape[1] != 10 * adapted.size:
            raise ValueError("outcome_arrays: the full estimate needs every body adapted (bodies='all')")
        parameters = np.tile(model_parameters, (len(logs["q"]), 1, 1))
        parameters[:, adapted] = logs["inertial_parameter_estimate"].reshape(len(logs["q"]), -1, 10)
        pseudo = float(np.linalg.eigvalsh(pseudo_inertias(parameters[:, adapted].reshape(-1, 10)))[:, 0].min())
        parameters = parameters.reshape(len(logs["q"]), -1)
        eig = _smallest_eigenvalue(regressor, logs["q"], parameters, logs["estimate"])
    elif "estimate" in logs and regressor.backend == "numba":  # batched and compiled: ~2x the loop below
        eig = _smallest_eigenvalue(
            regressor, logs["q"], np.tile(regressor.parameters(), (len(logs["q"]), 1)), logs["estimate"]
        )
    elif "estimate" in logs:
        eig = estimated_min_eigenvalues(plant, logs["q"], logs["estimate"]).min()
    summary = joint_space_summary(logs, np.asarray(q_d))
    settling = summary["settling_time_1e-3"]
    return {
        "settling_time": np.array(np.nan if settling is None else settling),
        "final_error": np.array(summary["final_error_norm"]),
        "saturated_samples": np.array(int(logs["saturated_samples"].sum()) if "saturated_samples" in logs else 0),
        "min_estimate": np.array(float(logs["estimate"].min()) if "estimate" in logs else np.nan),
        "min_eig_M_plus_estimate": np.array(float(eig)),
        "min_pseudo_inertia_eig": np.array(pseudo),
    }


def _smallest_eigenvalue(regressor: InertialRegressor, q, parameters, rotors) -> float:
    """The smallest eigenvalue of ``M(q_k, pi_k) + diag(a_hat_k)`` over every sample ``k`` (rows)."""
    estimated = regressor.mass_matrices(q, parameters)
    diagonal = np.arange(estimated.shape[1])
    estimated[:, diagonal, diagonal] += np.asarray(rotors, dtype=float)
    return float(np.linalg.eigvalsh(estimated)[:, 0].min())


def run_outcome(kept) -> dict:
    """The record of one run.

    Args:
        kept: what :func:`outcome_arrays` returned for the run, or its :class:`~acpp_drake.studies.executor.RunFailure`.

    Returns:
        ``success`` (settled), ``failed`` (the failure's message, or None) and :data:`RECORD_KEYS` (None for
        "none").
    """
    if isinstance(kept, RunFailure):
        return {"success": False, "failed": kept.message, **{key: None for key in RECORD_KEYS}}

    def number(key):
        value = float(kept[key])
        return None if np.isnan(value) else value

    record = {
        "success": number("settling_time") is not None,
        "failed": None,
        **{key: number(key) for key in RECORD_KEYS},
    }
    record["saturated_samples"] = int(kept["saturated_samples"])
    return record


@dataclass
class DesignOutcomes:
    """The records of one design of a study.

    Args:
        name: the design's name.
        draws: its draws (:func:`draw_true_plants`).
        records: per law (in the study's order), one record (:func:`run_outcome`) per draw, in draw order.
    """

    name: str
    draws: list[dict]
    records: dict[str, list[dict]]

    @property
    def laws(self) -> list[str]:
        """The design's laws, in the study's order."""
        return list(self.records)


def success_interval(successes: int, total: int) -> list[float]:
    """The 95 % Wilson score interval of a success rate (SciPy's ``binomtest``).

    Args:
        successes: the number of successes.
        total: the number of trials (0 gives ``[0, 1]``).

    Returns:
        ``[low, high]``.
    """
    if total == 0:
        return [0.0, 1.0]
    interval = stats.binomtest(successes, total).proportion_ci(confidence_level=0.95, method="wilson")
    return [float(interval.low), float(interval.high)]


def paired_difference(first: Sequence, second: Sequence) -> dict:
    """The paired difference ``first - second`` over the pairs where both are given (settling times of two laws
    on the same draws).

    Args:
        first: the first law's value per draw (e.g. its settling time [s]), None where the law did not settle.
        second: the second law's value per draw on the same draws, alike.

    Returns:
        ``draws_both_settle``, ``only_first_settles``, ``only_second_settles``, and over the pairs ``mean``,
        ``median`` and ``ci95`` (the 95 % t interval of the mean, SciPy's ``ttest_rel``; None with fewer than two
        pairs or no spread).
    """
    both = [(a, b) for a, b in zip(first, second) if a is not None and b is not None]
    entry = {
        "draws_both_settle": len(both),
        "only_first_settles": sum(a is not None and b is None for a, b in zip(first, second)),
        "only_second_settles": sum(a is None and b is not None for a, b in zip(first, second)),
        "mean": None,
        "median": None,
        "ci95": None,
    }
    if both:
        differences = np.array([a - b for a, b in both])
        entry.update(mean=float(differences.mean()), median=float(np.median(differences)))
        if len(both) > 1 and np.ptp(differences) > 0:
            interval = stats.ttest_rel([a for a, _ in both], [b for _, b in both]).confidence_interval(0.95)
            entry["ci95"] = [float(interval.low), float(interval.high)]
    return entry


def summarize_laws(design: DesignOutcomes, periods: Sequence[float]) -> dict:
    """Each law's summary over a design's draws, overall and per period.

    Args:
        design: the design's records.
        periods: the study's periods [s], in the order of ``per_period``.

    Returns:
        ``draws`` (the count), ``per_controller.<law>`` (``success_rate``, ``success_rate_ci95``,
        ``settling_time_median``, ``settling_time_p90``, ``final_error_median``, ``failed_runs``,
        ``runs_saturated``, ``min_eig_estimate_min``, ``runs_with_indefinite_estimate``,
        ``min_pseudo_inertia_eig_min``, ``success_rate_per_period_ci95``) and ``per_period`` (``T``, the
        success rate per period of each law, None where no draw has that period, and ``draws`` per period).
    """
    per_controller, per_period = {}, {"T": [float(T) for T in periods]}
    for law, entries in design.records.items():
        successes = sum(e["success"] for e in entries)
        times = [e["settling_time"] for e in entries if e["success"]]
        eigs = [e["min_eig_M_plus_estimate"] for e in entries if e["min_eig_M_plus_estimate"] is not None]
        pseudo = [e["min_pseudo_inertia_eig"] for e in entries if e["min_pseudo_inertia_eig"] is not None]
        finals = [e["final_error"] for e in entries if e["final_error"] is not None]
        per_controller[law] = {
            "success_rate": successes / len(entries),
            "success_rate_ci95": success_interval(successes, len(entries)),
            "settling_time_median": float(np.median(times)) if times else None,
            "settling_time_p90": float(np.percentile(times, 90)) if times else None,
            "final_error_median": float(np.median(finals)) if finals else None,
            "failed_runs": sum(e["failed"] is not None for e in entries),
            "runs_saturated": sum((e["saturated_samples"] or 0) > 0 for e in entries),
            "min_eig_estimate_min": float(min(eigs)) if eigs else None,
            "runs_with_indefinite_estimate": sum(e < 0 for e in eigs),
            "min_pseudo_inertia_eig_min": float(min(pseudo)) if pseudo else None,
        }
        rates, intervals = [], []
        for T in periods:
            at = [e["success"] for draw, e in zip(design.draws, entries) if draw["period"] == T]
            rates.append(float(np.mean(at)) if at else None)
            intervals.append(success_interval(sum(at), len(at)) if at else None)
        per_period[law] = rates
        per_controller[law]["success_rate_per_period_ci95"] = intervals
    per_period["draws"] = [sum(draw["period"] == T for draw in design.draws) for T in periods]
    return {"draws": len(design.draws), "per_controller": per_controller, "per_period": per_period}


MIN_SUCCESS_RATE = 0.8
"""The success rate a law needs over a design's draws (and per period, over that period's) to be recommended."""


def _law_faults(
    entry: dict, rate: float | None, interval, failed: int, saturated: int, draws: int, threshold: float
) -> str | None:
    """Why a law cannot be recommended (None: it can)."""
    if draws == 0:
        return "no draw"
    if failed:
        return f"{failed} failed run(s) (diverged, raised or non-finite)"
    if rate < threshold:
        why = f"success {rate:.2f} [{interval[0]:.2f}, {interval[1]:.2f}] < {threshold:g}"
        if saturated:
            why += f", {saturated} run(s) saturated"
        if entry.get("final_error_median") is not None:
            why += f", final error median {entry['final_error_median']:.3g} rad"
        return why
    return None


def recommend(summary: dict, *, threshold: float = MIN_SUCCESS_RATE, design: DesignOutcomes | None = None) -> dict:
    """The law a design's results recommend, overall and per period, computed from :func:`summarize_laws`.

    Laws are ranked by the lower end of the success rate's 95 % Wilson interval, then by the median settling
    time (shorter first); a law with a failed run (diverged, raised, non-finite) cannot be recommended, nor
    one whose success rate is below ``threshold``. When no law qualifies, ``recommended`` is None and
    ``recommended_reason`` says why for each law.

    Args:
        summary: :func:`summarize_laws` of the design.
        threshold: the smallest success rate a recommended law needs, in [0, 1].
        design: the design's records, for the per-period failures and saturation (optional: without it the
            per-period ranking counts only successes).

    Returns:
        ``recommended`` (a law or None), ``recommended_reason`` (a sentence), ``recommended_ci95`` (its
        interval or None), ``runner_up`` (the next qualifying law by the ranking, or None) and
        ``per_period_recommended`` (one law or None per period of ``summary["per_period"]["T"]``).
    """
    if not 0 <= threshold <= 1:
        raise ValueError(f"threshold: must be in [0, 1], got {threshold}")
    laws = summary["per_controller"]

    def rank(law, interval, median):
        return (-interval[0], np.inf if median is None else median, law)

    ranked, faults = [], {}
    for law, e in laws.items():
        why = _law_faults(
            e,
            e["success_rate"],
            e["success_rate_ci95"],
            e["failed_runs"],
            e["runs_saturated"],
            summary["draws"],
            threshold,
        )
        if why is None:
            ranked.append(rank(law, e["success_rate_ci95"], e["settling_time_median"]))
        else:
            faults[law] = why
    ranked.sort()
    best = ranked[0][2] if ranked else None
    runner = ranked[1][2] if len(ranked) > 1 else None
    if best is None:
        reason = (
            f"no law qualifies on this arm at these periods (a recommended law needs success >= {threshold:g} and no failed run): "
            + "; ".join(f"{law}: {why}" for law, why in faults.items())
        )
    else:
        e = laws[best]
        ci = e["success_rate_ci95"]
        reason = (
            f"{best}: success {e['success_rate']:.2f} (95 % CI [{ci[0]:.2f}, {ci[1]:.2f}]), the highest lower bound of the laws with no failed run"
            + (f", settling median {e['settling_time_median']:.3g} s" if e["settling_time_median"] is not None else "")
            + (
                f"; runner-up {runner} ({laws[runner]['success_rate']:.2f}, CI [{laws[runner]['success_rate_ci95'][0]:.2f}, "
                f"{laws[runner]['success_rate_ci95'][1]:.2f}])"
                if runner
                else "; no runner-up qualifies"
            )
        )
    per_period = []
    for i, T in enumerate(summary["per_period"]["T"]):
        candidates = []
        for law, e in laws.items():
            rate, interval = summary["per_period"][law][i], e["success_rate_per_period_ci95"][i]
            if rate is None:
                continue
            failed = saturated = 0
            if design is not None:
                at = [r for d, r in zip(design.draws, design.records[law]) if d["period"] == T]
                failed, saturated = (
                    sum(r["failed"] is not None for r in at),
                    sum((r["saturated_samples"] or 0) > 0 for r in at),
                )
            if _law_faults({}, rate, interval, failed, saturated, 1, threshold) is None:
                times = None
                if design is not None:
                    settled = [
                        r["settling_time"]
                        for d, r in zip(design.draws, design.records[law])
                        if d["period"] == T and r["success"]
                    ]
                    times = float(np.median(settled)) if settled else None
                candidates.append(rank(law, interval, times))
        per_period.append(min(candidates)[2] if candidates else None)
    return {
        "recommended": best,
        "recommended_reason": reason,
        "recommended_ci95": None if best is None else laws[best]["success_rate_ci95"],
        "runner_up": runner,
        "per_period_recommended": per_period,
    }


def paired_settling_differences(
    design: DesignOutcomes, periods: Sequence[float], first: str, others: Sequence[str]
) -> dict:
    """:func:`paired_difference` of settling times ``first - other`` per period, for each of ``others`` the design has.

    Args:
        design: the design's records.
        periods: the periods [s] to pair within.
        first: the law whose settling time comes first.
        others: the laws to compare it with (those the design lacks are left out).

    Returns:
        ``{f"{first}_minus_{other}": {f"{T:g}": paired difference}}``.
    """
    paired = {}
    for other in others:
        if {first, other} <= set(design.records):
            paired[f"{first}_minus_{other}"] = {
                f"{T:g}": paired_difference(
                    [e["settling_time"] for d, e in zip(design.draws, design.records[first]) if d["period"] == T],
                    [e["settling_time"] for d, e in zip(design.draws, design.records[other]) if d["period"] == T],
                )
                for T in periods
            }
    return paired


def paired_answer(per_period: dict, first: str, other: str) -> str:
    """One sentence per period on whether ``first`` settles faster than ``other``, read off the 95 % intervals.

    Args:
        per_period: one entry of :func:`paired_settling_differences` (``{f"{T:g}": paired difference}``).
        first: the name of the law the sentence judges (the ``first`` of the paired differences), as it names it.
        other: the name of the law it is compared with (the ``second``), likewise.

    Returns:
        The sentences: at each period, faster (the interval below 0), slower (above 0), not resolved (it
        contains 0), or not measurable (fewer than two draws where both settle).
    """
    sentences = []
    for T, entry in per_period.items():
        interval = entry["ci95"]
        if interval is None:
            verdict = f"not measurable ({entry['draws_both_settle']} draw(s) where both settle)"
        elif interval[1] < 0:
            verdict = f"{first} settles faster, by {-entry['mean']:.3g} s on average (95 % CI [{-interval[1]:.3g}, {-interval[0]:.3g}] s)"
        elif interval[0] > 0:
            verdict = f"{first} settles slower, by {entry['mean']:.3g} s on average (95 % CI [{interval[0]:.3g}, {interval[1]:.3g}] s)"
        else:
            verdict = (
                f"no difference resolved (mean {entry['mean']:.3g} s, 95 % CI [{interval[0]:.3g}, {interval[1]:.3g}] s)"
            )
        only = f"; only {first} settles in {entry['only_first_settles']}, only {other} in {entry['only_second_settles']} draw(s)"
        sentences.append(f"T = {T} s: {verdict}{only}.")
    return " ".join(sentences)
