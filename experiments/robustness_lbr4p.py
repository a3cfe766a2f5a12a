"""Monte Carlo robustness of the joint-space laws on the LBR4+, one question per design.

- ``actuator_inertia`` (the ACPP paper's question): exact links, the true reflected rotor inertia scaled
  log-uniformly per joint in ``inertia_scale_range``, the paper's gains and task, no noise, no limits. Per draw,
  the paired settling-time differences ACPP - PD and ACPP - IDFL.
- ``model_errors`` (a real arm's): link masses and inertias scaled (one factor each per draw), a payload on
  link 7, measurement noise, effort limits, the reflected inertia as above; every law at the paper's gains or
  at the gains of :func:`acpp_drake.gains.rule_gains` (``gains``), the full-parameter laws with their robust
  options (``upper_parameters`` from :func:`acpp_drake.gains.largest_plausible_parameters` x ``parameter_margin``,
  and ``rotor_bounds``, for both; ``max_rate`` for the natural law).

Each draw (seeded) takes one period from ``periods`` and runs for that period's entry of ``durations``. A run
succeeds when it settles to 1e-3 rad inside its horizon without diverging or failing.

Runs go to local processes, or with ``--dask ADDRESS`` to a running Dask scheduler (``--dask local:N``
starts a LocalCluster of N single-threaded worker processes); every finished run is written at once to
OUT/runs/ (``--resume`` computes only the missing ones). Writes to --out: results.json, runs.csv, REPORT.md,
success_rate.png, settling_times.png, paired_differences.png, min_eigenvalue_cdf.png, config.yaml, runs/.

    python experiments/robustness_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--dask ADDRESS|local:N] [--resume]
"""

import contextlib
import csv
import functools
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from acpp_drake import cli, gains, models, runs  # noqa: E402
from acpp_drake.config import AcppSetPointGains, dump_config, fill_set_point  # noqa: E402
from acpp_drake.inertial import InertialRegressor, pseudo_inertias  # noqa: E402
from acpp_drake.metrics import joint_space_summary  # noqa: E402
from acpp_drake.monitors import estimated_min_eigenvalues  # noqa: E402
from acpp_drake.plant_effects import PlantEffects  # noqa: E402
from acpp_drake.validation import positive_scalar, vector  # noqa: E402

PROGRAM = "robustness_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "robustness_lbr4p.yaml"
COMPILABLE = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive"}
DESIGNS = ("actuator_inertia", "model_errors")
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of a ``--dask local:N`` cluster: no statistical profiler (it samples each task's stack every
10 ms, and on 2 cores that is CPU the runs lose)."""


@dataclass
class RobustnessExperimentConfig(AcppSetPointGains):
    """SI units; the task and the paper's gains are the ACPP paper's."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = ("q0", "q_d", "initial_estimate")  # another model: derived unless given

    design: str = "both"
    gains: str = "rule"
    draws: int = 100
    model_errors_draws: int | None = None  # the model-error design's draws when not `draws` (its runs cost ~10x more)
    seed: int = 0
    duration: float = 600.0  # a cap on every run's length (--smoke lowers it to smoke_duration)
    periods: list[float] = field(default_factory=lambda: [0.001, 0.005, 0.01, 0.025, 0.05])
    durations: list[float] = field(default_factory=lambda: [15.0, 60.0, 120.0, 300.0, 600.0])
    controllers: list[str] = field(default_factory=lambda: ["idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "slotine_li_gradient", "slotine_li_natural"])
    actuator_inertia_controllers: list[str] = field(default_factory=lambda: ["idfl", "pd", "acpp", "acpp_box"])
    actuator_inertia_duration: float = 20.0
    inertia_scale_range: list[float] = field(default_factory=lambda: [0.25, 4.0])
    link_scale_spread: float = 0.2
    payload_mass_range: list[float] = field(default_factory=lambda: [0.0, 3.0])
    payload_center_of_mass: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])
    max_position_noise: float = 1.0e-4
    max_velocity_noise: float = 1.0e-3
    effort_limits: bool = True
    q0: list[float] | None = None
    beta_max: float = 20.0
    accepted_error: float = 0.05
    sampling_margin: float = 0.25
    parameter_gain: float = 10.0
    parameter_rate: float | None = 0.35   # rule gains: the natural law's gamma = parameter_rate K_v (acpp_drake.gains)
    gradient_parameter_gain: float = 0.1
    gradient_metric: str = "upper"
    max_rate: float | None = 4.0
    max_step: float = 0.02
    parameter_margin: float | None = 4.0
    lower_fraction: float = 1.0e-5
    rotor_bounds: list[float] | None = field(default_factory=lambda: [0.015, 20.0])
    compiled: bool = True
    backend: str = "auto"                 # the full-parameter laws' regressor: auto | drake | numba (acpp_drake.inertial)
    accuracy: float = 1.0e-6
    workers: int = 2
    smoke_duration: float = 3.0
    smoke_draws: int = 2


def extra_arguments(parser) -> None:
    parser.add_argument("--dask", help="a Dask scheduler's address, or local:N for a LocalCluster of N worker processes")
    parser.add_argument("--resume", action="store_true", help="reuse every run already stored in OUT/runs/")


def designs_of(config) -> tuple[str, ...]:
    return DESIGNS if config.design == "both" else (config.design,)


def inertia_lower_bound(config) -> float:
    """``H_min`` of the gain rule: the smallest true reflected inertia the draws allow; on an arm with a
    joint without rotor inertia, the smallest diagonal of the links' mass matrix at ``q_d`` the link
    scales allow instead (a lower bound of that joint's inertia)."""
    smallest = float(config.inertia_scale_range[0] * models.true_reflected_inertia(config.model).min())
    if smallest > 0:
        return smallest
    plant = models.make_control_plant(config.model)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, config.q_d)
    return float((1 - config.link_scale_spread) * np.diag(plant.CalcMassMatrix(context)).min())


def draw_count(config, design: str) -> int:
    """The number of draws of ``design``."""
    if design == "model_errors" and config.model_errors_draws is not None:
        return config.model_errors_draws
    return config.draws


def draw_plants(config, design: str) -> list[dict]:
    """The seeded draws of ``design`` (the same seed gives both designs the same inertia scales and periods):
    a per-joint reflected-inertia scale, link mass and inertia factors, a payload mass, a noise level (a
    fraction of the maximum noise) and a period; the actuator-inertia design keeps the links exact."""
    rng = np.random.default_rng(config.seed)
    low, high = np.log(config.inertia_scale_range)
    spread = config.link_scale_spread
    draws = []
    for index in range(draw_count(config, design)):
        draw = {
            "draw": index,
            "reflected_inertia_scale": [float(x) for x in np.exp(rng.uniform(low, high, len(config.q_d)))],
            "mass_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "inertia_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "payload_mass": float(rng.uniform(*config.payload_mass_range)),
            "noise_level": float(rng.uniform(0.0, 1.0)),
            "period": float(config.periods[rng.integers(len(config.periods))]),
        }
        if design == "actuator_inertia":
            draw.update(mass_scale=1.0, inertia_scale=1.0, payload_mass=0.0, noise_level=0.0)
        draws.append(draw)
    return draws


@functools.cache
def upper_parameters(model: str, spread: float, payload_mass: float, payload_center_of_mass: tuple, margin: float) -> tuple[float, ...]:
    """The full-parameter laws' ``upper_parameters``: the largest body the study's model error allows, x margin."""
    upper = gains.largest_plausible_parameters(model, mass_spread=spread, payload_mass=payload_mass, payload_center_of_mass=payload_center_of_mass, margin=margin)
    return tuple(float(x) for x in upper)


def rule(config, period: float) -> gains.Gains:
    """The gain rule's gains at ``period`` for the study's model error (computed once per set of arguments)."""
    return _rule(
        config.model, tuple(config.q_d), period, inertia_lower_bound(config), config.accepted_error, config.alpha, config.link_scale_spread,
        config.payload_mass_range[1], tuple(config.payload_center_of_mass), config.sampling_margin, tuple(config.q0),
        config.parameter_gain, config.max_rate, config.parameter_rate,
    )  # fmt: skip


@functools.cache
def _rule(model, q_d, period, lower, accepted, alpha, spread, payload, center, margin, q0, gamma, max_rate, rate) -> gains.Gains:
    return gains.rule_gains(
        model, q_d, period, inertia_lower_bound=lower, accepted_error=accepted, alpha=alpha, mass_spread=spread, payload_mass=payload,
        payload_center_of_mass=center, margin=margin, q0=q0, parameter_gain=gamma, max_rate=max_rate, parameter_rate=rate,
    )  # fmt: skip


def run_gains(config, design: str, period: float) -> dict:
    """``kp``, ``kv``, ``alpha`` and the natural law's ``parameter_gain`` of a run: the paper's (and the config's
    gamma), or the rule's for the model-error design."""
    if design == "actuator_inertia" or config.gains == "paper":
        return {"kp": config.kp, "kv": config.kv, "alpha": config.alpha, "parameter_gain": config.parameter_gain}
    gains_ = rule(config, period)
    return {"kp": gains_.kp, "kv": gains_.kv, "alpha": gains_.alpha, "parameter_gain": gains_.parameter_gain}


def make_run(config, design: str, draw: dict, controller: str) -> runs.JointSpaceRun:
    payload = models.Payload(draw["payload_mass"], tuple(config.payload_center_of_mass)) if draw["payload_mass"] > 0 else None
    errors = design == "model_errors"
    effects = PlantEffects(
        effort_limits=config.effort_limits and errors,
        position_noise=draw["noise_level"] * config.max_position_noise,
        velocity_noise=draw["noise_level"] * config.max_velocity_noise,
        seed=config.seed * 100_000 + draw["draw"],
    )
    duration = config.actuator_inertia_duration if not errors else config.durations[config.periods.index(draw["period"])]
    robust = {}
    if controller in runs.FULL_PARAMETER_CONTROLLERS:
        bounds = None if config.rotor_bounds is None else tuple(config.rotor_bounds)
        upper = None
        if config.parameter_margin is not None:
            upper = upper_parameters(config.model, config.link_scale_spread, config.payload_mass_range[1], tuple(config.payload_center_of_mass), config.parameter_margin)
        robust = dict(upper_parameters=upper, lower_fraction=config.lower_fraction, rotor_bounds=bounds)
        if controller == "slotine_li_natural":
            robust.update(max_rate=config.max_rate, max_step=config.max_step, parameter_gain=run_gains(config, design, draw["period"])["parameter_gain"])
        else:
            robust.update(parameter_gain=config.gradient_parameter_gain, metric=config.gradient_metric if upper is not None else "euclidean")
    return runs.JointSpaceRun(
        name=f"{design}_draw{draw['draw']:04d}_{controller}", controller=controller, q0=tuple(config.q0), q_d=tuple(config.q_d),
        duration=min(duration, config.duration), period=draw["period"],
        **{key: value for key, value in run_gains(config, design, draw["period"]).items() if key != "parameter_gain"},
        adaptation_gain=config.adaptation_gain, beta=config.beta, beta_max=config.beta_max,
        initial_estimate=tuple(config.initial_estimate), reflected_inertia_scale=tuple(draw["reflected_inertia_scale"]),
        true_mass_scale=draw["mass_scale"], true_inertia_scale=draw["inertia_scale"], payload=payload, effects=effects,
        accuracy=config.accuracy, compiled=config.compiled and controller in COMPILABLE, model=config.model,
        monitor=False, backend=config.backend, **robust,
    )  # fmt: skip


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        RobustnessExperimentConfig, DEFAULT_CONFIG, "out/robustness_lbr4p", __doc__.splitlines()[0], argv, extra_arguments
    )  # fmt: skip
    fill_set_point(config)
    if arguments.smoke:
        config.draws = min(config.draws, config.smoke_draws)
        if config.model_errors_draws is not None:
            config.model_errors_draws = min(config.model_errors_draws, config.smoke_draws)
        config.actuator_inertia_duration = min(config.actuator_inertia_duration, config.smoke_duration)
    if config.design not in DESIGNS + ("both",):
        raise ValueError(f"design: expected one of {list(DESIGNS) + ['both']}, got {config.design!r}")
    if config.gradient_metric not in ("euclidean", "upper"):
        raise ValueError(f"gradient_metric: expected 'euclidean' or 'upper', got {config.gradient_metric!r}")
    if config.gains not in ("paper", "rule"):
        raise ValueError(f"gains: expected 'paper' or 'rule', got {config.gains!r}")
    if config.draws < 1:
        raise ValueError(f"draws: must be >= 1, got {config.draws}")
    if config.model_errors_draws is not None and config.model_errors_draws < 1:
        raise ValueError(f"model_errors_draws: must be >= 1 or null, got {config.model_errors_draws}")
    if not config.periods:
        raise ValueError("periods: needs at least one period")
    for i, period in enumerate(config.periods):
        positive_scalar(period, f"periods[{i}]")
    vector(config.durations, len(config.periods), "durations")
    for i, duration in enumerate(config.durations):
        positive_scalar(duration, f"durations[{i}]")
    positive_scalar(config.actuator_inertia_duration, "actuator_inertia_duration")
    for name in ("inertia_scale_range", "payload_mass_range"):
        low, high = vector(getattr(config, name), 2, name)
        if not 0 <= low <= high or (name == "inertia_scale_range" and low <= 0):
            raise ValueError(f"{name}: expected [low, high] with 0 < low <= high, got {getattr(config, name)}")
    if not 0 <= config.link_scale_spread < 1:
        raise ValueError(f"link_scale_spread: must be in [0, 1), got {config.link_scale_spread}")
    known = runs.CONTROLLERS + runs.FULL_PARAMETER_CONTROLLERS
    for key in ("controllers", "actuator_inertia_controllers"):
        names = getattr(config, key)
        if not names or [c for c in names if c not in known] or len(set(names)) != len(names):
            raise ValueError(f"{key}: expected distinct names among {known}, got {names}")
    if arguments.dask is not None and not (arguments.dask.startswith("local:") and arguments.dask[6:].isdigit() or ":" in arguments.dask):
        raise ValueError(f"--dask: expected a scheduler address (host:port, tcp://...) or local:N, got {arguments.dask!r}")
    studies = {}
    for design in designs_of(config):
        draws = draw_plants(config, design)
        laws = config.actuator_inertia_controllers if design == "actuator_inertia" else config.controllers
        studies[design] = (draws, laws, [make_run(config, design, draw, law) for draw in draws for law in laws])
    keys = {"beta": "beta", "initial_estimate": "initial_estimate", "parameter_gain": "parameter_gain", "max_rate": "max_rate", "parameter_rate": "parameter_rate",
            "lower_fraction": "lower_fraction", "rotor_bounds": "rotor_bounds", "beta_max": "beta_max"}  # fmt: skip
    with cli.config_keys(keys):
        for draws, laws, specs in studies.values():
            for spec in specs[: len(laws)]:
                spec.make_controller()
    return config, arguments, studies


@contextlib.contextmanager
def executor_for(address: str | None):
    """None (local processes), or a Dask executor for ``address`` / ``local:N`` (Dask imported only here)."""
    if address is None:
        yield None
        return
    try:
        import dask
        import distributed
    except ImportError:
        raise ValueError("--dask: needs Dask: pip install '.[cluster]'") from None
    with contextlib.ExitStack() as stack:
        if address.startswith("local:"):
            stack.enter_context(dask.config.set(LOCAL_WORKER_CONFIG))  # the worker processes inherit it
            cluster = stack.enter_context(distributed.LocalCluster(n_workers=int(address[6:]), threads_per_worker=1, processes=True, dashboard_address=None))
            client = stack.enter_context(distributed.Client(cluster))
        else:
            client = stack.enter_context(distributed.Client(address))
        yield client.get_executor(pure=False)


def outcome_arrays(q_d, model, logs) -> dict[str, np.ndarray]:
    """What the study keeps of one run, computed where the run ran (``execute_all``'s ``reduce``): NaN
    stands for "none" (no settling, no estimate). ``min_eig_M_plus_estimate`` is the smallest eigenvalue over
    every sample of the law's whole estimated inertia: ``M(pi_hat) + diag(a_hat)`` for a full-parameter law
    (its link estimates included), ``M + diag(a_hat)`` with the link-only model of ``model`` for the ACPP
    laws; ``min_pseudo_inertia_eig`` the smallest eigenvalue of any adapted pseudo-inertia over every
    sample. Everything it calls is importable by name: a remote Dask worker unpickles it from this script
    (run as ``__main__``) by value (a plant cached in a module global here would not travel)."""
    plant = models.make_control_plant(model)
    eig, pseudo = np.nan, np.nan
    if "inertial_parameter_estimate" in logs:
        regressor = InertialRegressor(plant)
        model_parameters = regressor.parameters().reshape(-1, 10)
        adapted = np.flatnonzero(model_parameters[:, 0] > 0)  # bodies="all": every body with a mass
        if logs["inertial_parameter_estimate"].shape[1] != 10 * adapted.size:
            raise ValueError("outcome_arrays: the full estimate needs every body adapted (bodies='all')")
        parameters = np.tile(model_parameters, (len(logs["q"]), 1, 1))
        parameters[:, adapted] = logs["inertial_parameter_estimate"].reshape(len(logs["q"]), -1, 10)
        pseudo = float(np.linalg.eigvalsh(pseudo_inertias(parameters[:, adapted].reshape(-1, 10)))[:, 0].min())
        parameters = parameters.reshape(len(logs["q"]), -1)
        rotors = logs["estimate"]
        eig = min(np.linalg.eigvalsh(regressor.mass_matrix(q, pi) + np.diag(a))[0] for q, pi, a in zip(logs["q"], parameters, rotors))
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


RECORD_KEYS = ("settling_time", "final_error", "saturated_samples", "min_estimate", "min_eig_M_plus_estimate", "min_pseudo_inertia_eig")


def run_outcome(kept) -> dict:
    """The per-run record (``runs.csv``, the summaries) from :func:`outcome_arrays` (or a failure)."""
    if isinstance(kept, runs.RunFailure):
        return {"success": False, "failed": kept.message, **{key: None for key in RECORD_KEYS}}

    def number(key):
        value = float(kept[key])
        return None if np.isnan(value) else value

    record = {"success": number("settling_time") is not None, "failed": None, **{key: number(key) for key in RECORD_KEYS}}
    record["saturated_samples"] = int(kept["saturated_samples"])
    return record


def execute(prepared) -> None:
    config, arguments, studies = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    os.environ.setdefault("DASK_TEMPORARY_DIRECTORY", str(out / "dask-scratch"))
    store = runs.RunStore(out / "runs")
    specs = [spec for _, _, design_specs in studies.values() for spec in design_specs]
    print(f"{PROGRAM}: {', '.join(f'{d}: {len(v[0])} draws x {len(v[1])} laws' for d, v in studies.items())} = {len(specs)} runs")
    with executor_for(arguments.dask) as executor:
        kept = runs.execute_all(specs, workers=config.workers, executor=executor, store=store, resume=arguments.resume,
                                record_failures=True, progress=progress_printer(len(specs)),
                                reduce=functools.partial(outcome_arrays, tuple(config.q_d), specs[0].model))  # fmt: skip
    outcomes = {spec.name: run_outcome(kept[spec.name]) for spec in specs}
    results = {
        "study": {"computed": len(store.computed), "reused": len(store.reused), "failed": sum(e["failed"] is not None for e in outcomes.values())},
        "designs": {design: summarize(config, design, draws, laws, outcomes) for design, (draws, laws, _) in studies.items()},
    }
    if "model_errors" in studies:
        results["designs"]["model_errors"]["gains"] = config.gains
        results["designs"]["model_errors"]["rule_gains"] = {f"{T:g}": rule(config, T).as_dict() for T in config.periods}
    write_csv(studies, outcomes, out / "runs.csv")
    figures(config, studies, outcomes, results, out)
    cli.write_json(results, out / "results.json")  # no wall time in it: the same study gives the same bytes anywhere
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results, time.perf_counter() - start), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def progress_printer(total: int):
    """A tqdm bar with ETA when tqdm is installed, else one line per finished run."""
    try:
        from tqdm import tqdm
    except ImportError:
        return print
    bar = tqdm(total=total, unit="run", file=sys.stdout, mininterval=1.0)

    def update(line: str) -> None:
        bar.update(1)
        bar.set_postfix_str(line.split(":")[0])

    return update


def wilson(successes: int, total: int) -> list[float]:
    """The 95 % Wilson score interval of a success rate (SciPy's)."""
    if total == 0:
        return [0.0, 1.0]
    interval = stats.binomtest(successes, total).proportion_ci(confidence_level=0.95, method="wilson")
    return [float(interval.low), float(interval.high)]


def paired_difference(first: list, second: list) -> dict:
    """Paired settling-time difference ``first - second`` over the draws where both settle: mean, median and the
    95 % t interval of the mean (SciPy's ``ttest_rel``), with the counts of draws where only one settles."""
    both = [(a, b) for a, b in zip(first, second) if a is not None and b is not None]
    entry = {"draws_both_settle": len(both), "only_first_settles": sum(a is not None and b is None for a, b in zip(first, second)),
             "only_second_settles": sum(a is None and b is not None for a, b in zip(first, second)), "mean": None, "median": None, "ci95": None}  # fmt: skip
    if both:
        differences = np.array([a - b for a, b in both])
        entry.update(mean=float(differences.mean()), median=float(np.median(differences)))
        if len(both) > 1 and np.ptp(differences) > 0:
            interval = stats.ttest_rel([a for a, _ in both], [b for _, b in both]).confidence_interval(0.95)
            entry["ci95"] = [float(interval.low), float(interval.high)]
    return entry


def summarize(config, design, draws, laws, outcomes) -> dict:
    name = lambda draw, law: f"{design}_draw{draw['draw']:04d}_{law}"  # noqa: E731
    per_controller, per_period = {}, {"T": [float(T) for T in config.periods]}
    for law in laws:
        entries = [outcomes[name(draw, law)] for draw in draws]
        successes = sum(e["success"] for e in entries)
        times = [e["settling_time"] for e in entries if e["success"]]
        eigs = [e["min_eig_M_plus_estimate"] for e in entries if e["min_eig_M_plus_estimate"] is not None]
        pseudo = [e["min_pseudo_inertia_eig"] for e in entries if e["min_pseudo_inertia_eig"] is not None]
        finals = [e["final_error"] for e in entries if e["final_error"] is not None]
        per_controller[law] = {
            "success_rate": successes / len(entries),
            "success_rate_ci95": wilson(successes, len(entries)),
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
        for T in config.periods:
            at = [outcomes[name(draw, law)]["success"] for draw in draws if draw["period"] == T]
            rates.append(float(np.mean(at)) if at else None)
            intervals.append(wilson(sum(at), len(at)) if at else None)
        per_period[law] = rates
        per_controller[law]["success_rate_per_period_ci95"] = intervals
    per_period["draws"] = [sum(draw["period"] == T for draw in draws) for T in config.periods]
    summary = {"draws": len(draws), "per_controller": per_controller, "per_period": per_period}
    if design == "actuator_inertia":
        paired = {}
        for other in ("pd", "idfl"):
            if {"acpp", other} <= set(laws):
                paired[f"acpp_minus_{other}"] = {
                    f"{T:g}": paired_difference(
                        [outcomes[name(d, "acpp")]["settling_time"] for d in draws if d["period"] == T],
                        [outcomes[name(d, other)]["settling_time"] for d in draws if d["period"] == T],
                    )
                    for T in config.periods
                }
        summary["paired_settling_differences"] = paired
    else:
        full = [law for law in laws if law in runs.FULL_PARAMETER_CONTROLLERS]
        summary["recommended"] = "slotine_li_natural" if "slotine_li_natural" in full else (full[0] if full else None)
    return summary


def write_csv(studies, outcomes, path: Path) -> None:
    """One row per run: the design, the draw's plant, the law and what the run kept."""
    joints = len(next(iter(studies.values()))[0][0]["reflected_inertia_scale"])
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["design", "draw", "period", "law", "mass_scale", "inertia_scale", "payload_mass", "noise_level",
                         *(f"reflected_inertia_scale_{j + 1}" for j in range(joints)), "success", *RECORD_KEYS, "failed"])  # fmt: skip
        for design, (draws, laws, _) in studies.items():
            for draw in draws:
                for law in laws:
                    e = outcomes[f"{design}_draw{draw['draw']:04d}_{law}"]
                    writer.writerow([design, draw["draw"], draw["period"], law, draw["mass_scale"], draw["inertia_scale"], draw["payload_mass"],
                                     draw["noise_level"], *draw["reflected_inertia_scale"], int(e["success"]),
                                     *("" if e[key] is None else e[key] for key in RECORD_KEYS), e["failed"] or ""])  # fmt: skip


def figures(config, studies, outcomes, results, out: Path) -> None:
    designs = list(studies)
    figure, axes = plt.subplots(1, len(designs), figsize=(6.5 * len(designs), 4.5), squeeze=False)
    for axis, design in zip(axes[0], designs):
        summary = results["designs"][design]
        for law in studies[design][1]:
            rates, intervals = summary["per_period"][law], summary["per_controller"][law]["success_rate_per_period_ci95"]
            T = [t for t, r in zip(config.periods, rates) if r is not None]
            r = np.array([r for r in rates if r is not None])
            ci = np.array([c for c in intervals if c is not None])
            axis.errorbar(T, r, yerr=[r - ci[:, 0], ci[:, 1] - r], marker="o", capsize=3, label=law)
        gains_used = "paper's gains" if design == "actuator_inertia" or config.gains == "paper" else "rule gains"
        axis.set(xscale="log", xlabel="sampling period T [s]", ylabel="success rate (settles to 1e-3 rad), 95 % CI", ylim=(-0.05, 1.05),
                 title=f"{design} ({summary['draws']} draws, {gains_used})")  # fmt: skip
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(out / "success_rate.png", dpi=110)
    plt.close(figure)

    figure, axes = plt.subplots(1, len(designs), figsize=(6.5 * len(designs), 4.5), squeeze=False)
    for axis, design in zip(axes[0], designs):
        draws, laws, _ = studies[design]
        data = [[outcomes[f"{design}_draw{d['draw']:04d}_{law}"]["settling_time"] for d in draws if outcomes[f"{design}_draw{d['draw']:04d}_{law}"]["success"]] for law in laws]
        positions = [i for i, values in enumerate(data) if len(values) > 1]
        if positions:
            axis.violinplot([data[i] for i in positions], positions=positions, showmedians=True)
        axis.set_xticks(range(len(laws)), laws, rotation=30, ha="right")
        axis.set(ylabel="settling time to 1e-3 rad [s] (runs that settle)", title=f"{design}: settling times")
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(out / "settling_times.png", dpi=110)
    plt.close(figure)

    if "actuator_inertia" in results["designs"]:
        paired = results["designs"]["actuator_inertia"]["paired_settling_differences"]
        figure, axis = plt.subplots(figsize=(8, 4.5))
        for offset, (key, per_T) in zip((-0.04, 0.04), paired.items()):
            T = np.array(config.periods)
            means = [per_T[f"{t:g}"]["mean"] for t in config.periods]
            cis = [per_T[f"{t:g}"]["ci95"] for t in config.periods]
            keep = [i for i, (m, c) in enumerate(zip(means, cis)) if m is not None and c is not None]
            if keep:
                m = np.array([means[i] for i in keep])
                c = np.array([cis[i] for i in keep])
                axis.errorbar(T[keep] * (1 + offset), m, yerr=[m - c[:, 0], c[:, 1] - m], marker="o", capsize=3, label=key.replace("_", " "))
        axis.axhline(0.0, color="k", linewidth=0.8)
        axis.set(xscale="log", xlabel="sampling period T [s]", ylabel="paired settling-time difference [s], mean and 95 % CI",
                 title="Actuator inertia only: paired settling-time differences\n(draws where both settle; < 0: ACPP faster; a law that never settles has none)")  # fmt: skip
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=8)
        figure.tight_layout()
        figure.savefig(out / "paired_differences.png", dpi=110)
        plt.close(figure)

    figure, axes = plt.subplots(1, len(designs), figsize=(6.5 * len(designs), 4.5), squeeze=False)
    for axis, design in zip(axes[0], designs):
        draws, laws, _ = studies[design]
        outside = 0
        for law in laws:
            values = sorted(e for d in draws if (e := outcomes[f"{design}_draw{d['draw']:04d}_{law}"]["min_eig_M_plus_estimate"]) is not None)
            outside += sum(v < -1.0 for v in values)
            if values:
                axis.step(values, np.arange(1, len(values) + 1) / len(values), where="post", label=law)
        axis.axvline(0.0, color="k", linewidth=0.8)
        axis.set_xscale("symlog", linthresh=1e-3)
        axis.set_xlim(-1.0, 100.0)
        axis.set(xlabel="min over the run of lambda_min(M(pi_hat) + diag(a_hat)) [kg m^2]", ylabel="fraction of draws",
                 title=f"{design}: definiteness of the estimate ({outside} run(s) below -1)")  # fmt: skip
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(out / "min_eigenvalue_cdf.png", dpi=110)
    plt.close(figure)


def _g(value) -> str:
    return "–" if value is None else f"{value:.3g}"


def _ci(interval, form: str = ".2f") -> str:
    return "–" if interval is None else f"[{interval[0]:{form}}, {interval[1]:{form}}]"


def report(config, results, wall: float) -> str:
    counts = ", ".join(f"{design} {summary['draws']}" for design, summary in results["designs"].items())
    lines = [
        f"# Robustness of the joint-space laws on the {'LBR4+' if config.model == 'lbr4p' else Path(config.model).stem} (generated by experiments/robustness_lbr4p.py)",
        "",
        f"Seed {config.seed}; draws: {counts}; each at one period drawn from {list(config.periods)} s. Reflected inertia "
        f"x[{config.inertia_scale_range[0]:g}, {config.inertia_scale_range[1]:g}] log-uniform per joint in both designs. Runs computed "
        f"{results['study']['computed']}, reused {results['study']['reused']}, failed (diverged or raised) {results['study']['failed']}; "
        f"{wall:.0f} s of wall time on {os.cpu_count()} cores ({config.workers} worker processes). Per-run data: `runs.csv`.",
    ]
    for design, summary in results["designs"].items():
        if design == "actuator_inertia":
            lines += ["", "## Actuator inertia only: the ACPP paper's question", "",
                      f"Exact links, no payload, no noise, no effort limits, the paper's gains (K_p {config.kp:g}, K_v {config.kv:g}, alpha {config.alpha:g}) "
                      f"and set-point task, {config.actuator_inertia_duration:g} s per run."]  # fmt: skip
        else:
            lines += ["", "## A real arm's model errors", "",
                      f"Link masses and inertias x[{1 - config.link_scale_spread:g}, {1 + config.link_scale_spread:g}] (one factor each per draw), payload "
                      f"{config.payload_mass_range[0]:g}-{config.payload_mass_range[1]:g} kg on link 7, noise up to {config.max_position_noise:g} rad / "
                      f"{config.max_velocity_noise:g} rad/s, effort limits {'on' if config.effort_limits else 'off'}; "
                      f"{'the paper' if config.gains == 'paper' else 'the rule'}'s gains (acpp_drake.gains; per T below); run length per T "
                      f"{dict(zip(config.periods, config.durations))} s. The full-parameter laws: gradient (gain {config.gradient_parameter_gain:g}, metric {config.gradient_metric}) "
                      f"and natural (gamma {config.parameter_gain:g} if not the rule's per T below, trust region "
                      f"{f'{config.max_step:g} nepers per sample' if config.max_rate is None else f'{config.max_rate:g} nepers/s'}), both with "
                      f"{'no parameter bound' if config.parameter_margin is None else f'pseudo-inertias in [{config.lower_fraction:g}, 1] x those of the largest body the model error allows, x {config.parameter_margin:g}'}"
                      f" and rotor_bounds {config.rotor_bounds} kg m^2. Recommended full-parameter law: **{summary['recommended']}**."]  # fmt: skip
            if "rule_gains" in summary and config.gains == "rule":
                lines += ["", "| T [s] | K_p | K_v | why K_v | natural gamma | why gamma |", "|---|---|---|---|---|---|"]
                lines += [f"| {T} | {g['kp']:.3g} | {g['kv']:.3g} | {g['reasons']['kv']} | {g['parameter_gain']:.3g} | {g['reasons']['parameter_gain']} |"
                          for T, g in summary["rule_gains"].items()]  # fmt: skip
        lines += ["", "| law | success [95 % CI] | settling median [s] | p90 [s] | final error median [rad] | failed | saturated runs | min eig of estimate [kg m^2] | min pseudo-inertia eig |",
                  "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for law, e in summary["per_controller"].items():
            lines.append(f"| {law} | {e['success_rate']:.2f} {_ci(e['success_rate_ci95'])} | {_g(e['settling_time_median'])} | {_g(e['settling_time_p90'])} | "
                         f"{_g(e['final_error_median'])} | {e['failed_runs']} | {e['runs_saturated']} | {_g(e['min_eig_estimate_min'])} | {_g(e['min_pseudo_inertia_eig_min'])} |")  # fmt: skip
        per_period = summary["per_period"]
        lines += ["", "| success rate [95 % CI] | " + " | ".join(f"T = {T:g} ({n} draws)" for T, n in zip(config.periods, per_period["draws"])) + " |",
                  "|---|" + "---|" * len(config.periods)]  # fmt: skip
        for law, e in summary["per_controller"].items():
            lines.append(f"| {law} | " + " | ".join(f"{_g(r)} {_ci(c)}" for r, c in zip(per_period[law], e["success_rate_per_period_ci95"])) + " |")
        if design == "actuator_inertia":
            for key, per_T in summary["paired_settling_differences"].items():
                lines += ["", f"Paired settling-time difference {key.replace('_', ' ')} [s] (draws where both settle; < 0: ACPP faster):", "",
                          "| T [s] | both settle | only ACPP | only the other | mean | 95 % CI | median |", "|---|---|---|---|---|---|---|"]  # fmt: skip
                lines += [f"| {T} | {d['draws_both_settle']} | {d['only_first_settles']} | {d['only_second_settles']} | {_g(d['mean'])} | "
                          f"{_ci(d['ci95'], '.3g')} | {_g(d['median'])} |"
                          for T, d in per_T.items()]  # fmt: skip
    names = ["success_rate.png", "settling_times.png", *(["paired_differences.png"] if "actuator_inertia" in results["designs"] else []), "min_eigenvalue_cdf.png"]
    lines += ["", "Figures: " + ", ".join(f"`{name}`" for name in names) + ".", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
