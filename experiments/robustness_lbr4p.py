"""Monte Carlo robustness of the joint-space laws on the LBR4+: does ACPP < PD < IDFL survive a real arm?

Each draw (seeded) is a true plant: the reflected rotor inertia scaled log-uniformly per joint, the link
masses and inertias scaled (one factor each per draw), a payload on link 7, measurement noise, a sampling
period from ``periods``, effort limits on. Every controller runs the ACPP paper's set-point task on every
draw. A run succeeds when it settles to 1e-3 rad inside the horizon without diverging or failing.

Runs go to local processes, or with ``--dask ADDRESS`` to a running Dask scheduler (``--dask local:N``
starts a LocalCluster of N single-threaded worker processes); every finished run is written at once to
OUT/runs/ (``--resume`` computes only the missing ones). Writes to --out: results.json, REPORT.md,
success_rate.png, settling_times.png, min_eigenvalue_cdf.png, config.yaml, runs/.

    python experiments/robustness_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--dask ADDRESS|local:N] [--resume]
"""

import contextlib
import dataclasses
import functools
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from acpp_drake import cli, models, runs  # noqa: E402
from acpp_drake.config import AcppSetPointGains, dump_config  # noqa: E402
from acpp_drake.metrics import joint_space_summary  # noqa: E402
from acpp_drake.monitors import estimated_min_eigenvalues  # noqa: E402
from acpp_drake.plant_effects import PlantEffects  # noqa: E402
from acpp_drake.validation import positive_scalar, vector  # noqa: E402

PROGRAM = "robustness_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "robustness_lbr4p.yaml"
COMPILABLE = {"idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive"}
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False}
"""Dask settings of a ``--dask local:N`` cluster: no statistical profiler (it samples each task's stack every
10 ms, and on 2 cores that is CPU the runs lose)."""


@dataclass
class RobustnessExperimentConfig(AcppSetPointGains):
    """SI units; the task and gains are the ACPP paper's."""

    draws: int = 100
    seed: int = 0
    duration: float = 25.0
    periods: list[float] = field(default_factory=lambda: [0.001, 0.005, 0.01, 0.025, 0.05])
    inertia_scale_range: list[float] = field(default_factory=lambda: [0.25, 4.0])
    link_scale_spread: float = 0.2
    payload_mass_range: list[float] = field(default_factory=lambda: [0.0, 3.0])
    payload_center_of_mass: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])
    max_position_noise: float = 1.0e-4
    max_velocity_noise: float = 1.0e-3
    effort_limits: bool = True
    controllers: list[str] = field(default_factory=lambda: ["idfl", "pd", "acpp", "acpp_box", "acpp_natural", "adaptive", "slotine_li_gradient", "slotine_li_natural"])
    q0: list[float] = field(default_factory=lambda: [0.0, np.pi / 6, 0.0, -5 * np.pi / 9, 0.0, 0.0, 0.0])
    beta_max: float = 5.0
    parameter_gain: float = 1.0
    max_step: float = 0.02
    compiled: bool = True
    accuracy: float = 1.0e-6
    workers: int = 2
    smoke_duration: float = 3.0
    smoke_draws: int = 2


def extra_arguments(parser) -> None:
    parser.add_argument("--dask", help="a Dask scheduler's address, or local:N for a LocalCluster of N worker processes")
    parser.add_argument("--resume", action="store_true", help="reuse every run already stored in OUT/runs/")


def draw_plants(config) -> list[dict]:
    """The seeded draws: a per-joint reflected-inertia scale, link mass and inertia factors, a payload mass,
    a noise level (a fraction of the maximum noise) and a period."""
    rng = np.random.default_rng(config.seed)
    low, high = np.log(config.inertia_scale_range)
    spread = config.link_scale_spread
    draws = []
    for index in range(config.draws):
        draws.append({
            "draw": index,
            "reflected_inertia_scale": [float(x) for x in np.exp(rng.uniform(low, high, 7))],
            "mass_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "inertia_scale": float(rng.uniform(1 - spread, 1 + spread)),
            "payload_mass": float(rng.uniform(*config.payload_mass_range)),
            "noise_level": float(rng.uniform(0.0, 1.0)),
            "period": float(config.periods[rng.integers(len(config.periods))]),
        })  # fmt: skip
    return draws


def make_run(config, draw: dict, controller: str) -> runs.JointSpaceRun:
    payload = models.Payload(draw["payload_mass"], tuple(config.payload_center_of_mass)) if draw["payload_mass"] > 0 else None
    effects = PlantEffects(
        effort_limits=config.effort_limits,
        position_noise=draw["noise_level"] * config.max_position_noise,
        velocity_noise=draw["noise_level"] * config.max_velocity_noise,
        seed=config.seed * 100_000 + draw["draw"],
    )
    return runs.JointSpaceRun(
        name=f"draw{draw['draw']:04d}_{controller}", controller=controller, q0=tuple(config.q0), q_d=tuple(config.q_d),
        duration=config.duration, period=draw["period"], kp=config.kp, kv=config.kv, alpha=config.alpha,
        adaptation_gain=config.adaptation_gain, beta=config.beta, beta_max=config.beta_max,
        initial_estimate=tuple(config.initial_estimate), reflected_inertia_scale=tuple(draw["reflected_inertia_scale"]),
        true_mass_scale=draw["mass_scale"], true_inertia_scale=draw["inertia_scale"], payload=payload, effects=effects,
        parameter_gain=config.parameter_gain, max_step=config.max_step, accuracy=config.accuracy, compiled=config.compiled and controller in COMPILABLE,
        monitor=False,
    )  # fmt: skip


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        RobustnessExperimentConfig, DEFAULT_CONFIG, "out/robustness_lbr4p", __doc__.splitlines()[0], argv, extra_arguments
    )  # fmt: skip
    if arguments.smoke:
        config.draws = min(config.draws, config.smoke_draws)
    if config.draws < 1:
        raise ValueError(f"draws: must be >= 1, got {config.draws}")
    if not config.periods:
        raise ValueError("periods: needs at least one period")
    for i, period in enumerate(config.periods):
        positive_scalar(period, f"periods[{i}]")
    for name in ("inertia_scale_range", "payload_mass_range"):
        low, high = vector(getattr(config, name), 2, name)
        if not 0 <= low <= high or (name == "inertia_scale_range" and low <= 0):
            raise ValueError(f"{name}: expected [low, high] with 0 < low <= high, got {getattr(config, name)}")
    if not 0 <= config.link_scale_spread < 1:
        raise ValueError(f"link_scale_spread: must be in [0, 1), got {config.link_scale_spread}")
    unknown = [c for c in config.controllers if c not in runs.CONTROLLERS + runs.FULL_PARAMETER_CONTROLLERS]
    if unknown or not config.controllers:
        raise ValueError(f"controllers: expected names among {runs.CONTROLLERS + runs.FULL_PARAMETER_CONTROLLERS}, got {config.controllers}")
    if arguments.dask is not None and not (arguments.dask.startswith("local:") and arguments.dask[6:].isdigit() or ":" in arguments.dask):
        raise ValueError(f"--dask: expected a scheduler address (host:port, tcp://...) or local:N, got {arguments.dask!r}")
    draws = draw_plants(config)
    specs = [make_run(config, draw, controller) for draw in draws for controller in config.controllers]
    with cli.config_keys({"beta": "beta", "initial_estimate": "initial_estimate", "parameter_gain": "parameter_gain"}):
        for spec in specs[: len(config.controllers)]:
            spec.make_controller()
    return config, arguments, draws, specs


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


def wilson(successes: int, total: int) -> list[float]:
    """The 95 % Wilson score interval of a success rate."""
    if total == 0:
        return [0.0, 1.0]
    z, p = 1.959963984540054, successes / total
    centre = (p + z * z / (2 * total)) / (1 + z * z / total)
    half = z * np.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / (1 + z * z / total)
    return [float(max(0.0, centre - half)), float(min(1.0, centre + half))]


def outcome_arrays(q_d, model, logs) -> dict[str, np.ndarray]:
    """What the study keeps of one run, computed where the run ran (``execute_all``'s ``reduce``): NaN
    stands for "none" (no settling, no estimate). The runs have no monitor (:func:`make_run`): the smallest
    eigenvalue of ``M + diag(a_hat)`` (``M`` of the link-only model of ``model``, as the monitor's) comes from
    the logs. Everything it calls is importable by name: a remote Dask worker unpickles it from this script
    (run as ``__main__``) by value (a plant cached in a module global here would not travel)."""
    if "estimate" in logs and "estimated_min_eigenvalue" not in logs:
        plant = models.make_control_plant(model)
        logs = {**logs, "estimated_min_eigenvalue": estimated_min_eigenvalues(plant, logs["q"], logs["estimate"])}
    summary = joint_space_summary(logs, np.asarray(q_d))
    settling, eig = summary["settling_time_1e-3"], summary.get("min_eig_M_plus_estimate")
    return {
        "settling_time": np.array(np.nan if settling is None else settling),
        "final_error": np.array(summary["final_error_norm"]),
        "saturated_samples": np.array(int(logs["saturated_samples"].sum()) if "saturated_samples" in logs else 0),
        "min_estimate": np.array(float(logs["estimate"].min()) if "estimate" in logs else np.nan),
        "min_eig_M_plus_estimate": np.array(np.nan if eig is None else eig),
    }


def run_outcome(kept) -> dict:
    """The per-run record of results.json from :func:`outcome_arrays` (or a failure)."""
    if isinstance(kept, runs.RunFailure):
        return {"success": False, "failed": kept.message, "settling_time": None, "final_error": None,
                "saturated_samples": None, "min_estimate": None, "min_eig_M_plus_estimate": None}  # fmt: skip

    def number(key):
        value = float(kept[key])
        return None if np.isnan(value) else value

    return {
        "success": number("settling_time") is not None,
        "failed": None,
        "settling_time": number("settling_time"),
        "final_error": number("final_error"),
        "saturated_samples": int(kept["saturated_samples"]),
        "min_estimate": number("min_estimate"),
        "min_eig_M_plus_estimate": number("min_eig_M_plus_estimate"),
    }


def execute(prepared) -> None:
    config, arguments, draws, specs = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    os.environ.setdefault("DASK_TEMPORARY_DIRECTORY", str(out / "dask-scratch"))
    store = runs.RunStore(out / "runs")
    print(f"{PROGRAM}: {len(draws)} draws x {len(config.controllers)} controllers = {len(specs)} runs of {config.duration:g} s")
    with executor_for(arguments.dask) as executor:
        kept = runs.execute_all(specs, workers=config.workers, executor=executor, store=store, resume=arguments.resume,
                                record_failures=True, progress=progress_printer(len(specs)),
                                reduce=functools.partial(outcome_arrays, tuple(config.q_d), specs[0].model))  # fmt: skip
    outcomes = {spec.name: run_outcome(kept[spec.name]) for spec in specs}
    results = summarize(config, draws, outcomes, store)
    figures(config, draws, outcomes, results, out)
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results), encoding="utf-8")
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


def summarize(config, draws, outcomes, store) -> dict:
    name = lambda draw, c: f"draw{draw['draw']:04d}_{c}"  # noqa: E731
    per_controller, per_period = {}, {"T": [float(T) for T in config.periods]}
    for controller in config.controllers:
        entries = [outcomes[name(draw, controller)] for draw in draws]
        successes = sum(e["success"] for e in entries)
        times = [e["settling_time"] for e in entries if e["success"]]
        per_controller[controller] = {
            "success_rate": successes / len(entries),
            "success_rate_ci95": wilson(successes, len(entries)),
            "settling_time_median": float(np.median(times)) if times else None,
            "settling_time_p90": float(np.percentile(times, 90)) if times else None,
            "final_error_median": float(np.median(finals)) if (finals := [e["final_error"] for e in entries if e["final_error"] is not None]) else None,
            "failed_runs": sum(e["failed"] is not None for e in entries),
            "runs_saturated": sum((e["saturated_samples"] or 0) > 0 for e in entries),
        }
        rates = []
        for T in config.periods:
            at = [outcomes[name(draw, controller)]["success"] for draw in draws if draw["period"] == T]
            rates.append(float(np.mean(at)) if at else None)
        per_period[controller] = rates
    losses = []
    if {"acpp", "pd"} <= set(config.controllers):
        for draw in draws:
            acpp, pd = outcomes[name(draw, "acpp")], outcomes[name(draw, "pd")]
            if not acpp["success"] or (pd["success"] and acpp["settling_time"] > pd["settling_time"]):
                losses.append({**draw, "acpp": acpp, "pd": pd})
    return {
        "study": {"draws": len(draws), "computed": len(store.computed), "reused": len(store.reused),
                  "failed": sum(e["failed"] is not None for e in outcomes.values())},  # fmt: skip
        "per_controller": per_controller,
        "per_period": per_period,
        "acpp_fails_or_loses_to_pd": losses,
        "runs": outcomes,
    }


def figures(config, draws, outcomes, results, out: Path) -> None:
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for controller in config.controllers:
        rates = results["per_period"][controller]
        axis.plot([T for T, r in zip(config.periods, rates) if r is not None], [r for r in rates if r is not None], marker="o", label=controller)
    axis.set(xscale="log", xlabel="sampling period T [s]", ylabel="success rate (settles to 1e-3 rad)", ylim=(-0.05, 1.05),
             title=f"{len(draws)} draws of the true plant, effort limits {'on' if config.effort_limits else 'off'}")  # fmt: skip
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "success_rate.png", dpi=110)
    plt.close(figure)

    figure, axis = plt.subplots(figsize=(8, 4.5))
    data = [[outcomes[f"draw{d['draw']:04d}_{c}"]["settling_time"] for d in draws if outcomes[f"draw{d['draw']:04d}_{c}"]["success"]] for c in config.controllers]
    positions = [i for i, values in enumerate(data) if len(values) > 1]
    if positions:
        axis.violinplot([data[i] for i in positions], positions=positions, showmedians=True)
    axis.set_xticks(range(len(config.controllers)), config.controllers, rotation=30, ha="right")
    axis.set(ylabel="settling time to 1e-3 rad [s] (successful runs)", title="Settling-time distributions")
    axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(out / "settling_times.png", dpi=110)
    plt.close(figure)

    figure, axis = plt.subplots(figsize=(8, 4.5))
    for controller in config.controllers:
        values = sorted(e for d in draws if (e := outcomes[f"draw{d['draw']:04d}_{controller}"]["min_eig_M_plus_estimate"]) is not None)
        if values:
            axis.step(values, np.arange(1, len(values) + 1) / len(values), where="post", label=controller)
    axis.axvline(0.0, color="k", linewidth=0.8)
    axis.set_xscale("symlog", linthresh=1e-3)
    left = -1.0  # values below are numerically meaningless blow-ups; counted in the title
    outside = sum(
        1 for c in config.controllers for d in draws
        if (e := outcomes[f"draw{d['draw']:04d}_{c}"]["min_eig_M_plus_estimate"]) is not None and e < left
    )  # fmt: skip
    axis.set_xlim(left, 1.0)
    axis.set(xlabel="min over the run of lambda_min(M(q) + diag(a_hat)) [kg m^2] (symlog)", ylabel="fraction of draws",
             title=f"Definiteness of the estimated mass matrix ({outside} run(s) below {left:g}, off the left edge)")  # fmt: skip
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "min_eigenvalue_cdf.png", dpi=110)
    plt.close(figure)


def report(config, results) -> str:
    rows = [
        f"| {c} | {e['success_rate']:.2f} [{e['success_rate_ci95'][0]:.2f}, {e['success_rate_ci95'][1]:.2f}] | "
        f"{_g(e['settling_time_median'])} | {_g(e['settling_time_p90'])} | {_g(e['final_error_median'])} | {e['failed_runs']} | {e['runs_saturated']} |"
        for c, e in results["per_controller"].items()
    ]
    periods = " | ".join(f"T = {T:g}" for T in config.periods)
    period_rows = [f"| {c} | " + " | ".join(_g(r) for r in results["per_period"][c]) + " |" for c in config.controllers]
    losses = results["acpp_fails_or_loses_to_pd"]
    loss_rows = [
        f"| {d['draw']} | {d['period']:g} | {', '.join(f'{x:.2f}' for x in d['reflected_inertia_scale'])} | {d['payload_mass']:.2f} | "
        f"{'fails' if not d['acpp']['success'] else _g(d['acpp']['settling_time'])} | {'fails' if not d['pd']['success'] else _g(d['pd']['settling_time'])} |"
        for d in losses
    ]
    study = results["study"]
    return "\n".join([
        "# Robustness of the joint-space laws on the LBR4+ (generated by experiments/robustness_lbr4p.py)",
        "",
        f"{study['draws']} draws (seed {config.seed}): reflected inertia x[{config.inertia_scale_range[0]:g}, {config.inertia_scale_range[1]:g}] "
        f"log-uniform per joint, link masses and inertias x[{1 - config.link_scale_spread:g}, {1 + config.link_scale_spread:g}] (one factor each "
        f"per draw), payload {config.payload_mass_range[0]:g}-{config.payload_mass_range[1]:g} kg on link 7, noise up to "
        f"{config.max_position_noise:g} rad / {config.max_velocity_noise:g} rad/s, T in {list(config.periods)} s, effort limits "
        f"{'on' if config.effort_limits else 'off'}, {config.duration:g} s of the ACPP paper's set-point task. Runs computed "
        f"{study['computed']}, reused {study['reused']}, failed (diverged or raised) {study['failed']}.",
        "",
        "| controller | success rate [95 % CI] | settling median [s] | settling p90 [s] | final error median [rad] | failed runs | runs that saturated |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        f"| success rate | {periods} |",
        "|---|" + "---|" * len(config.periods),
        *period_rows,
        "",
        f"Draws where ACPP fails or settles later than PD: {len(losses)} of {study['draws']}.",
        "",
        *(["| draw | T [s] | inertia scales | payload [kg] | ACPP settles [s] | PD settles [s] |", "|---|---|---|---|---|---|", *loss_rows, ""] if loss_rows else []),
    ])


def _g(value) -> str:
    return "–" if value is None else f"{value:.3g}"


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
