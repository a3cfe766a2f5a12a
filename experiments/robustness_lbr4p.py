"""Monte Carlo robustness of the joint-space laws on an arm (the LBR4+ by default), one question per design.

- ``actuator_inertia`` (the ACPP paper's question): exact links, the true reflected rotor inertia scaled
  log-uniformly per joint in ``inertia_scale_range``, the paper's gains and task, no noise, no limits; per
  period, the paired settling-time differences ACPP - PD and ACPP - IDFL.
- ``model_errors`` (a real arm's): link masses and inertias scaled (one factor each per draw), a payload on
  the last body with a mass, measurement noise, effort limits, the reflected inertia as above; every law at
  the paper's gains or the rule's (``gains``: :func:`acpp_drake.analysis.gain_rule.rule_gains`, one gain per joint), the
  full-parameter laws bounded (``upper_parameters`` from :func:`acpp_drake.analysis.model_error.largest_plausible_parameters`
  x ``parameter_margin``, ``rotor_bounds``).

What is not given is derived from the arm: the set-point (:func:`acpp_drake.arms.setups.set_point`), the payload
range (``payload_mass_range: null``: the largest payload whose gravity torque stays below
``payload_torque_fraction`` of every joint's effort limit at any posture, and that the limits can hold on the
way from ``q0`` to ``q_d`` with the link error), the run length per period (``durations: null``: ``max(15 s, 12 000 T,
20 tau, 3 t_int)`` with ``tau`` the rule's slowest closed-loop time constant and ``t_int`` the time the
adaptation's integral action needs to remove the expected gravity error), the rotor bounds (``rotor_bounds: arm``:
per joint ``[beta, 1.25 x the largest reflected inertia a draw allows]``).

Each draw (seeded, :mod:`acpp_drake.studies`) takes one period from ``periods`` (every period equally often)
and runs for that period's duration; a run succeeds when it settles to 1e-3 rad inside it without diverging
or failing. The recommendation is computed from the results (:func:`acpp_drake.studies.robustness.recommend`): the law
with the highest lower end of its success rate's 95 % interval, no failed run and a success rate of at least
``min_success_rate``, overall and per period; None when no law qualifies, with the reasons.
Runs go to local processes or a Dask scheduler (``--dask ADDRESS``, ``--dask local:N``); each finished run is
stored in OUT/runs/ at once (``--resume`` computes only the missing ones). Writes to --out: results.json,
runs.csv, REPORT.md, success_rate.png, settling_times.png, paired_differences.png, min_eigenvalue_cdf.png,
config.yaml, runs/.

    python experiments/robustness_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--dask ADDRESS|local:N] [--resume]
"""

import functools
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from acpp_drake import analysis, arms, cli, studies
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.config import AcppSetPointGains, dump_config, fill_set_point
from acpp_drake.reports import robustness as robustness_report
from acpp_drake.validation import positive_scalar, vector

PROGRAM = "robustness_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "robustness_lbr4p.yaml"
COMPILABLE = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive"}
DESIGNS = ("actuator_inertia", "model_errors")


@dataclass
class RobustnessExperimentConfig(AcppSetPointGains):
    """SI units; the task and the paper's gains are the ACPP paper's."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = (
        "q0",
        "q_d",
        "initial_estimate",
        "payload_mass_range",
    )  # another model: derived unless given

    design: str = "both"
    gains: str = "rule"
    draws: int = 100
    model_errors_draws: int | None = None  # the model-error design's draws when not `draws` (its runs cost ~10x more)
    seed: int = 0
    duration: float = 600.0  # a cap on every run's length (--smoke lowers it to smoke_duration)
    periods: list[float] = field(default_factory=lambda: [0.001, 0.005, 0.01, 0.025, 0.05])
    durations: list[float] | None = None  # per period; null: derived (module docstring)
    controllers: list[str] = field(
        default_factory=lambda: [
            "idfl",
            "pd",
            "acpp",
            "acpp_box",
            "acpp_natural",
            "adaptive",
            "slotine_li_gradient",
            "slotine_li_natural",
        ]
    )
    actuator_inertia_controllers: list[str] = field(default_factory=lambda: ["idfl", "pd", "acpp", "acpp_box"])
    actuator_inertia_duration: float = 20.0
    inertia_scale_range: list[float] = field(default_factory=lambda: [0.25, 4.0])
    link_scale_spread: float = 0.2
    payload_mass_range: list[float] | None = None  # kg; null: derived from the effort limits
    payload_torque_fraction: float = 0.2  # the derived payload's gravity torque <= this x every effort limit
    payload_center_of_mass: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])
    max_position_noise: float = 1.0e-4
    max_velocity_noise: float = 1.0e-3
    effort_limits: bool = True
    q0: list[float] | None = None
    beta_max: float = 20.0
    accepted_error: float = 0.05
    sampling_margin: float = 0.25
    coupled_margin: float = (
        1.0  # the gain rule's bound on the coupled arm's T lambda_max(K_v H^-1) (acpp_drake.analysis)
    )
    parameter_gain: float = 10.0
    parameter_rate: float | None = (
        0.35  # rule gains: the natural law's gamma = parameter_rate K_v (acpp_drake.analysis)
    )
    natural_rate: float | None = (
        1.5  # rule gains: per body, gamma_b = natural_rate / rho_b (acpp_drake.analysis.model_error.natural_body_gains); null: one gamma
    )
    gradient_rate: float | None = (
        None  # rule gains, metric upper: the gradient law's gamma_b likewise at the bound; null: gradient_parameter_gain
    )
    gradient_parameter_gain: float = 0.1
    gradient_metric: str = "upper"
    max_rate: float | None = 4.0
    max_step: float = 0.02
    parameter_margin: float | None = 4.0
    lower_fraction: float = 1.0e-5
    rotor_bounds: str | list[float] | None = (
        "arm"  # arm: per joint [beta, 1.25 x largest truth]; [low, high]; null: none
    )
    rotor_bound_margin: float = 1.25
    check_stability: bool = True  # the rule checks its gains on the sampled loop (acpp_drake.analysis)
    min_success_rate: float = 0.8  # a recommended law's success rate (acpp_drake.studies.robustness.recommend)
    compiled: bool = True
    backend: str = "auto"  # the full-parameter laws' regressor: auto | drake | numba (acpp_drake.adaptation)
    accuracy: float = 1.0e-6
    workers: int = 2
    smoke_duration: float = 3.0
    smoke_draws: int = 2


def extra_arguments(parser) -> None:
    parser.add_argument(
        "--dask", help="a Dask scheduler's address, or local:N for a LocalCluster of N worker processes"
    )
    parser.add_argument("--resume", action="store_true", help="reuse every run already stored in OUT/runs/")


def draw_plants(config, design: str) -> list[dict]:
    """The seeded draws of ``design`` (:func:`acpp_drake.studies.robustness.draw_true_plants`; the same seed gives both
    designs the same inertia scales and periods); the actuator-inertia design keeps the links exact."""
    count = (
        config.model_errors_draws
        if design == "model_errors" and config.model_errors_draws is not None
        else config.draws
    )
    return studies.draw_true_plants(
        config.seed,
        count,
        len(config.q_d),
        config.periods,
        inertia_scale_range=config.inertia_scale_range,
        link_scale_spread=config.link_scale_spread,
        payload_mass_range=config.payload_mass_range,
        exact_links=design == "actuator_inertia",
    )


def rules_of(config) -> dict[float, analysis.Gains]:
    """The gain rule's gains per period for the study's model error (:func:`acpp_drake.analysis.gain_rule.rule_gains`), each
    joint's inertia bounds from the arm over the postures from ``q0`` to ``q_d``."""
    return {
        period: analysis.rule_gains(
            config.model,
            config.q_d,
            period,
            reflected_inertia_scale=tuple(config.inertia_scale_range),
            accepted_error=config.accepted_error,
            alpha=config.alpha,
            mass_spread=config.link_scale_spread,
            payload_mass=config.payload_mass_range[1],
            payload_center_of_mass=config.payload_center_of_mass,
            margin=config.sampling_margin,
            coupled_margin=config.coupled_margin,
            q0=config.q0,
            parameter_gain=config.parameter_gain,
            max_rate=config.max_rate,
            parameter_rate=config.parameter_rate,
            check_stability=config.check_stability,
        )
        for period in config.periods
    }


def derived_payload_range(config) -> list[float]:
    """``[0, m]``: the largest payload ``m`` (rounded down to 0.01 kg) whose gravity torque stays below
    ``payload_torque_fraction`` of every joint's effort limit at any posture, ``m g d_j <= f tau_max,j`` with
    ``d_j`` joint ``j``'s longest lever arm to the payload (the chain from its origin through every later
    joint's origin to the payload's centre of mass, stretched out), and that the limits can hold at the
    postures from ``q0`` to ``q_d`` with the links ``1 + link_scale_spread`` heavier
    (:func:`acpp_drake.analysis.gain_rule.rule_gains`' check). [0, 0] on an arm that gravity does not load (a horizontal arm)."""
    limits = arms.rated_effort_limits(config.model)
    unloaded = arms.make_control_plant(config.model)
    loaded = arms.make_true_plant(
        config.model, payload=arms.Payload(1.0, tuple(config.payload_center_of_mass)), reflected_inertia_scale=0.0
    )
    postures = analysis.task_postures(config.q_d, config.q0)
    links = np.array([analysis.gravity_torque(unloaded, q) for q in postures])
    per_kg = np.abs(np.array([analysis.gravity_torque(loaded, q) for q in postures]) - links)
    if not np.any(per_kg > 0):
        return [0.0, 0.0]
    largest = float(
        np.min(
            config.payload_torque_fraction * limits / (9.81 * lever_arms(config.model, config.payload_center_of_mass))
        )
    )
    room = limits - (1 + config.link_scale_spread) * np.abs(links)
    with np.errstate(divide="ignore"):
        largest = min(largest, float(np.min(np.where(per_kg > 0, room / per_kg, np.inf))))
    if largest <= 0:
        raise ValueError(
            f"payload_mass_range: no payload can be derived for {arms.arm_name(config.model)} (the limits leave no room); give it"
        )
    return [0.0, float(np.floor(100 * largest) / 100)]


def lever_arms(model, payload_center_of_mass) -> np.ndarray:
    """Per joint (velocity order), the longest lever arm [m] of a payload at ``payload_center_of_mass`` of the
    payload body: the sum of the distances between consecutive joint origins from that joint on, and from the
    last one to the payload's centre of mass (each a rigid distance within one body)."""
    plant = arms.make_control_plant(model)
    context = plant.CreateDefaultContext()
    joints = sorted(
        (plant.get_joint(i) for i in plant.GetJointIndices() if plant.get_joint(i).num_velocities() == 1),
        key=lambda j: j.velocity_start(),
    )
    origins = [joint.frame_on_child().CalcPoseInWorld(context).translation() for joint in joints]
    body = plant.GetBodyByName(arms.payload_body(plant))
    origins.append(
        plant.CalcPointsPositions(
            context, body.body_frame(), np.reshape(payload_center_of_mass, (3, 1)), plant.world_frame()
        )[:, 0]
    )
    steps = np.linalg.norm(np.diff(origins, axis=0), axis=1)
    return np.maximum(np.cumsum(steps[::-1])[::-1], 1e-3)


def derived_durations(config, rules: dict, upper) -> list[float]:
    """Per period, ``max(15 s, 12 000 T, 20 tau, 3 t_int)`` in whole seconds, capped at ``duration``: ``tau`` the rule's slowest
    closed-loop time constant at ``T`` (the paper's gains: ``1 / alpha``), ``t_int`` the time the gradient law's
    integral action takes to remove the expected gravity error at the target
    (:func:`acpp_drake.analysis.model_error.integral_settling_time`: the link error and the largest payload, the rule's ``K_p``,
    ``Gamma`` at the bound ``upper``). With the rule, the sampling bound makes ``K_v`` and the natural law's
    ``gamma`` proportional to ``1 / T``, so the feedback's and the adaptation's time constants grow with ``T``:
    12 000 samples cover the same count of them at every period (the LBR4+'s runs); ``t_int`` is the arm's own,
    54-93 s on the xArm7 against 1-6 s on the LBR4+."""
    durations = []
    for T in config.periods:
        tau = rules[T].time_constant if T in rules and rules[T].time_constant is not None else 1.0 / config.alpha
        integral = 0.0
        if T in rules and upper is not None:
            integral = analysis.integral_settling_time(
                config.model,
                config.q_d,
                rules[T].kp,
                config.alpha,
                upper,
                config.gradient_parameter_gain,
                expected_error(config),
                horizon=config.duration,
            )
        durations.append(
            float(min(config.duration, np.ceil(max(15.0, 12_000 * T, 20 * tau, 3 * integral))))
        )  # whole seconds
    return durations


def expected_error(config) -> np.ndarray:
    """The parameter error a draw may have at most, 10 per adapted body: every link x ``link_scale_spread`` and
    the largest payload on its body (:func:`acpp_drake.analysis.model_error.adapted_parameters`)."""
    return analysis.adapted_parameters(
        config.model, config.link_scale_spread, config.payload_mass_range[1], config.payload_center_of_mass
    )


def rotor_bounds_of(config):
    """The full-parameter laws' ``rotor_bounds``: per joint ``[beta, rotor_bound_margin x high x r_j]`` for
    ``arm`` (``high`` the top of ``inertia_scale_range``, ``r`` the arm's reflected inertia), the given pair,
    or None."""
    if config.rotor_bounds is None:
        return None
    if config.rotor_bounds == "arm":
        high = config.rotor_bound_margin * config.inertia_scale_range[1] * arms.true_reflected_inertia(config.model)
        initial = np.asarray(config.initial_estimate)
        return (tuple(float(config.beta) for _ in high), tuple(float(h) for h in np.maximum(high, initial)))
    if isinstance(config.rotor_bounds, str):
        raise ValueError(f"rotor_bounds: expected arm, [low, high] or null, got {config.rotor_bounds!r}")
    return tuple(vector(config.rotor_bounds, 2, "rotor_bounds"))


def run_gains(config, design: str, period: float, rules: dict) -> dict:
    """``kp``, ``kv`` (per joint with the rule), ``alpha`` and the natural law's ``parameter_gain`` of a run: the
    paper's (and the config's gamma), or the rule's (``rules``, :func:`rules_of`) for the model-error design."""
    if design == "actuator_inertia" or config.gains == "paper":
        return {"kp": config.kp, "kv": config.kv, "alpha": config.alpha, "parameter_gain": config.parameter_gain}
    gains_ = rules[period]
    gamma = gains_.parameter_gain
    if config.natural_rate is not None:
        gamma = _natural_gains(
            config.model, gains_.kv, tuple(config.q_d), tuple(config.q0), config.natural_rate, fallback=gamma
        )
    return {"kp": gains_.kp, "kv": gains_.kv, "alpha": gains_.alpha, "parameter_gain": gamma}


@functools.cache
def _natural_gains(model, kv, q_d, q0, rate, reference=None, fallback=None) -> tuple[float, ...]:
    return analysis.natural_body_gains(model, kv, analysis.task_postures(q_d, q0), rate, reference, fallback)


def make_run(
    config, design: str, draw: dict, controller: str, rules: dict, upper: tuple | None
) -> studies.JointSpaceRun:
    """One run of the study: ``draw``'s true plant under ``controller``; ``rules`` (:func:`rules_of`) and ``upper``
    (the full-parameter laws' ``upper_parameters``) computed once per study."""
    payload = (
        arms.Payload(draw["payload_mass"], tuple(config.payload_center_of_mass)) if draw["payload_mass"] > 0 else None
    )
    errors = design == "model_errors"
    effects = PlantEffects(
        effort_limits=config.effort_limits and errors,
        position_noise=draw["noise_level"] * config.max_position_noise,
        velocity_noise=draw["noise_level"] * config.max_velocity_noise,
        seed=config.seed * 100_000 + draw["draw"],
    )
    duration = (
        config.actuator_inertia_duration if not errors else config.durations[config.periods.index(draw["period"])]
    )
    robust = {}
    if controller in studies.FULL_PARAMETER_CONTROLLERS:
        robust = dict(
            upper_parameters=upper, lower_fraction=config.lower_fraction, rotor_bounds=rotor_bounds_of(config)
        )
        if controller == "slotine_li_natural":
            robust.update(
                max_rate=config.max_rate,
                max_step=config.max_step,
                parameter_gain=run_gains(config, design, draw["period"], rules)["parameter_gain"],
            )
        else:
            gamma = config.gradient_parameter_gain
            if (
                config.gradient_rate is not None
                and design == "model_errors"
                and config.gains == "rule"
                and upper is not None
                and config.gradient_metric == "upper"
            ):
                gamma = _natural_gains(
                    config.model,
                    rules[draw["period"]].kv,
                    tuple(config.q_d),
                    tuple(config.q0),
                    config.gradient_rate,
                    upper,
                )
            robust.update(parameter_gain=gamma, metric=config.gradient_metric if upper is not None else "euclidean")
    return studies.JointSpaceRun(
        name=f"{design}_draw{draw['draw']:04d}_{controller}",
        controller=controller,
        q0=tuple(config.q0),
        q_d=tuple(config.q_d),
        duration=min(duration, config.duration),
        period=draw["period"],
        **{
            key: value
            for key, value in run_gains(config, design, draw["period"], rules).items()
            if key != "parameter_gain"
        },
        adaptation_gain=config.adaptation_gain,
        beta=config.beta,
        beta_max=config.beta_max,
        initial_estimate=tuple(config.initial_estimate),
        true_reflected_inertia_scale=tuple(draw["reflected_inertia_scale"]),
        true_mass_scale=draw["mass_scale"],
        true_inertia_scale=draw["inertia_scale"],
        payload=payload,
        effects=effects,
        accuracy=config.accuracy,
        compiled=config.compiled and controller in COMPILABLE,
        model=config.model,
        monitor=False,
        backend=config.backend,
        **robust,
    )


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        RobustnessExperimentConfig,
        DEFAULT_CONFIG,
        "out/robustness_lbr4p",
        __doc__.splitlines()[0],
        argv,
        extra_arguments,
    )
    fill_set_point(config)
    if arguments.smoke:
        config.draws = min(config.draws, config.smoke_draws)
        if config.model_errors_draws is not None:
            config.model_errors_draws = min(config.model_errors_draws, config.smoke_draws)
        config.actuator_inertia_duration = min(config.actuator_inertia_duration, config.smoke_duration)
    for key, options in (
        ("design", (*DESIGNS, "both")),
        ("gradient_metric", ("euclidean", "upper")),
        ("gains", ("paper", "rule")),
    ):
        if getattr(config, key) not in options:
            raise ValueError(f"{key}: expected one of {list(options)}, got {getattr(config, key)!r}")
    for key in ("draws", "model_errors_draws"):
        if getattr(config, key) is not None and getattr(config, key) < 1:
            raise ValueError(f"{key}: must be >= 1{' or null' if key != 'draws' else ''}, got {getattr(config, key)}")
    if not config.periods:
        raise ValueError("periods: needs at least one period")
    for i, period in enumerate(config.periods):
        positive_scalar(period, f"periods[{i}]")
    if config.durations is not None:
        vector(config.durations, len(config.periods), "durations")
        for i, duration in enumerate(config.durations):
            positive_scalar(duration, f"durations[{i}]")
    positive_scalar(config.actuator_inertia_duration, "actuator_inertia_duration")
    positive_scalar(config.payload_torque_fraction, "payload_torque_fraction")
    positive_scalar(config.rotor_bound_margin, "rotor_bound_margin")
    if not 0 <= config.min_success_rate <= 1:
        raise ValueError(f"min_success_rate: must be in [0, 1], got {config.min_success_rate}")
    if not 0 <= config.link_scale_spread < 1:
        raise ValueError(f"link_scale_spread: must be in [0, 1), got {config.link_scale_spread}")
    if config.payload_mass_range is None:
        config.payload_mass_range = derived_payload_range(config)
    for name in ("inertia_scale_range", "payload_mass_range"):
        low, high = vector(getattr(config, name), 2, name)
        if not 0 <= low <= high or (name == "inertia_scale_range" and low <= 0):
            raise ValueError(f"{name}: expected [low, high] with 0 < low <= high, got {getattr(config, name)}")
    known = studies.CONTROLLERS + studies.FULL_PARAMETER_CONTROLLERS
    for key in ("controllers", "actuator_inertia_controllers"):
        names = getattr(config, key)
        if not names or [c for c in names if c not in known] or len(set(names)) != len(names):
            raise ValueError(f"{key}: expected distinct names among {known}, got {names}")
    studies.check_dask_address(arguments.dask)
    rules = rules_of(config) if config.gains == "rule" and config.design != "actuator_inertia" else {}
    upper = None
    if config.parameter_margin is not None:
        upper = tuple(
            float(x)
            for x in analysis.largest_plausible_parameters(
                config.model,
                mass_spread=config.link_scale_spread,
                payload_mass=config.payload_mass_range[1],
                payload_center_of_mass=config.payload_center_of_mass,
                margin=config.parameter_margin,
            )
        )
    if config.durations is None:
        config.durations = derived_durations(config, rules, upper)
    plan = {}
    for design in DESIGNS if config.design == "both" else (config.design,):
        draws = draw_plants(config, design)
        laws = config.actuator_inertia_controllers if design == "actuator_inertia" else config.controllers
        plan[design] = (
            draws,
            laws,
            [make_run(config, design, draw, law, rules, upper) for draw in draws for law in laws],
        )
    keys = {
        "beta": "beta",
        "initial_estimate": "initial_estimate",
        "parameter_gain": "parameter_gain",
        "max_rate": "max_rate",
        "parameter_rate": "parameter_rate",
        "lower_fraction": "lower_fraction",
        "rotor_bounds": "rotor_bounds",
        "beta_max": "beta_max",
    }
    with cli.config_keys(keys):
        for _draws, laws, specs in plan.values():
            for spec in specs[: len(laws)]:
                spec.make_controller()
    return config, arguments, plan, rules


def execute(prepared) -> None:
    config, arguments, plan, rules = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    os.environ.setdefault("DASK_TEMPORARY_DIRECTORY", str(out / "dask-scratch"))
    store = studies.RunStore(out / "runs")
    specs = sorted(
        (spec for _, _, design_specs in plan.values() for spec in design_specs),  # costly first: no long tail
        key=lambda spec: (spec.controller in studies.FULL_PARAMETER_CONTROLLERS, spec.duration),
        reverse=True,
    )
    print(
        f"{PROGRAM}: {', '.join(f'{d}: {len(v[0])} draws x {len(v[1])} laws' for d, v in plan.items())} = {len(specs)} runs"
    )
    with studies.executor_for(arguments.dask) as executor:
        kept = studies.execute_all(
            specs,
            workers=config.workers,
            executor=executor,
            store=store,
            resume=arguments.resume,
            record_failures=True,
            progress=studies.progress_printer(len(specs)),
            reduce=functools.partial(studies.outcome_arrays, tuple(config.q_d), specs[0].model),
        )
    designs = [
        studies.DesignOutcomes(
            design,
            draws,
            {law: [studies.run_outcome(kept[f"{design}_draw{d['draw']:04d}_{law}"]) for d in draws] for law in laws},
        )
        for design, (draws, laws, _) in plan.items()
    ]
    failed = sum(e["failed"] is not None for design in designs for records in design.records.values() for e in records)
    results = {
        "study": {"computed": len(store.computed), "reused": len(store.reused), "failed": failed},
        "designs": {design.name: summarize(config, design) for design in designs},
    }
    if "model_errors" in plan:
        results["designs"]["model_errors"].update(
            gains=config.gains, rule_gains={f"{T:g}": g.as_dict() for T, g in rules.items()}
        )
    robustness_report.write_runs_csv(designs, out / "runs.csv")
    figures(config, designs, results, out)
    cli.write_json(results, out / "results.json")  # no wall time in it: the same study gives the same bytes anywhere
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results, time.perf_counter() - start), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def summarize(config, design: studies.DesignOutcomes) -> dict:
    """A design's summary: every law's (:func:`acpp_drake.studies.robustness.summarize_laws`), the recommendation computed
    from it (:func:`acpp_drake.studies.robustness.recommend`: ``recommended``, ``recommended_reason``, ``recommended_ci95``,
    ``runner_up``, ``per_period.recommended``), and the paired settling-time differences ACPP - PD and
    ACPP - IDFL (actuator inertia)."""
    summary = studies.summarize_laws(design, config.periods)
    choice = studies.recommend(summary, threshold=config.min_success_rate, design=design)
    summary["per_period"]["recommended"] = choice.pop("per_period_recommended")
    summary.update(choice)
    if design.name == "actuator_inertia":
        summary["paired_settling_differences"] = studies.paired_settling_differences(
            design, config.periods, "acpp", ("pd", "idfl")
        )
    return summary


def figures(config, designs, results, out: Path) -> None:
    summaries = [results["designs"][design.name] for design in designs]
    gains_used = lambda d: "paper's gains" if d.name == "actuator_inertia" or config.gains == "paper" else "rule gains"  # noqa: E731
    titles = [f"{d.name} ({summary['draws']} draws, {gains_used(d)})" for d, summary in zip(designs, summaries)]
    robustness_report.plot_success_rates(designs, summaries, config.periods, titles, out / "success_rate.png")
    robustness_report.plot_settling_times(designs, out / "settling_times.png")
    if "actuator_inertia" in results["designs"]:
        title = "Actuator inertia only: paired settling-time differences\n(draws where both settle; < 0: ACPP faster; a law that never settles has none)"
        robustness_report.plot_paired_differences(
            results["designs"]["actuator_inertia"]["paired_settling_differences"],
            config.periods,
            title,
            out / "paired_differences.png",
        )
    robustness_report.plot_min_eigenvalue_cdf(designs, out / "min_eigenvalue_cdf.png")


def _rotor_bounds_text(config) -> str:
    if config.rotor_bounds is None:
        return "no rotor bounds"
    if config.rotor_bounds == "arm":
        low, high = rotor_bounds_of(config)
        return (
            f"rotor bounds per joint: low {low[0]:g} (beta), high [{', '.join(f'{h:.3g}' for h in high)}] kg m^2 "
            f"({config.rotor_bound_margin:g} x the largest truth a draw allows)"
        )
    return f"rotor bounds {list(config.rotor_bounds)} kg m^2 on every joint"


def _natural_text(config) -> str:
    if config.gains != "rule":
        return f"gamma {config.parameter_gain:g}"
    if config.natural_rate is None:
        return "the rule's gamma per T below"
    return (
        f"per body gamma_b = natural_rate / rho_b, every body's integral action at its prior at {config.natural_rate:g} /s: "
        "acpp_drake.analysis.model_error.natural_body_gains"
    )


def recommendation_lines(summary: dict, periods) -> list[str]:
    """The report's sentences on the recommendation (:func:`acpp_drake.studies.robustness.recommend`), overall and per period."""
    best = summary["recommended"]
    head = f"**Recommended: {best}**" if best else "**No law is recommended**"
    per_T = ", ".join(f"T = {T:g} s: {law or 'none'}" for T, law in zip(periods, summary["per_period"]["recommended"]))
    return [f"{head}: {summary['recommended_reason']}.", "", f"Per period: {per_T}."]


def report(config, results, wall: float) -> str:
    counts = ", ".join(f"{design} {summary['draws']}" for design, summary in results["designs"].items())
    arm = arms.arm_name(config.model)
    body = arms.payload_body(arms.make_control_plant(config.model))
    lines = [
        f"# Robustness of the joint-space laws on the {arm} (generated by experiments/robustness_lbr4p.py)",
        "",
        f"Seed {config.seed}; draws: {counts}; each at one period of {list(config.periods)} s, every period equally often. Reflected inertia "
        f"x[{config.inertia_scale_range[0]:g}, {config.inertia_scale_range[1]:g}] log-uniform per joint{' in both designs' if len(results['designs']) > 1 else ''}. Runs computed "
        f"{results['study']['computed']}, reused {results['study']['reused']}, failed (diverged or raised) {results['study']['failed']}; "
        f"{wall:.0f} s of wall time on {os.cpu_count()} cores ({config.workers} worker processes). Per-run data: `runs.csv`.",
    ]
    for design, summary in results["designs"].items():
        if design == "actuator_inertia":
            lines += [
                "",
                "## Actuator inertia only: the ACPP paper's question",
                "",
                f"Exact links, no payload, no noise, no effort limits, the paper's gains (K_p {config.kp:g}, K_v {config.kv:g}, alpha {config.alpha:g}) "
                f"and set-point task, {config.actuator_inertia_duration:g} s per run.",
            ]
        else:
            lines += [
                "",
                f"## The {arm}'s model errors",
                "",
                f"Link masses and inertias x[{1 - config.link_scale_spread:g}, {1 + config.link_scale_spread:g}] (one factor each per draw), payload "
                f"{config.payload_mass_range[0]:g}-{config.payload_mass_range[1]:g} kg on {body}, noise up to {config.max_position_noise:g} rad / "
                f"{config.max_velocity_noise:g} rad/s, effort limits {'on' if config.effort_limits else 'off'}; "
                f"{'the paper' if config.gains == 'paper' else 'the rule'}'s gains (acpp_drake.analysis.gain_rule.rule_gains; per T below); run length per T "
                f"{ {f'{T:g} s': f'{D:g} s' for T, D in zip(config.periods, config.durations)} }. The full-parameter laws: gradient (gain {config.gradient_parameter_gain:g}, metric {config.gradient_metric}) "
                f"and natural ({_natural_text(config)}, trust region "
                f"{f'{config.max_step:g} nepers per sample' if config.max_rate is None else f'{config.max_rate:g} nepers/s'}), both with "
                f"{'no parameter bound' if config.parameter_margin is None else f'pseudo-inertias in [{config.lower_fraction:g}, 1] x those of the largest body the model error allows, x {config.parameter_margin:g}'}"
                f" and {_rotor_bounds_text(config)}.",
            ]
            if "rule_gains" in summary and config.gains == "rule":
                lines += ["", *robustness_report.rule_gains_table(summary["rule_gains"])]
        lines += ["", *recommendation_lines(summary, config.periods)]
        lines += ["", *robustness_report.law_tables(summary, config.periods)]
        if design == "actuator_inertia":
            for key, per_T in summary["paired_settling_differences"].items():
                lines += [
                    "",
                    f"Paired settling-time difference {key.replace('_', ' ')} [s] (draws where both settle; < 0: ACPP faster):",
                    "",
                    *robustness_report.paired_table(per_T, "ACPP"),
                ]
            if "acpp_minus_pd" in summary["paired_settling_differences"]:
                lines += [
                    "",
                    "**The paper's claim** (ACPP settles faster than PD with C qdot + g when the actuator inertia is unknown), per period: "
                    + studies.paired_answer(summary["paired_settling_differences"]["acpp_minus_pd"], "ACPP", "PD"),
                ]
    names = [
        "success_rate.png",
        "settling_times.png",
        *(["paired_differences.png"] if "actuator_inertia" in results["designs"] else []),
        "min_eigenvalue_cdf.png",
    ]
    lines += ["", "Figures: " + ", ".join(f"`{name}`" for name in names) + ".", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
