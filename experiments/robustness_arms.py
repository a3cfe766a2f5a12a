"""The robustness study's model-error design on several arms: which law, which gains, which T, on each arm.

Each arm runs ``experiments/robustness_lbr4p.py``'s model-error design with the rule's gains, everything the
arm does not give derived from it (set-point, payload range, run lengths, rotor bounds); its own report is in
OUT/<arm>/. The arms: the shipped LBR4+ and planar 3-link arm, and example-robot-data's UR5, Panda arm, Z1,
Kinova (Gen2, 6 joints) and xArm7 as their makers ship them (the test extra installs them), each with a
reflected inertia per joint that the description does not carry (:data:`REFLECTED_INERTIA`, stated
assumptions except the Panda's, which are Franka FR3's identified armature in MuJoCo Menagerie). Writes to
--out: results.json (per arm the recommendation, its reason and every law's success rate with its 95 %
interval, per period too), REPORT.md, success_by_arm.png, config.yaml, specs/ (the arms' specs), <arm>/.

    python experiments/robustness_arms.py [--config FILE] [--out DIR] [--smoke]
"""

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import robustness_lbr4p

from acpp_drake import arms, cli
from acpp_drake.config import dump_config
from acpp_drake.reports import save_figure

PROGRAM = "robustness_arms.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "robustness_arms.yaml"

DESCRIPTIONS = {  # example-robot-data: file, base, arm joints, locked joints
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, None, {}),
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_link0",
        [f"panda_joint{i}" for i in range(1, 8)],
        {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    ),
    "z1": ("z1_description/urdf/z1.urdf", None, [f"joint{i}" for i in range(1, 7)], {"jointGripper": -0.5}),
    "kinova": ("kinova_description/robots/kinova.urdf", "base", None, {}),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, None, {}),
}
REFLECTED_INERTIA = {  # kg m^2 per joint, in joint order
    "ur5": [1.0, 1.0, 0.6, 0.2, 0.2, 0.2],  # assumed: shoulders, elbow, wrists
    "panda": [0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074],  # Franka FR3's armature (MuJoCo Menagerie)
    "z1": [0.6, 0.6, 0.6, 0.2, 0.2, 0.2],  # assumed
    "kinova": [0.6, 0.6, 0.6, 0.2, 0.2, 0.2],  # assumed
    "xarm7": [1.0, 1.0, 0.6, 0.6, 0.2, 0.2, 0.2],  # assumed
}
SHIPPED = ("lbr4p", "planar3")


@dataclass
class RobustnessArmsConfig:
    """SI units.

    Args:
        arms: the arms (:data:`SHIPPED` names and keys of :data:`DESCRIPTIONS`).
        periods: the sampling periods [s]; every period takes the same number of draws.
        draws: per arm, over the periods.
        seed: the draws' seed (the same for every arm).
        controllers: the laws.
        duration: a cap on every run's length [s].
        accuracy: the integrator's target accuracy.
        workers: worker processes per arm.
        smoke_duration: ``--smoke``: the cap on every run's length [s].
        smoke_draws: ``--smoke``: the draws per arm.
    """

    arms: list[str] = field(default_factory=lambda: ["lbr4p", "planar3", "ur5", "panda", "z1", "kinova", "xarm7"])
    periods: list[float] = field(default_factory=lambda: [0.005, 0.01])
    draws: int = 8
    seed: int = 0
    controllers: list[str] = field(
        default_factory=lambda: list(robustness_lbr4p.RobustnessExperimentConfig().controllers)
    )
    duration: float = 600.0
    accuracy: float = 1.0e-6
    workers: int = 2
    smoke_duration: float = 2.0
    smoke_draws: int = 2


def write_spec(arm: str, folder: Path) -> Path:
    """The arm's spec (:func:`acpp_drake.arms.specs.read_arm_spec`) written to ``folder``/``arm``.yaml."""
    share = arms.example_robot_data_folder()
    file, base, joints, lock = DESCRIPTIONS[arm]
    spec = {"file": str(share / "robots" / file), "packages": {"example-robot-data": str(share)}, "lock": lock}
    if base is not None:
        spec["base"] = base
    if joints is not None:
        spec["arm_joints"] = joints
    plant = arms.make_control_plant(
        arms.load_arm(spec["file"], base=base, arm_joints=joints, lock=lock, packages=spec["packages"])
    )
    spec["reflected_inertia"] = dict(zip(arms.joint_names(plant), REFLECTED_INERTIA[arm]))
    path = folder / f"{arm}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        RobustnessArmsConfig, DEFAULT_CONFIG, "out/robustness_arms", __doc__.splitlines()[0], argv
    )
    if arguments.smoke:
        config.draws = min(config.draws, config.smoke_draws)
    unknown = [arm for arm in config.arms if arm not in SHIPPED and arm not in DESCRIPTIONS]
    if not config.arms or unknown or len(set(config.arms)) != len(config.arms):
        raise ValueError(
            f"arms: expected distinct names among {list(SHIPPED + tuple(DESCRIPTIONS))}, got {config.arms}"
        )
    if config.draws < 1:
        raise ValueError(f"draws: must be >= 1, got {config.draws}")
    if any(arm in DESCRIPTIONS for arm in config.arms):
        arms.example_robot_data_folder()  # installed (the test extra), or a clear error now
    return config, arguments


def study_config(config, arm: str, model: str, folder: Path) -> Path:
    """The robustness program's config for ``arm``: the model-error design with the rule's gains."""
    study = {
        "model": model,
        "design": "model_errors",
        "gains": "rule",
        "periods": config.periods,
        "draws": config.draws,
        "seed": config.seed,
        "controllers": config.controllers,
        "duration": config.duration,
        "accuracy": config.accuracy,
        "workers": config.workers,
        "smoke_duration": config.smoke_duration,
        "smoke_draws": config.smoke_draws,
    }
    path = folder / f"{arm}_study.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False), encoding="utf-8")
    return path


def execute(prepared) -> None:
    config, arguments = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    specs = out / "specs"
    specs.mkdir(exist_ok=True)
    results = {"periods": config.periods, "draws": config.draws, "seed": config.seed, "arms": {}}
    for arm in config.arms:
        model = arm if arm in SHIPPED else str(write_spec(arm, specs))
        argv = ["--config", str(study_config(config, arm, model, specs)), "--out", str(out / arm)] + (
            ["--smoke"] if arguments.smoke else []
        )
        print(f"{PROGRAM}: {arm}")
        robustness_lbr4p.execute(robustness_lbr4p.prepare(argv))
        design = json.loads((out / arm / "results.json").read_text(encoding="utf-8"))["designs"]["model_errors"]
        results["arms"][arm] = {
            "name": arms.arm_name(model),
            "recommended": design["recommended"],
            "recommended_reason": design["recommended_reason"],
            "recommended_ci95": design["recommended_ci95"],
            "per_period_recommended": design["per_period"]["recommended"],
            "per_controller": {
                law: {
                    "success_rate": e["success_rate"],
                    "success_rate_ci95": e["success_rate_ci95"],
                    "failed_runs": e["failed_runs"],
                    "settling_time_median": e["settling_time_median"],
                    "per_period": design["per_period"][law],
                    "per_period_ci95": e["success_rate_per_period_ci95"],
                }
                for law, e in design["per_controller"].items()
            },
            "rule_gains_unmet": {T: g["unmet"] for T, g in design["rule_gains"].items()},
        }
    cli.write_json(results, out / "results.json")
    figure(config, results, out / "success_by_arm.png")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results, time.perf_counter() - start), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def figure(config, results, path: Path) -> None:
    """Success rate per arm (rows) and law x period (columns), the recommended law's cells outlined."""
    arms = list(results["arms"])
    columns = [(law, i) for law in config.controllers for i in range(len(config.periods))]
    rates = np.array(
        [[results["arms"][arm]["per_controller"][law]["per_period"][i] or 0.0 for law, i in columns] for arm in arms]
    )
    fig, axis = plt.subplots(figsize=(1.0 + 0.55 * len(columns), 1.2 + 0.5 * len(arms)))
    image = axis.imshow(rates, vmin=0, vmax=1, cmap="viridis", aspect="auto")
    for r, arm in enumerate(arms):
        for c, (law, _i) in enumerate(columns):
            axis.text(
                c,
                r,
                f"{rates[r, c]:.2f}",
                ha="center",
                va="center",
                fontsize=6,
                color="w" if rates[r, c] < 0.6 else "k",
            )
            if results["arms"][arm]["recommended"] == law:
                axis.add_patch(plt.Rectangle((c - 0.5, r - 0.5), 1, 1, fill=False, edgecolor="red", linewidth=1.5))
    axis.set_xticks(
        range(len(columns)),
        [f"{law} {config.periods[i] * 1e3:g} ms" for law, i in columns],
        rotation=60,
        ha="right",
        fontsize=7,
    )
    axis.set_yticks(range(len(arms)), [results["arms"][arm]["name"] for arm in arms])
    axis.set_title(
        f"Success rate (settles to 1e-3 rad), {config.draws} draws per arm, rule gains; red: recommended", fontsize=9
    )
    fig.colorbar(image, ax=axis, fraction=0.03)
    save_figure(fig, path)


def report(config, results, wall: float) -> str:
    lines = [
        "# Which law on which arm (generated by experiments/robustness_arms.py)",
        "",
        f"The robustness study's model-error design on each arm, the rule's gains, {config.draws} draws per arm (seed {config.seed}) over "
        f"T = {', '.join(f'{T:g}' for T in config.periods)} s, every period equally often; each arm's full report is in its folder. "
        f"{wall:.0f} s of wall time.",
        "",
        "| arm | recommended | its success [95 % CI] | reason |",
        "|---|---|---|---|",
    ]
    for arm, e in results["arms"].items():
        ci = e["recommended_ci95"]
        rate = (
            "–"
            if e["recommended"] is None
            else f"{e['per_controller'][e['recommended']]['success_rate']:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"
        )
        lines.append(
            f"| [{e['name']}]({arm}/REPORT.md) | {e['recommended'] or '**none**'} | {rate} | {e['recommended_reason']} |"
        )
    header = " | ".join(f"{law} {T:g}" for law in config.controllers for T in config.periods)
    lines += [
        "",
        "Success rate per law and period [95 % CI]:",
        "",
        f"| arm | {header} |",
        "|---|" + "---|" * (len(config.controllers) * len(config.periods)),
    ]
    for e in results["arms"].values():
        cells = []
        for law in config.controllers:
            entry = e["per_controller"][law]
            for rate, ci in zip(entry["per_period"], entry["per_period_ci95"]):
                cells.append(
                    "–"
                    if rate is None
                    else f"{rate:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]" + (" (failed runs)" if entry["failed_runs"] else "")
                )
        lines.append(f"| {e['name']} | " + " | ".join(cells) + " |")
    lines += ["", "Joints whose accuracy bound the rule could not meet (per T):", ""]
    lines += [
        f"- {e['name']}: "
        + "; ".join(f"T = {T}: {', '.join(unmet) or 'none'}" for T, unmet in e["rule_gains_unmet"].items())
        for e in results["arms"].values()
    ]
    lines += [
        "",
        "Reflected inertia per joint (the descriptions carry none): "
        + "; ".join(f"{arm} {values}" for arm, values in REFLECTED_INERTIA.items() if arm in results["arms"])
        + " kg m^2.",
        "",
        "Figure: `success_by_arm.png`.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
