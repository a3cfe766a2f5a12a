"""Task-space adaptive control that converges: Slotine-Li with a task-space reference on a circle.

One circle per run of the program (config keys ``circle_*``); ``model: planar3`` (default: the AOSC paper's
horizontal 3-link arm and circle), ``model: lbr4p`` (the LBR4+ tracking a 3-D circle with the position of
link 7's origin) or your own arm (a file or a YAML arm spec: the tip of its longest chain tracks a circle
through its position at the working posture, every body with a mass adapted, :mod:`acpp_drake.arms.setups`). Every controller starts from the same wrong model (masses and inertias x
``wrong_mass_scale``, ``wrong_inertia_scale``) and from a posture whose task point is ``start_offset`` off the
circle (radially outwards from ``x_d(0)``), with the true plant's actuators saturated at the model file's
efforts. Runs: ``slotine_li_natural`` / ``_gradient`` (every link's 10 parameters by the natural or the
gradient rule), ``slotine_li_frozen`` (the same law, adaptation off), ``slotine_li_exact`` (the same law,
true parameters, no adaptation: the floor), ``task_space_acpp`` (rotor inertias only, ACPP projection),
``tee_yan`` (planar arm only: it needs ``n = m + 1``), ``khatib_exact``, ``khatib_wrong``.

Writes to --out: results.json, REPORT.md, fig1_task_error.png, fig2_nullspace_motion.png,
fig3_estimates.png, config.yaml, logs/*.npz and, with --meshcat, replay_slotine_li_natural.html.

    python experiments/task_space_planar3.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from acpp_drake import arms, cli, studies
from acpp_drake.adaptation.parameters import pseudo_inertias
from acpp_drake.adaptation.regressor import InertialRegressor
from acpp_drake.adaptation.task_kinematics import TaskKinematics, posture_reaching
from acpp_drake.arms import setups
from acpp_drake.config import dump_config
from acpp_drake.reports import task_space as task_space_report
from acpp_drake.trajectories import CircleTaskTrajectory
from acpp_drake.validation import positive_scalar, vector

PROGRAM = "task_space_planar3.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "task_space_planar3.yaml"
# The slow full-parameter runs go to the workers first.
RUNS = (
    "slotine_li_natural",
    "slotine_li_gradient",
    "slotine_li_frozen",
    "slotine_li_exact",
    "task_space_acpp",
    "tee_yan",
    "khatib_exact",
    "khatib_wrong",
)
ADAPTIVE = task_space_report.ADAPTIVE
ARMS = {
    "planar3": dict(
        frame="planar3_tip", task_rows=(0, 1), bodies=("planar3_link_1", "planar3_link_2", "planar3_link_3")
    ),
    "lbr4p": dict(frame="lbr4p_link_7", task_rows=(0, 1, 2), bodies=tuple(f"lbr4p_link_{i}" for i in range(1, 8))),
}


LBR4P_GAINS = {"natural_gain": 10.0, "gradient_gain": 100.0}  # configs/task_space_lbr4p.yaml's


def arm_setup(model: str) -> dict:
    """``frame``, ``task_rows`` and adapted ``bodies`` of a shipped arm, or derived for another
    (:mod:`acpp_drake.arms.setups`: the tip of the longest chain, its moving world rows, every body with a mass)."""
    if model in ARMS:
        return ARMS[model]
    plant = arms.make_control_plant(model)
    frame = setups.tip_body(plant)
    bodies = tuple(
        name for name in InertialRegressor(plant).body_names() if plant.GetBodyByName(name).default_mass() > 0
    )
    return dict(frame=frame, task_rows=setups.task_rows(plant, frame), bodies=bodies)


@dataclass
class TaskSpaceExperimentConfig:
    """SI units. The arm-specific keys null: derived from ``model`` (:mod:`acpp_drake.arms.setups`: the circle
    through the tip at the working posture, the seed that posture, the joint ranges for the centring, and the
    LBR4+ config's gains, for arms of a few kilograms per link)."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = (
        "circle_center",
        "circle_radius",
        "circle_axes",
        "q_seed",
        "joint_limits_lower",
        "joint_limits_upper",
        "natural_gain",
        "gradient_gain",
    )  # another model: derived unless given
    model: str = "planar3"
    circle_center: list[float] | None = None
    circle_radius: float | None = None
    circle_angular_frequency: float = 0.25
    circle_axes: list[list[float]] | None = None
    duration: float = 100.0
    period: float = 0.001
    q_seed: list[float] | None = None
    start_offset: float = 0.05
    wrong_mass_scale: float = 0.5
    wrong_inertia_scale: float = 0.5
    task_gain: float = 10.0
    kd: float = 50.0
    natural_gain: float | None = None
    gradient_gain: float | None = None
    max_step: float = 0.2
    adaptation_start: float = 3.0
    rotor_gain: float = 0.15
    rotor_beta: float = 0.01
    nullspace_gain: float = 0.5
    joint_limits_lower: list[float] | None = None
    joint_limits_upper: list[float] | None = None
    khatib_kz: float = 10.0
    khatib_knu: float = 10.0
    tee_yan_kz: float = 20.0
    tee_yan_knu: float = 70.0
    tee_yan_gamma: float = 0.5
    tee_yan_gamma_d: float = 0.1
    tee_yan_gamma_n: float = 0.8
    tee_yan_epsilon: float = 14.0
    tee_yan_initial_beta: float = 0.01
    tee_yan_initial_phi_d: float = 0.5
    tee_yan_phi_d_min: float = 0.01
    effort_limits: bool = True
    log_period: float = 0.001
    saved_log_stride: int = 10
    backend: str = "auto"  # the Slotine-Li laws' regressor: auto | drake | numba (acpp_drake.adaptation)
    accuracy: float = 1.0e-8
    workers: int = 2
    smoke_duration: float = 6.0


def start_posture(plant, arm: dict, config, trajectory: CircleTaskTrajectory) -> np.ndarray:
    """The posture nearest ``q_seed`` (:func:`acpp_drake.adaptation.task_kinematics.posture_reaching`) whose task point is
    ``start_offset`` outwards of ``x_d(0)``; ``arm`` is :func:`arm_setup`'s."""
    kinematics = TaskKinematics(plant, arm["frame"], arm["task_rows"])
    x_d0 = trajectory.GetOutputPort("desired_task_trajectory").Eval(trajectory.CreateDefaultContext())[
        : kinematics.num_task
    ]
    outwards = x_d0 - np.asarray(config.circle_center, dtype=float)
    target = x_d0 + config.start_offset * outwards / np.linalg.norm(outwards)
    try:
        return posture_reaching(kinematics, target, config.q_seed)
    except ValueError:
        raise ValueError(
            f"q_seed: no posture reaches {target.tolist()} (start_offset {config.start_offset:g} m off the circle) from this seed"
        ) from None


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        TaskSpaceExperimentConfig, DEFAULT_CONFIG, "out/task_space_planar3", __doc__.splitlines()[0], argv
    )
    arm = arm_setup(config.model)
    m = len(arm["task_rows"])
    plant = arms.make_control_plant(config.model)
    n = plant.num_velocities()
    if config.q_seed is None:
        config.q_seed = [float(x) for x in setups.working_posture(plant)]
    vector(config.q_seed, n, "q_seed")
    config.circle_center, config.circle_radius, config.circle_axes = setups.complete_circle(
        plant,
        arm["frame"],
        arm["task_rows"],
        config.q_seed,
        config.circle_center,
        config.circle_radius,
        config.circle_axes,
        keys=("circle_center", "circle_radius"),
    )
    if (
        config.joint_limits_lower is None
        and config.joint_limits_upper is None
        and not np.all(np.isfinite(plant.GetPositionLowerLimits()))
    ):
        config.joint_limits_lower, config.joint_limits_upper = (
            [float(x) for x in v] for v in setups.joint_ranges(plant)
        )
    config.natural_gain = LBR4P_GAINS["natural_gain"] if config.natural_gain is None else config.natural_gain
    config.gradient_gain = LBR4P_GAINS["gradient_gain"] if config.gradient_gain is None else config.gradient_gain
    vector(config.circle_center, m, "circle_center")
    vector(config.q_seed, n, "q_seed")
    positive_scalar(config.start_offset, "start_offset")
    if config.saved_log_stride < 1:
        raise ValueError(f"saved_log_stride: must be >= 1, got {config.saved_log_stride}")
    if config.duration < 10 * positive_scalar(config.period, "period"):
        raise ValueError(f"duration: must be at least 10 periods, got {config.duration:g} s")
    limits = None
    if (config.joint_limits_lower is None) != (config.joint_limits_upper is None):
        raise ValueError(
            "joint_limits_lower: give both joint_limits_lower and joint_limits_upper, or neither (the model's)"
        )
    if config.joint_limits_lower is not None:
        limits = (
            tuple(vector(config.joint_limits_lower, n, "joint_limits_lower")),
            tuple(vector(config.joint_limits_upper, n, "joint_limits_upper")),
        )
    axes = None if config.circle_axes is None else tuple(tuple(float(c) for c in axis) for axis in config.circle_axes)
    circle = dict(
        center=tuple(config.circle_center),
        radius=config.circle_radius,
        angular_frequency=config.circle_angular_frequency,
        axes=axes,
    )
    with cli.config_keys(
        {
            "center": "circle_center",
            "radius": "circle_radius",
            "angular_frequency": "circle_angular_frequency",
            "axes": "circle_axes",
        }
    ):
        trajectory = CircleTaskTrajectory(circle["center"], circle["radius"], circle["angular_frequency"], axes=axes)
    q0 = tuple(float(v) for v in start_posture(plant, arm, config, trajectory))
    common = dict(
        model=config.model,
        frame=arm["frame"],
        task_rows=arm["task_rows"],
        q0=q0,
        duration=config.duration,
        period=config.period,
        effects=arms.PlantEffects(effort_limits=True) if config.effort_limits else None,
        log_period=config.log_period,
        accuracy=config.accuracy,
        **circle,
    )
    # The wrong model scales the rotor inertias like the masses; where the arm has none (planar3) they are
    # neither modelled nor adapted (the natural rule cannot start from 0).
    rotors = arms.true_reflected_inertia(config.model)
    has_rotors = bool(np.all(rotors > 0))
    links = dict(
        model_mass_scale=config.wrong_mass_scale, model_inertia_scale=config.wrong_inertia_scale
    )  # rotors in a_hat
    wrong = dict(links, model_reflected_inertia_scale=config.wrong_mass_scale)  # rotors in the model's mass matrix
    exact = dict(model_reflected_inertia_scale=1.0)
    slotine = dict(
        backend=config.backend,
        task_gain=config.task_gain,
        kd=config.kd,
        bodies=arm["bodies"],
        nullspace_gain=config.nullspace_gain,
        joint_limits=limits,
        adapt_rotor_inertia=has_rotors,
        rotor_gain=config.rotor_gain,
        initial_rotor_inertia=tuple(config.wrong_mass_scale * rotors),
        max_step=config.max_step,
        adaptation_start=config.adaptation_start,
    )
    held = dict(slotine, adapt_rotor_inertia=False)
    acpp_start = tuple(np.maximum(config.wrong_mass_scale * rotors, config.rotor_beta))
    kinds = {
        "slotine_li_natural": ("slotine_li", links, dict(slotine, rule="natural", parameter_gain=config.natural_gain)),
        "slotine_li_gradient": (
            "slotine_li",
            links,
            dict(slotine, rule="gradient", parameter_gain=config.gradient_gain),
        ),
        "slotine_li_frozen": ("slotine_li", links, dict(held, rule="gradient", adapt=False)),
        "slotine_li_exact": (
            "slotine_li",
            {},
            dict(held, rule="gradient", adapt=False, initial_rotor_inertia=tuple(rotors)),
        ),
        "task_space_acpp": (
            "slotine_li",
            links,
            dict(
                slotine,
                bodies=(),
                rule="gradient",
                adapt_rotor_inertia=True,
                rotor_beta=config.rotor_beta,
                initial_rotor_inertia=acpp_start,
            ),
        ),
        "tee_yan": (
            "tee_yan",
            exact,
            dict(
                kz=config.tee_yan_kz,
                knu=config.tee_yan_knu,
                gamma=config.tee_yan_gamma,
                gamma_d=config.tee_yan_gamma_d,
                gamma_n=config.tee_yan_gamma_n,
                epsilon=config.tee_yan_epsilon,
                initial_beta=config.tee_yan_initial_beta,
                initial_phi_d=config.tee_yan_initial_phi_d,
                phi_d_min=config.tee_yan_phi_d_min,
            ),
        ),
        "khatib_exact": ("khatib", exact, dict(kz=config.khatib_kz, knu=config.khatib_knu)),
        "khatib_wrong": ("khatib", wrong, dict(kz=config.khatib_kz, knu=config.khatib_knu)),
    }
    out = arguments.out
    specs = []
    for name in RUNS:
        if name == "tee_yan" and n != m + 1:
            continue  # Tee & Yan's law is for one degree of redundancy
        kind, scale, options = kinds[name]
        replay = str(out / f"replay_{name}.html") if arguments.meshcat and name == "slotine_li_natural" else None
        spec = studies.TaskSpaceRun(
            name=name, kind=kind, options=tuple(options.items()), replay_html=replay, **scale, **common
        )
        with cli.config_keys(
            {
                "parameter_gain": "natural_gain" if name == "slotine_li_natural" else "gradient_gain",
                "joint_limits": "joint_limits_lower",
            }
        ):
            spec.make_controller()  # every gain is checked before any process starts
        specs.append(spec)
    return config, out, specs


def execute(prepared) -> None:
    config, out, specs = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    arm = arm_setup(config.model)
    m = len(arm["task_rows"])
    print(
        f"{PROGRAM}: {len(specs)} runs of {config.duration:g} s at T = {config.period:g} s on {config.workers} processes ({config.model})"
    )
    logs = studies.execute_all(specs, workers=config.workers, record_failures=True)
    failures = {name: run_logs.message for name, run_logs in logs.items() if isinstance(run_logs, studies.RunFailure)}
    for name in failures:
        del logs[name]
    names = [spec.name for spec in specs if spec.name not in failures]
    plant = arms.make_control_plant(config.model)  # the true links: the reference of every figure below
    regressor = InertialRegressor(plant)
    true_pi = regressor.parameters()
    results = {"arm": config.model, "q0": list(specs[0].q0), "runs": {}}
    saved = {
        name: {key: value[:: config.saved_log_stride] for key, value in run_logs.items()}
        for name, run_logs in logs.items()
    }
    for name in names:
        run_logs = logs[name]
        t = run_logs["t"]
        error = np.linalg.norm(run_logs["task_error"][:, :m], axis=1)
        last = t >= config.duration - 5.0
        entry = {
            "rms_task_error_last_5s": float(np.sqrt(np.mean(error[last] ** 2))),
            "max_task_error_last_5s": float(error[last].max()),
            "max_abs_torque": float(np.abs(run_logs["torque"]).max()),
            "max_abs_torque_per_joint": [float(v) for v in np.abs(run_logs["torque"]).max(axis=0)],
            "saturated_samples": [int(v) for v in run_logs.get("saturated_samples", np.zeros(0))],
            "samples_physically_inconsistent": None,
        }
        if "inertial_parameter_estimate" in run_logs and run_logs["inertial_parameter_estimate"].size:
            estimates = run_logs["inertial_parameter_estimate"]
            smallest = np.linalg.eigvalsh(pseudo_inertias(estimates.reshape(-1, 10)))[:, 0].reshape(len(t), -1)
            entry["samples_physically_inconsistent"] = int(np.count_nonzero(smallest.min(axis=1) <= 0.0))
            entry["min_pseudo_inertia_eigenvalue"] = float(smallest.min())
            saved[name]["model_error"] = task_space_report.relative_model_error(
                regressor, arm["bodies"], true_pi, saved[name]["inertial_parameter_estimate"], saved[name]["q"]
            )
            entry["relative_model_error_initial"] = float(saved[name]["model_error"][0])
            entry["relative_model_error_final"] = float(saved[name]["model_error"][-1])
            entry["limited_steps"] = int(run_logs["limited_steps"][-1])
        elif "actuator_inertia_estimate" in run_logs:
            entry["samples_physically_inconsistent"] = int(
                np.count_nonzero(run_logs["actuator_inertia_estimate"].min(axis=1) < 0.0)
            )
            entry["min_rotor_estimate"] = float(run_logs["actuator_inertia_estimate"].min())
        results["runs"][name] = entry
    results["failed_runs"] = failures
    r = results["runs"]
    for name in ("slotine_li_natural", "slotine_li_gradient", "slotine_li_frozen"):
        if name in failures:
            raise RuntimeError(f"{PROGRAM}: run {name} failed: {failures[name]}")
    results["natural_over_frozen_rms"] = (
        r["slotine_li_natural"]["rms_task_error_last_5s"] / r["slotine_li_frozen"]["rms_task_error_last_5s"]
    )
    results["gradient_over_frozen_rms"] = (
        r["slotine_li_gradient"]["rms_task_error_last_5s"] / r["slotine_li_frozen"]["rms_task_error_last_5s"]
    )
    results["effort_limits"] = [float(v) for v in arms.rated_effort_limits(config.model)]

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in saved.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    true_masses = {body: true_pi[10 * regressor.body_names().index(body)] for body in arm["bodies"]}
    task_space_report.figures(
        saved, names, m, config, out, true_masses, TaskKinematics(plant, arm["frame"], arm["task_rows"])
    )
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(task_space_report.report(config, results, names), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
