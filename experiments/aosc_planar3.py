"""Adaptive operational-space control (Tee & Yan) of the planar 3-link arm, with baselines.

Runs the paper's section IV set-up (the circle x_d(t), the null-space torque tau_n(t), the gains and
initial conditions, 100 s) with the adaptive law, and three baselines: Khatib's operational-space law with
the exact model, with a non-uniformly wrong model (masses x1.5, inertias x0.5), and the adaptive law with
adaptation frozen at its initial estimates. Every number in results.json comes from logs at every
``log_period`` (default: every control sample); the figures and logs/*.npz keep every
``saved_log_stride``-th sample. Writes to --out: results.json, REPORT.md, fig*.png, config.yaml,
logs/*.npz and, with --meshcat, replay_<run>.html.

    python experiments/aosc_planar3.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from acpp_drake import arms, cli, studies
from acpp_drake.adaptation.operational_space import OperationalSpaceRegressors
from acpp_drake.adaptation.robust_regressor import num_robust_parameters
from acpp_drake.arms import setups
from acpp_drake.config import dump_config
from acpp_drake.reports import aosc_paper
from acpp_drake.validation import positive_scalar, vector

PROGRAM = "aosc_planar3.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "aosc_planar3.yaml"
# Also the order the runs are handed to the workers: the adaptive law costs ~1.5x Khatib's per step, so
# its two runs go first (longest first keeps both workers busy until the end).
RUNS = ("aosc", "aosc_frozen", "osc_exact", "osc_wrong")
# Library parameters whose config key has another name (the others share the name).
CONFIG_KEYS = {
    "mass_scale": "wrong_mass_scale",  # make_control_plant's names, in its messages
    "inertia_scale": "wrong_inertia_scale",
    "amplitudes": "nullspace_amplitudes",
    "angular_frequencies": "nullspace_frequency",
    "phases": "nullspace_phases",
}


@dataclass
class AoscExperimentConfig:
    """The paper's section IV set-up (SI units); the arm-specific keys null: derived from ``model``
    (:mod:`acpp_drake.arms.setups`: the tip of the longest chain, ``n - 1`` task rows, the working posture, a
    circle through the tip there, a null-space torque of 1e-3 x the effort limits; ``phi_d_hat(0)`` half the
    model's ``phi_d``, its box's bound a hundredth of that, the denominator's tolerance 1e-4 x the model's ``d``
    at ``q0``: the law's numbers scale with the arm, ``d`` like ``det(M)`` and ``det(J J^T)``)."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = (
        "frame",
        "task_rows",
        "q0",
        "center",
        "radius",
        "circle_axes",
        "nullspace_amplitudes",
        "nullspace_phases",
        "initial_phi_d",
        "phi_d_min",
        "denominator_tolerance",
    )  # another model: derived unless given
    model: str = "planar3"
    frame: str | None = None
    task_rows: list[int] | None = None
    q0: list[float] | None = None
    kz: float = 2.0
    knu: float = 4.0
    gamma: float = 0.5
    gamma_d: float = 0.1
    gamma_n: float = 0.8
    epsilon: float = 1.6
    initial_beta: float = 0.01
    initial_phi_d: list[float] | None = None
    initial_phi_n: float = 0.0
    phi_d_min: list[float] | None = None
    denominator_tolerance: float | None = None
    period: float = 0.001
    log_period: float = 0.001
    saved_log_stride: int = 10
    duration: float = 100.0
    center: list[float] | None = None
    radius: float | None = None
    circle_axes: list[list[float]] | None = None
    angular_frequency: float = 0.25
    nullspace_amplitudes: list[float] | None = None
    nullspace_frequency: float = 1.0
    nullspace_phases: list[float] | None = None
    wrong_mass_scale: float = 1.5
    wrong_inertia_scale: float = 0.5
    accuracy: float = 1e-8
    workers: int = 2
    smoke_duration: float = 3.0


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        AoscExperimentConfig, DEFAULT_CONFIG, "out/aosc_planar3", __doc__.splitlines()[0], argv
    )
    derive(config)
    n = len(config.q0)
    vector(config.q0, n, "q0")
    vector(config.center, len(config.task_rows), "center")
    vector(config.nullspace_amplitudes, n, "nullspace_amplitudes")
    vector(config.nullspace_phases, n, "nullspace_phases")
    if config.saved_log_stride < 1:
        raise ValueError(f"saved_log_stride: must be >= 1, got {config.saved_log_stride}")
    if config.duration < 10 * config.period or config.duration < 10 * config.log_period:
        raise ValueError(f"duration: must be at least 10 control and logging periods, got {config.duration:g} s")
    steps = config.log_period / positive_scalar(config.period, "period")
    if positive_scalar(config.log_period, "log_period") < config.period or abs(steps - round(steps)) > 1e-9:
        raise ValueError(
            f"log_period: must be a whole number of periods ({config.period:g} s), got {config.log_period:g}"
        )
    out = arguments.out
    common = dict(
        q0=tuple(config.q0),
        duration=config.duration,
        period=config.period,
        kz=config.kz,
        knu=config.knu,
        gamma=config.gamma,
        gamma_d=config.gamma_d,
        gamma_n=config.gamma_n,
        epsilon=config.epsilon,
        initial_beta=config.initial_beta,
        initial_phi_d=tuple(config.initial_phi_d),
        initial_phi_n=config.initial_phi_n,
        phi_d_min=tuple(config.phi_d_min),
        denominator_tolerance=config.denominator_tolerance,
        center=tuple(config.center),
        radius=config.radius,
        angular_frequency=config.angular_frequency,
        nullspace_amplitudes=tuple(config.nullspace_amplitudes),
        nullspace_frequency=config.nullspace_frequency,
        nullspace_phases=tuple(config.nullspace_phases),
        log_period=config.log_period,
        accuracy=config.accuracy,
        model=config.model,
        frame=config.frame,
        task_rows=tuple(config.task_rows),
        axes=None if config.circle_axes is None else tuple(map(tuple, config.circle_axes)),
    )
    kinds = {
        "aosc": dict(controller="aosc"),
        "osc_exact": dict(controller="osc"),
        "osc_wrong": dict(
            controller="osc", model_mass_scale=config.wrong_mass_scale, model_inertia_scale=config.wrong_inertia_scale
        ),
        "aosc_frozen": dict(controller="aosc_frozen"),
    }
    specs = []
    for name in RUNS:
        replay = str(out / f"replay_{name}.html") if arguments.meshcat else None
        spec = studies.OperationalSpaceRun(name=name, replay_html=replay, **kinds[name], **common)
        with cli.config_keys(CONFIG_KEYS):
            spec.make_controller()  # every gain and source parameter is checked before any process starts
            spec.make_sources()
        specs.append(spec)
    return config, out, specs


def derive(config) -> None:
    """Fills the null arm-specific keys of ``config`` from its model (:mod:`acpp_drake.arms.setups`)."""
    plant = arms.make_control_plant(config.model)
    n = plant.num_velocities()
    config.frame = setups.tip_body(plant) if config.frame is None else config.frame
    if config.q0 is None:
        config.q0 = [float(x) for x in setups.working_posture(plant)]
    vector(config.q0, n, "q0")
    if config.task_rows is None:
        config.task_rows = list(setups.task_rows(plant, config.frame, config.q0, most=n - 1))
    config.center, config.radius, config.circle_axes = setups.complete_circle(
        plant, config.frame, config.task_rows, config.q0, config.center, config.radius, config.circle_axes
    )
    regressors = OperationalSpaceRegressors(plant, config.frame, tuple(config.task_rows))
    regressors.set_state(np.array(config.q0), np.zeros(n))
    if config.initial_phi_d is None:
        config.initial_phi_d = [float(x) for x in 0.5 * regressors.pi_true]
    if config.phi_d_min is None:
        config.phi_d_min = [float(x) for x in 0.01 * np.asarray(config.initial_phi_d)]
    if config.denominator_tolerance is None:
        config.denominator_tolerance = float(1e-4 * regressors.psi_d() @ regressors.pi_true)
    torque = setups.nullspace_torque(config.model)
    config.nullspace_amplitudes = (
        list(torque["amplitudes"]) if config.nullspace_amplitudes is None else config.nullspace_amplitudes
    )
    config.nullspace_phases = list(torque["phases"]) if config.nullspace_phases is None else config.nullspace_phases


def window_metrics(t, z_norm, z, start: float, duration: float) -> dict:
    after = t >= start
    last = t >= duration - min(10.0, duration / 2)
    windows = [float(z_norm[(t >= a) & (t < a + 10.0)].max()) for a in np.arange(0.0, duration - 1e-9, 10.0)]
    return {
        "window_start_s": float(start),
        "max_abs_z_after_20s": [float(v) for v in np.abs(z[after]).max(axis=0)],
        "rms_z_after_20s": float(np.sqrt(np.mean(z_norm[after] ** 2))),
        "max_norm_z_last_10s": float(z_norm[last].max()),
        "max_norm_z_per_10s_window": windows,
    }


def execute(prepared) -> None:
    config, out, specs = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    print(
        f"{PROGRAM}: {len(specs)} runs of {config.duration:g} s at T = {config.period:g} s on {config.workers} processes"
    )
    logs = studies.execute_all(specs, workers=config.workers, record_failures=True)
    failed = {name: run.message for name, run in logs.items() if isinstance(run, studies.RunFailure)}
    if set(failed) & {"osc_exact", "osc_wrong"} or (config.model == "planar3" and failed):
        raise RuntimeError("; ".join(f"run {name} failed: {message}" for name, message in failed.items()))
    logs = {name: run for name, run in logs.items() if name not in failed}  # off the paper's arm a law may diverge
    m = len(config.task_rows)
    window_start = min(20.0, config.duration / 2)
    slices = specs[RUNS.index("aosc")].make_controller().estimate_slices
    regressors = OperationalSpaceRegressors(arms.make_true_plant(config.model), config.frame, tuple(config.task_rows))
    results = {
        "model": {
            "parameter_names": list(regressors.parameter_names),
            "true_parameters": [float(p) for p in regressors.pi_true],
            "robust_regressor_columns": num_robust_parameters(len(config.q0), m),
        },
        "runs": {},
    }
    saved = {
        name: {key: value[:: config.saved_log_stride] for key, value in run_logs.items()}
        for name, run_logs in logs.items()
    }
    for name in RUNS:
        if name in failed:
            results["runs"][name] = {"diverged": failed[name]}
            continue
        run_logs = logs[name]
        t, z = run_logs["t"], run_logs["task_error"][:, :m]
        z_norm = np.linalg.norm(z, axis=1)
        entry = window_metrics(t, z_norm, z, window_start, config.duration)
        entry["max_abs_torque"] = [float(v) for v in np.abs(run_logs["torque"]).max(axis=0)]
        entry["max_abs_joint_velocity"] = [float(v) for v in np.abs(run_logs["v"]).max(axis=0)]
        if "parameter_estimates" in run_logs:
            estimates = run_logs["parameter_estimates"]
            entry["estimate_norms_final"] = {
                key: float(np.linalg.norm(estimates[-1, slices[key]])) for key in ("phi_d_hat", "phi_n_hat")
            }
            entry["beta_hat_final"] = float(estimates[-1, slices["beta_hat"]][0])
            entry["phi_d_hat_final"] = [float(v) for v in estimates[-1, slices["phi_d_hat"]]]
            entry["phi_n_hat_final"] = [float(v) for v in estimates[-1, slices["phi_n_hat"]]]
            d_hat = run_logs["denominator_estimate"]  # every sample's d_hat, as the torque used it
            entry["min_psi_d_phi_d_hat"] = float(d_hat.min())
            entry["samples_psi_d_phi_d_hat_not_positive"] = int(np.count_nonzero(d_hat <= 0.0))
            d_true = []
            for q, v in zip(saved[name]["q"], saved[name]["v"]):
                regressors.set_state(q, v)
                d_true.append(regressors.psi_d() @ regressors.pi_true)
            saved[name]["d_true"] = np.array(d_true)
            regressors.set_state(run_logs["q"][-1], run_logs["v"][-1])
            entry["d_hat_over_d_final"] = float(d_hat[-1] / (regressors.psi_d() @ regressors.pi_true))
            entry["d_true_range_saved_samples"] = [float(min(d_true)), float(max(d_true))]
            entry["note"] = (
                "samples_psi_d_phi_d_hat_not_positive is 0 by construction: the controller stops with an "
                "error when d_hat < denominator_tolerance (1e-3); min_psi_d_phi_d_hat is the informative number"
            )
        else:
            entry["estimate_norms_final"] = None
            entry["beta_hat_final"] = None
        results["runs"][name] = entry

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in saved.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    if "aosc" in saved:
        adaptive = saved["aosc"]
        aosc_paper.task_errors(adaptive, m, out / "fig1_task_errors.png")
        aosc_paper.estimate_norms(adaptive, slices, out / "fig2_estimate_norms.png")
        aosc_paper.joint_signals(adaptive, "v", "joint velocity qdot [rad/s]", out / "fig3_joint_velocities.png")
        aosc_paper.joint_signals(adaptive, "torque", "joint torque tau [N m]", out / "fig4_joint_torques.png")
        aosc_paper.denominator(
            adaptive["t"], adaptive["denominator_estimate"], adaptive["d_true"], out / "fig5_d_hat.png"
        )
    aosc_paper.task_error_comparison(saved, m, out / "comparison_task_error.png")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(aosc_paper.report(config, results), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
