"""Reproduces the three simulations of Fonseca, Adorno & Fraisse (ACPP) on the KUKA LBR4+, and goes beyond.

Simulation 1 (fig 1): plain adaptive law (9)-(10) against ACPP (9), (16)-(17).
Simulation 2 (fig 2): ACPP for T in ``sweep_periods``, with the paper's set-up and with ``beta = 1e-3``,
    ``a_hat(0) = 0.05`` (ERRATA A5).
Simulation 3 (figs 3-6): IDFL, PD and ACPP, plus the plain adaptive law and Drake's C++
    InverseDynamicsController sampled through a ZeroOrderHold.
Sensitivity: simulation 3 again with the true reflected inertia scaled and with the alternative actuator set.

``model`` (default the LBR4+) is any arm; its start, target and initial estimates are the paper's in the
shipped config and derived from the model where a config leaves them out (:mod:`acpp_drake.arms.setups`).
The true plant is continuous; every controller is sampled at T. Writes to --out: results.json, REPORT.md,
fig*.png, sensitivity.png, config.yaml (the resolved config), logs/*.npz and, with --meshcat,
replay_<controller>.html for simulation 3.

    python experiments/acpp_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import dataclasses
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from acpp_drake import arms, cli, studies
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.config import AcppSetPointGains, dump_config, fill_set_point
from acpp_drake.reports import acpp_paper
from acpp_drake.validation import positive_scalar

PROGRAM = "acpp_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "acpp_lbr4p.yaml"


@dataclass
class AcppExperimentConfig(AcppSetPointGains):
    """The paper's section 4 set-up (angles in rad, inertias in kg m^2, times in s); ``q0``, ``q_d``,
    ``initial_estimate`` null: derived from the model; ``actuator_set`` null: the model's own."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = (
        "q0",
        "q_d",
        "initial_estimate",
        "actuator_set",
        "sensitivity_actuator_sets",
    )  # another model: derived unless given

    q0: list[float] | None = None
    period: float = 0.025
    duration: float = 50.0
    actuator_set: str | None = None
    true_reflected_inertia_scale: float = 1.0
    sweep_periods: list[float] = field(default_factory=lambda: [0.05, 0.025, 0.01, 0.005])
    sweep_beta: float = 1e-3
    sweep_initial_estimate: float = 0.05
    sensitivity_scales: list[float] = field(default_factory=lambda: [0.25, 0.5, 2.0])
    sensitivity_actuator_sets: list[str] = field(default_factory=list)
    accuracy: float = 1e-8
    workers: int = 2
    smoke_duration: float = 2.0
    compiled: bool = False


SIM3 = ["idfl", "pd", "acpp", "adaptive", "drake_idc"]
IDFL_LONG_FACTOR = 8  # ERRATA A6: IDFL once more, 8x longer, to tell slow convergence from a steady-state error
SENSITIVITY_CONTROLLERS = acpp_paper.SENSITIVITY_CONTROLLERS


class Plan:
    """The distinct runs the simulations need; identical set-ups are run once and shared."""

    def __init__(self, config: AcppExperimentConfig, out: Path, meshcat: bool):
        self.config, self.out, self.meshcat = config, out, meshcat
        self.specs: dict[str, studies.JointSpaceRun] = {}

    def request(
        self,
        controller,
        *,
        period=None,
        beta=None,
        initial_estimate=None,
        actuator_set=None,
        scale=None,
        duration=None,
        replay=False,
        keys=None,
    ) -> str:
        """The name of the run with these settings (the config's where None), added if new. ``keys`` maps
        the library parameters that come from other config keys to those keys, for error messages."""
        c = self.config
        duration = c.duration if duration is None else duration
        period = c.period if period is None else period
        beta = c.beta if beta is None else beta
        initial_estimate = tuple(c.initial_estimate if initial_estimate is None else initial_estimate)
        actuator_set = c.actuator_set if actuator_set is None else actuator_set
        scale = c.true_reflected_inertia_scale if scale is None else scale
        adaptive = controller in ("acpp", "adaptive")
        name = f"{controller}_T{period:g}_{actuator_set}_x{scale:g}"
        if duration != c.duration:
            name += f"_{duration:g}s"
        if adaptive:
            name += f"_a0-{'-'.join(f'{a:g}' for a in initial_estimate)}"
        if controller == "acpp":
            name += f"_beta{beta:g}"
        if name not in self.specs:
            spec = studies.JointSpaceRun(
                name=name,
                controller=controller,
                q0=tuple(c.q0),
                q_d=tuple(c.q_d),
                duration=duration,
                period=period,
                kp=c.kp,
                kv=c.kv,
                alpha=c.alpha,
                adaptation_gain=c.adaptation_gain,
                beta=beta,
                initial_estimate=initial_estimate,
                actuator_set=actuator_set,
                true_reflected_inertia_scale=scale,
                accuracy=c.accuracy,
                compiled=c.compiled,
                model=c.model,
            )
            with cli.config_keys(keys or {}):
                spec.make_controller()  # every gain is checked before any process starts
            self.specs[name] = spec
        if replay and self.meshcat:
            self.specs[name] = dataclasses.replace(
                self.specs[name], replay_html=str(self.out / f"replay_{controller}.html")
            )
        return name


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        AcppExperimentConfig, DEFAULT_CONFIG, "out/acpp_lbr4p", __doc__.splitlines()[0], argv
    )
    fill_set_point(config)
    if len(config.sweep_periods) == 0:
        raise ValueError("sweep_periods: needs at least one period")
    for i, period in enumerate(config.sweep_periods):
        positive_scalar(period, f"sweep_periods[{i}]")
    if config.duration < 10 * max([positive_scalar(config.period, "period"), *config.sweep_periods]):
        raise ValueError(f"duration: must be at least 10 sampling periods, got {config.duration:g} s")
    with cli.config_keys({"reflected_inertia_scale": "true_reflected_inertia_scale"}):  # the library's name
        arms.true_reflected_inertia(config.model, config.actuator_set, config.true_reflected_inertia_scale)
    for i, scale in enumerate(config.sensitivity_scales):
        with cli.config_keys({"reflected_inertia_scale": f"sensitivity_scales[{i}]"}):
            arms.true_reflected_inertia(config.model, config.actuator_set, scale)
    for i, name in enumerate(config.sensitivity_actuator_sets):
        with cli.config_keys({"actuator_set": f"sensitivity_actuator_sets[{i}]"}):
            arms.true_reflected_inertia(config.model, name)
    out = arguments.out
    plan = Plan(config, out, arguments.meshcat)
    layout = {
        "simulation_1": {name: plan.request(name) for name in ("adaptive", "acpp")},
        "simulation_2": {
            "paper_setup": {T: plan.request("acpp", period=T) for T in config.sweep_periods},
            "beta_1e-3": {
                T: plan.request(
                    "acpp",
                    period=T,
                    beta=config.sweep_beta,
                    initial_estimate=[config.sweep_initial_estimate] * len(config.q_d),
                    keys={"beta": "sweep_beta", "initial_estimate": "sweep_initial_estimate"},
                )
                for T in config.sweep_periods
            },
        },
        "simulation_3": {name: plan.request(name, replay=True) for name in SIM3},
        "idfl_long": plan.request("idfl", duration=IDFL_LONG_FACTOR * config.duration),
        "sensitivity": {},
    }
    variants = [(f"x{s:g}", config.actuator_set, s) for s in config.sensitivity_scales]
    variants += [(name, name, 1.0) for name in config.sensitivity_actuator_sets]
    for label, actuator_set, scale in variants:
        layout["sensitivity"][label] = {
            name: plan.request(name, actuator_set=actuator_set, scale=scale) for name in SENSITIVITY_CONTROLLERS
        }
    return config, out, plan, layout, variants


def summarize(config, logs, q_d, controller, beta=None):
    """The results.json fields of one run; adaptive runs count the samples below ``beta`` (default the config's).
    A run that diverged (a sweep's or a variant's: on a light arm a long period can be unstable) gets
    ``diverged`` with the simulator's message and no numbers."""
    if isinstance(logs, studies.RunFailure):
        return {
            "diverged": logs.message,
            "settling_time_1e-3": None,
            "settling_time_1e-6": None,
            "final_error_norm": None,
        }
    if controller in ("acpp", "adaptive") and beta is None:
        beta = config.beta
    summary = joint_space_summary(logs, q_d, beta)
    summary["final_joint_error"] = [float(e) for e in np.abs(logs["q"][-1] - q_d)]
    summary["error_norm_variation_ratio"] = acpp_paper.smoothness(logs, q_d)
    return summary


def execute(prepared) -> None:
    config, out, plan, layout, variants = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    print(f"{PROGRAM}: {len(plan.specs)} distinct runs of {config.duration:g} s on {config.workers} processes")
    logs = studies.execute_all(list(plan.specs.values()), workers=config.workers, record_failures=True)
    nominal = [*layout["simulation_1"].values(), *layout["simulation_3"].values(), layout["idfl_long"]]
    for name in nominal:  # the paper's own set-up must run: its failure is the program's
        if isinstance(logs[name], studies.RunFailure):
            raise RuntimeError(f"run {name} failed: {logs[name].message}")
    q_d = np.array(config.q_d)
    control = arms.make_control_plant(config.model)
    true = arms.make_true_plant(
        config.model, actuator_set=config.actuator_set, reflected_inertia_scale=config.true_reflected_inertia_scale
    )
    results = {
        "model": {
            "cond_M_q0": float(acpp_paper.mass_matrix_conditions(control, config.q0)[0]),
            "cond_M_qd": float(acpp_paper.mass_matrix_conditions(control, config.q_d)[0]),
            "cond_M_plus_true_Mm_qd": float(acpp_paper.mass_matrix_conditions(true, config.q_d)[0]),
            "name": config.model,
            "true_reflected_inertia": [
                float(a)
                for a in arms.true_reflected_inertia(
                    config.model, config.actuator_set, config.true_reflected_inertia_scale
                )
            ],
            "actuator_set": config.actuator_set,
            "true_reflected_inertia_scale": config.true_reflected_inertia_scale,
        },
        "simulation_1": {name: summarize(config, logs[run], q_d, name) for name, run in layout["simulation_1"].items()},
        "simulation_2": {},
        "simulation_3": {},
        "sensitivity": {},
    }
    for setup, by_period in layout["simulation_2"].items():
        beta = config.beta if setup == "paper_setup" else config.sweep_beta
        entries = [summarize(config, logs[run], q_d, "acpp", beta) for run in by_period.values()]
        results["simulation_2"][setup] = {
            "beta": beta,
            "initial_estimate": list(plan.specs[next(iter(by_period.values()))].initial_estimate),
            "T": list(by_period),
            **{
                key: [e.get(key) for e in entries]
                for key in (
                    "negative_joints",
                    "min_estimate",
                    "samples_below_beta",
                    "final_error_norm",
                    "min_eig_M_plus_estimate",
                    "samples_not_positive_definite",
                    "diverged",
                )
            },
        }
    sim3 = {name: logs[run] for name, run in layout["simulation_3"].items()}
    for name, run_logs in sim3.items():
        results["simulation_3"][name] = summarize(config, run_logs, q_d, name)
    idfl = results["simulation_3"]["idfl"]
    idfl["predicted_time_constant_per_joint"] = acpp_paper.idfl_time_constants(
        config.model, config.actuator_set, config.true_reflected_inertia_scale, config.kp, config.kv, q_d
    )
    # ERRATA A6: does the IDFL error still decay? Its slowest oscillation (joint 5) lasts about 28 s, longer
    # than any window of the paper's run, so the same run is repeated 8x longer and the error peaks of its
    # second and fourth quarters are compared.
    long = logs[layout["idfl_long"]]
    error = np.linalg.norm(long["q"] - q_d, axis=1)
    quarter = np.minimum((4 * long["t"] / long["t"][-1]).astype(int), 3)
    idfl["long_run"] = {
        "duration": float(long["t"][-1]),
        "final_error_norm": float(error[-1]),
        "final_joint_error": [float(e) for e in np.abs(long["q"][-1] - q_d)],
        "error_norm_peak_quarter_4_over_quarter_2": (
            float(error[quarter == 3].max() / error[quarter == 1].max()) if error[quarter == 1].max() > 0 else None
        ),
    }
    comparison = {
        "idfl_vs_drake_idc_max_abs_state_difference": float(
            np.abs(
                np.hstack([sim3["idfl"]["q"] - sim3["drake_idc"]["q"], sim3["idfl"]["v"] - sim3["drake_idc"]["v"]])
            ).max()
        )
    }
    results["comparisons"] = {"simulation_3": comparison}
    baseline = {name: results["simulation_3"][name] for name in SENSITIVITY_CONTROLLERS}
    table = {f"{config.actuator_set or 'file'} x{config.true_reflected_inertia_scale:g} (default)": baseline}
    for label, actuator_set, scale in variants:
        entry = {name: summarize(config, logs[run], q_d, name) for name, run in layout["sensitivity"][label].items()}
        table[label] = entry
        results["sensitivity"][label] = {
            "actuator_set": actuator_set,
            "true_reflected_inertia_scale": scale,
            "true_reflected_inertia": [
                float(a) for a in arms.true_reflected_inertia(config.model, actuator_set, scale)
            ],
            **entry,
        }
    for label, entry in table.items():
        ordering = sorted(
            entry, key=lambda n: (entry[n]["settling_time_1e-3"] is None, entry[n]["settling_time_1e-3"] or 0.0)
        )
        if label in results["sensitivity"]:
            results["sensitivity"][label]["ordering_by_settling_1e-3"] = ordering
        else:
            comparison["ordering_by_settling_1e-3"] = ordering

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in ((n, r) for n, r in logs.items() if not isinstance(r, studies.RunFailure)):
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    s1 = layout["simulation_1"]
    acpp_paper.estimates_pair(logs[s1["adaptive"]], logs[s1["acpp"]], config.beta, out / "fig1_estimates.png")
    sweep_rows = {
        f"{setup} (beta = {results['simulation_2'][setup]['beta']:g})": {
            T: None if isinstance(logs[run], studies.RunFailure) else logs[run] for T, run in by_period.items()
        }
        for setup, by_period in layout["simulation_2"].items()
    }
    betas = {label: results["simulation_2"][setup]["beta"] for label, setup in zip(sweep_rows, layout["simulation_2"])}
    acpp_paper.sampling_sweep(sweep_rows, betas, out / "fig2_sampling_sweep.png")
    acpp_paper.error_norms(sim3, q_d, out / "fig3_error_norm.png")
    acpp_paper.joint_configurations(
        {n: sim3[n] for n in ("idfl", "pd", "acpp")}, q_d, out / "fig4_joint_configurations.png"
    )
    acpp_paper.singular_values(sim3["idfl"], out / "fig5_singular_values_idfl.png")
    acpp_paper.condition_numbers(
        sim3["acpp"], acpp_paper.mass_matrix_conditions(true, sim3["acpp"]["q"]), out / "fig6_condition_numbers.png"
    )
    acpp_paper.sensitivity(table, out / "sensitivity.png")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(acpp_paper.report(config, results), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
