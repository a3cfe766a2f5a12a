"""An unknown payload on the KUKA LBR4+: physically consistent adaptation of every inertial parameter.

True plant: the LBR4+ links + reflected rotor inertia + a rigid payload welded to link 7 (default 3 kg, its
centre of mass 0.08 m off the flange axis). Every controller's model: the links only. The desired motion is
a persistently exciting sum of sinusoids per joint inside the joint limits, T = 5 ms. Runs: IDFL, PD +
C qdot + g, ACPP (rotor inertias only), Slotine-Li with every body + rotors by the gradient rule and by the
natural (log-det) rule, the natural rule on link 7 (which carries the payload) + rotors, and both
full-parameter rules again with ``high_gain_factor`` times the gain, the natural one also with the wider
step limit ``wide_max_step`` (to show what the trust region of the exponential step does).

Writes to --out: results.json, REPORT.md, fig1_tracking_error.png, fig2_payload_mass.png,
fig3_pseudo_inertia_eigenvalues.png, fig4_min_eig_M_hat.png, config.yaml, logs/*.npz and, with --meshcat,
replay_<run>.html for the natural link-7 run and PD.

On an arm of your own (``model``), "link 7" stands for the payload's body, the arm's last body with a mass
(:func:`acpp_drake.arms.plants.payload_body`; the run and result names keep ``link7``), and ``center``
defaults to the working posture of :mod:`acpp_drake.arms.setups`.

    python experiments/payload_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from acpp_drake import adaptation, arms, cli, studies
from acpp_drake.arms import setups
from acpp_drake.config import dump_config
from acpp_drake.reports import payload as payload_report
from acpp_drake.trajectories import SinusoidalJointTrajectory
from acpp_drake.validation import positive_scalar, vector

PROGRAM = "payload_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "payload_lbr4p.yaml"
# Name -> (controller, bodies, gain key, high gain?, wide natural step?); the slow full-parameter runs go to
# the workers first.
RUNS = {
    "natural_all": ("slotine_li_natural", "all", "natural_gain", False, False),
    "gradient_all": ("slotine_li_gradient", "all", "gradient_gain", False, False),
    "natural_link7": ("slotine_li_natural", "payload_body", "natural_gain", False, False),
    "natural_all_high_gain": ("slotine_li_natural", "all", "natural_gain", True, False),
    "natural_all_high_gain_wide_step": ("slotine_li_natural", "all", "natural_gain", True, True),
    "gradient_all_high_gain": ("slotine_li_gradient", "all", "gradient_gain", True, False),
    "acpp": ("acpp", None, None, False, False),
    "pd": ("pd", None, None, False, False),
    "idfl": ("idfl", None, None, False, False),
}
REPLAYS = ("natural_link7", "pd")
METRICS = (
    "rms_joint_error_last_20s",
    "max_joint_error_last_20s",
    "max_abs_torque",
    "samples_physically_inconsistent",
    "limited_steps",
    "payload_mass_estimate_final",
    "payload_mass_estimate_range_after_20s",
    "min_eig_M_hat",
    "samples_M_hat_not_positive_definite",
)


@dataclass
class PayloadExperimentConfig:
    """SI units; the joint trajectory is ``center + sum_k A_j sin(w_jk t + p_jk)`` with ``w_jk =
    base_frequencies_k (1 + joint_frequency_step j)`` (j = 0..6) and ``A_j = reach_j / K``,
    ``reach_j = min(reach_fraction x distance of center_j to its nearer joint limit, max_reach)``; ``center``
    null: the model's working posture (:mod:`acpp_drake.arms.setups`)."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = ("center",)  # another model: derived unless given
    model: str = "lbr4p"
    center: list[float] | None = None
    base_frequencies: list[float] = field(default_factory=lambda: [0.31, 0.73, 1.19])
    joint_frequency_step: float = 0.11
    reach_fraction: float = 0.8
    max_reach: float = 1.2
    payload_mass: float = 3.0
    payload_center_of_mass: list[float] = field(default_factory=lambda: [0.08, 0.0, 0.04])
    payload_radius: float = 0.05
    kp: float = 100.0
    kv: float = 20.0
    alpha: float = 2.0
    period: float = 0.005
    duration: float = 120.0
    initial_rotor_inertia: float = 0.5
    rotor_gain: float = 0.15
    acpp_beta: float = 0.015
    gradient_gain: float = 0.5
    natural_gain: float = 1.0
    high_gain_factor: float = 10.0
    max_step: float = 0.02
    wide_max_step: float = 0.2
    backend: str = "auto"  # the full-parameter laws' regressor: auto | drake | numba (acpp_drake.adaptation)
    accuracy: float = 1e-8
    workers: int = 2
    smoke_duration: float = 5.0
    saved_log_stride: int = 4


def trajectory(config: PayloadExperimentConfig) -> dict:
    """The sinusoids' amplitudes, frequencies, phases, the start ``[q0; v0]`` on the trajectory, and its reach."""
    plant = arms.make_control_plant(config.model)
    n = plant.num_positions()
    if config.center is None:
        config.center = [float(x) for x in setups.working_posture(plant)]
    center = vector(config.center, n, "center")
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    margin = np.minimum(upper - center, center - lower)
    if np.any(margin <= 0):
        raise ValueError(f"center: every joint must lie strictly inside its limits, got {center.tolist()}")
    base = vector(config.base_frequencies, len(config.base_frequencies), "base_frequencies")
    if base.size == 0 or np.any(base <= 0):
        raise ValueError(f"base_frequencies: expected positive frequencies, got {base.tolist()}")
    K = base.size
    reach = np.minimum(
        positive_scalar(config.reach_fraction, "reach_fraction") * margin,
        positive_scalar(config.max_reach, "max_reach"),
    )
    if config.reach_fraction >= 1.0:
        raise ValueError(f"reach_fraction: must be < 1 to stay inside the joint limits, got {config.reach_fraction}")
    amplitudes = np.outer(reach / K, np.ones(K))
    frequencies = np.outer(1.0 + config.joint_frequency_step * np.arange(n), base)
    if np.any(frequencies <= 0):
        raise ValueError(f"joint_frequency_step: makes a frequency <= 0, got {config.joint_frequency_step}")
    phases = np.array([[2 * np.pi * ((0.37 * j + 0.61 * k) % 1.0) for k in range(K)] for j in range(n)])
    q0, v0, _ = desired_at(SinusoidalJointTrajectory(center, amplitudes, frequencies, phases), 0.0)
    return {"amplitudes": amplitudes, "frequencies": frequencies, "phases": phases, "q0": q0, "v0": v0, "reach": reach}


def desired_at(source: SinusoidalJointTrajectory, t: float):
    """``(q_d, qdot_d, qddot_d)`` of the trajectory source at time ``t``."""
    context = source.CreateDefaultContext()
    context.SetTime(t)
    state = source.GetOutputPort("desired_state").Eval(context)
    n = state.size // 2
    return state[:n], state[n:], source.GetOutputPort("desired_acceleration").Eval(context)


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        PayloadExperimentConfig, DEFAULT_CONFIG, "out/payload_lbr4p", __doc__.splitlines()[0], argv
    )
    motion = trajectory(config)
    positive_scalar(config.period, "period")
    if config.duration < 40 * config.period:
        raise ValueError(f"duration: must be at least 40 sampling periods, got {config.duration:g} s")
    if config.saved_log_stride < 1:
        raise ValueError(f"saved_log_stride: must be >= 1, got {config.saved_log_stride}")
    positive_scalar(config.high_gain_factor, "high_gain_factor")
    body = arms.payload_body(arms.make_control_plant(config.model))
    payload = arms.Payload(
        config.payload_mass, tuple(config.payload_center_of_mass), body=body, radius=config.payload_radius
    )
    with cli.config_keys(
        {
            "payload.mass": "payload_mass",
            "payload.center_of_mass": "payload_center_of_mass",
            "payload.radius": "payload_radius",
        }
    ):
        payload.spatial_inertia()
    common = dict(
        q0=tuple(motion["q0"]),
        v0=tuple(motion["v0"]),
        q_d=tuple(config.center),
        duration=config.duration,
        period=config.period,
        kp=config.kp,
        kv=config.kv,
        alpha=config.alpha,
        accuracy=config.accuracy,
        amplitudes=tuple(map(tuple, motion["amplitudes"])),
        frequencies=tuple(motion["frequencies"].ravel()),
        phases=tuple(map(tuple, motion["phases"])),
        payload=payload,
        adaptation_gain=config.rotor_gain,
        initial_estimate=tuple(np.full(len(config.center), config.initial_rotor_inertia)),
        beta=config.acpp_beta,
        model=config.model,
        backend=config.backend,
    )
    keys = {
        "adaptation_gain": "rotor_gain",
        "initial_estimate": "initial_rotor_inertia",
        "initial_rotor_inertia": "initial_rotor_inertia",
        "rotor_gain": "rotor_gain",
        "beta": "acpp_beta",
    }
    specs = []
    for name, (controller, bodies, gain_key, high, wide) in RUNS.items():
        extra = {}
        if bodies is not None:
            gain = getattr(config, gain_key) * (config.high_gain_factor if high else 1.0)
            extra = dict(
                bodies=(body,) if bodies == "payload_body" else bodies,
                parameter_gain=gain,
                max_step=config.wide_max_step if wide else config.max_step,
            )
            keys["parameter_gain"] = gain_key
            keys["max_step"] = "wide_max_step" if wide else "max_step"
        replay = str(arguments.out / f"replay_{name}.html") if arguments.meshcat and name in REPLAYS else None
        spec = studies.JointSpaceRun(name=name, controller=controller, replay_html=replay, **common, **extra)
        with cli.config_keys(keys):
            spec.make_controller()  # every gain is checked before any process starts
        specs.append(spec)
    return config, arguments.out, specs, motion, payload


def mass_identifiability(W, columns, parameter: int) -> dict:
    """:func:`acpp_drake.adaptation.regressor.identifiability` of link 7's mass (its residual under this report's name)."""
    entry = adaptation.identifiability(W, columns, parameter)
    return {
        "columns": entry["columns"],
        "rank": entry["rank"],
        "payload_mass_unidentifiable_residual": entry["residual"],
    }


def run_metrics(config, spec, logs, regressor, nominal, body: str) -> dict:
    t, q = logs["t"], logs["q"]
    n = q.shape[1]
    error = np.linalg.norm(q - logs["desired_state"][:, :n], axis=1)
    last = t >= config.duration - min(20.0, config.duration / 2)
    entry = {
        "rms_joint_error_last_20s": float(np.sqrt(np.mean(error[last] ** 2))),
        "max_joint_error_last_20s": float(error[last].max()),
        "max_abs_torque": [float(x) for x in np.abs(logs["torque"]).max(axis=0)],
    }
    samples = len(t)
    pi = np.tile(nominal, (samples, 1))
    columns = None
    if "inertial_parameter_estimate" in logs:
        controller = spec.make_controller()
        names = regressor.body_names()
        columns = np.array([10 * names.index(b) + k for b in controller.adapted_bodies for k in range(10)])
        estimates = logs["inertial_parameter_estimate"]
        pi[:, columns] = estimates
        smallest = np.linalg.eigvalsh(adaptation.pseudo_inertias(estimates.reshape(-1, 10)))[:, 0].reshape(samples, -1)
        logs["smallest_pseudo_inertia_eigenvalue"] = smallest
        entry["samples_physically_inconsistent"] = int(np.count_nonzero(smallest.min(axis=1) <= 0.0))
        entry["limited_steps"] = int(logs["limited_steps"][-1])
        entry["payload_mass_estimate_final"] = None
        entry["payload_mass_estimate_range_after_20s"] = None
        if body in controller.adapted_bodies:
            mass = estimates[:, list(controller.adapted_bodies).index(body) * 10] - nominal[10 * names.index(body)]
            entry["payload_mass_estimate_final"] = float(mass[-1])
            entry["payload_mass_estimate_range_after_20s"] = (
                [float(mass[t >= 20.0].min()), float(mass[t >= 20.0].max())] if t[-1] >= 20.0 else None
            )
        entry["estimated_mass_change_per_body_final"] = {
            body: float(estimates[-1, 10 * i] - nominal[names.index(body) * 10])
            for i, body in enumerate(controller.adapted_bodies)
        }
    else:
        entry["samples_physically_inconsistent"] = None
        entry["limited_steps"] = None
        entry["payload_mass_estimate_final"] = None
    rotors = logs["estimate"] if "estimate" in logs else np.zeros((samples, n))
    if "estimate" in logs:
        entry["rotor_inertia_estimate_final"] = [float(x) for x in rotors[-1]]
    minimum = np.empty(samples)
    for k in range(samples):
        minimum[k] = np.linalg.eigvalsh(regressor.mass_matrix(q[k], pi[k]) + np.diag(rotors[k]))[0]
    logs["min_eig_M_hat"] = minimum
    entry["min_eig_M_hat"] = float(minimum.min())
    entry["samples_M_hat_not_positive_definite"] = int(np.count_nonzero(minimum <= 0.0))
    return entry


def execute(prepared) -> None:
    config, out, specs, motion, payload = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    print(
        f"{PROGRAM}: {len(specs)} runs of {config.duration:g} s at T = {config.period:g} s on {config.workers} processes"
    )
    logs = studies.execute_all(specs, workers=config.workers, record_failures=True)
    regressor = adaptation.InertialRegressor(arms.make_control_plant(config.model))
    nominal = regressor.parameters()
    payload_parameters = adaptation.parameters_from_spatial_inertia(payload.spatial_inertia())
    source = SinusoidalJointTrajectory(
        np.array(config.center), motion["amplitudes"], motion["frequencies"], motion["phases"]
    )
    W = adaptation.stacked_regressor(
        regressor, [desired_at(source, t) for t in np.arange(0.0, config.duration, 0.25)]
    )  # every 0.25 s
    b, columns = 10 * regressor.body_names().index(payload.body), regressor.num_parameters
    link7 = np.concatenate([np.arange(b, b + 10), np.arange(columns, W.shape[1])])
    results = {
        "payload": {
            "mass": float(payload.mass),
            "body": payload.body,
            "body_index": b // 10,
            "center_of_mass_in_link7": [float(x) for x in payload.center_of_mass],
            "link7_nominal_mass": float(nominal[b]),
            "true_link7_parameters": [float(x) for x in nominal[b : b + 10] + payload_parameters],
        },
        "trajectory": {
            "center": [float(x) for x in config.center],
            "reach": [float(x) for x in motion["reach"]],
            "frequencies": [[float(x) for x in row] for row in motion["frequencies"]],
        },
        "identifiability": {
            "all_bodies_and_rotors": mass_identifiability(W, np.arange(W.shape[1]), b),
            "link7_and_rotors": mass_identifiability(W, link7, 0),
            "regressor_samples": int(W.shape[0] // len(config.center)),
        },
        "runs": {},
    }
    by_name = {spec.name: spec for spec in specs}
    for name in RUNS:
        if isinstance(logs[name], studies.RunFailure):
            results["runs"][name] = dict.fromkeys(METRICS) | {"failed": logs[name].message}
        else:
            results["runs"][name] = run_metrics(config, by_name[name], logs[name], regressor, nominal, payload.body) | {
                "failed": None
            }
    logs = {name: run_logs for name, run_logs in logs.items() if not isinstance(run_logs, studies.RunFailure)}
    saved = {
        name: {key: value[:: config.saved_log_stride] for key, value in run_logs.items()}
        for name, run_logs in logs.items()
    }
    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in saved.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    payload_report.figures(saved, results, config, out, list(RUNS))
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(payload_report.report(config, results), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
