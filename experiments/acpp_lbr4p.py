"""Reproduces the three simulations of Fonseca, Adorno & Fraisse (ACPP) on the KUKA LBR4+, and goes beyond.

Simulation 1 (fig 1): plain adaptive law (9)-(10) against ACPP (9), (16)-(17).
Simulation 2 (fig 2): ACPP for T in ``sweep_periods``, with the paper's set-up and with ``beta = 1e-3``,
    ``a_hat(0) = 0.05`` (ERRATA A5).
Simulation 3 (figs 3-6): IDFL, PD and ACPP, plus the plain adaptive law and Drake's C++
    InverseDynamicsController sampled through a ZeroOrderHold.
Sensitivity: simulation 3 again with the true reflected inertia scaled and with the alternative actuator set.

``model`` (default the LBR4+) is any arm; its start, target and initial estimates are the paper's in the
shipped config and derived from the model where a config leaves them out (:mod:`acpp_drake.setups`).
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

from acpp_drake import cli, models, plotting, runs
from acpp_drake.config import AcppSetPointGains, dump_config, fill_set_point
from acpp_drake.metrics import joint_space_summary
from acpp_drake.validation import positive_scalar

PROGRAM = "acpp_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "acpp_lbr4p.yaml"


@dataclass
class AcppExperimentConfig(AcppSetPointGains):
    """The paper's section 4 set-up (angles in rad, inertias in kg m^2, times in s); ``q0``, ``q_d``,
    ``initial_estimate`` null: derived from the model; ``actuator_set`` null: the model's own."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = ("q0", "q_d", "initial_estimate", "actuator_set", "sensitivity_actuator_sets")  # another model: derived unless given

    q0: list[float] | None = None
    period: float = 0.025
    duration: float = 50.0
    actuator_set: str | None = None
    reflected_inertia_scale: float = 1.0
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
SENSITIVITY_CONTROLLERS = ["idfl", "pd", "acpp", "adaptive"]


class Plan:
    """The distinct runs the simulations need; identical set-ups are run once and shared."""

    def __init__(self, config: AcppExperimentConfig, out: Path, meshcat: bool):
        self.config, self.out, self.meshcat = config, out, meshcat
        self.specs: dict[str, runs.JointSpaceRun] = {}

    def request(self, controller, *, period=None, beta=None, initial_estimate=None, actuator_set=None,
                scale=None, duration=None, replay=False, keys=None) -> str:  # fmt: skip
        """The name of the run with these settings (the config's where None), added if new. ``keys`` maps
        the library parameters that come from other config keys to those keys, for error messages."""
        c = self.config
        duration = c.duration if duration is None else duration
        period = c.period if period is None else period
        beta = c.beta if beta is None else beta
        initial_estimate = tuple(c.initial_estimate if initial_estimate is None else initial_estimate)
        actuator_set = c.actuator_set if actuator_set is None else actuator_set
        scale = c.reflected_inertia_scale if scale is None else scale
        adaptive = controller in ("acpp", "adaptive")
        name = f"{controller}_T{period:g}_{actuator_set}_x{scale:g}"
        if duration != c.duration:
            name += f"_{duration:g}s"
        if adaptive:
            name += f"_a0-{'-'.join(f'{a:g}' for a in initial_estimate)}"
        if controller == "acpp":
            name += f"_beta{beta:g}"
        if name not in self.specs:
            spec = runs.JointSpaceRun(
                name=name, controller=controller, q0=tuple(c.q0), q_d=tuple(c.q_d), duration=duration,
                period=period, kp=c.kp, kv=c.kv, alpha=c.alpha, adaptation_gain=c.adaptation_gain, beta=beta,
                initial_estimate=initial_estimate, actuator_set=actuator_set, reflected_inertia_scale=scale,
                accuracy=c.accuracy, compiled=c.compiled, model=c.model,
            )  # fmt: skip
            with cli.config_keys(keys or {}):
                spec.make_controller()  # every gain is checked before any process starts
            self.specs[name] = spec
        if replay and self.meshcat:
            self.specs[name] = dataclasses.replace(self.specs[name], replay_html=str(self.out / f"replay_{controller}.html"))
        return name


def prepare(argv=None):
    arguments, config = cli.load_experiment(AcppExperimentConfig, DEFAULT_CONFIG, "out/acpp_lbr4p", __doc__.splitlines()[0], argv)
    fill_set_point(config)
    if len(config.sweep_periods) == 0:
        raise ValueError("sweep_periods: needs at least one period")
    for i, period in enumerate(config.sweep_periods):
        positive_scalar(period, f"sweep_periods[{i}]")
    if config.duration < 10 * max([positive_scalar(config.period, "period"), *config.sweep_periods]):
        raise ValueError(f"duration: must be at least 10 sampling periods, got {config.duration:g} s")
    models.true_reflected_inertia(config.model, config.actuator_set, config.reflected_inertia_scale)
    for i, scale in enumerate(config.sensitivity_scales):
        with cli.config_keys({"reflected_inertia_scale": f"sensitivity_scales[{i}]"}):
            models.true_reflected_inertia(config.model, config.actuator_set, scale)
    for i, name in enumerate(config.sensitivity_actuator_sets):
        with cli.config_keys({"actuator_set": f"sensitivity_actuator_sets[{i}]"}):
            models.true_reflected_inertia(config.model, name)
    out = arguments.out
    plan = Plan(config, out, arguments.meshcat)
    layout = {
        "simulation_1": {name: plan.request(name) for name in ("adaptive", "acpp")},
        "simulation_2": {
            "paper_setup": {T: plan.request("acpp", period=T) for T in config.sweep_periods},
            "beta_1e-3": {
                T: plan.request("acpp", period=T, beta=config.sweep_beta, initial_estimate=[config.sweep_initial_estimate] * len(config.q_d),
                                keys={"beta": "sweep_beta", "initial_estimate": "sweep_initial_estimate"})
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


def mass_matrix_conditions(plant, q) -> np.ndarray:
    context = plant.CreateDefaultContext()
    values = []
    for configuration in np.atleast_2d(q):
        plant.SetPositions(context, configuration)
        values.append(np.linalg.cond(plant.CalcMassMatrix(context)))
    return np.array(values)


def idfl_time_constants(config, q_d) -> list[float]:
    """ERRATA A6: with (M + M_m) qddot = M a_q each joint's loop gains are scaled by r = M_jj / (M_jj + M_m,j),
    giving roots of s^2 + r K_v s + r K_p; returns 1 / (slowest decay rate) per joint [s]."""
    plant = models.make_control_plant(config.model)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q_d)
    diagonal = np.diag(plant.CalcMassMatrix(context))
    r = diagonal / (diagonal + models.true_reflected_inertia(config.model, config.actuator_set, config.reflected_inertia_scale))
    constants = []
    for ratio in r:
        roots = np.roots([1.0, ratio * config.kv, ratio * config.kp])
        constants.append(float(1.0 / -roots.real.max()))
    return constants


def smoothness(logs, q_d) -> float:
    """Total variation of the error norm over its net decrease: 1 for a monotone decay, larger if it oscillates."""
    error = np.linalg.norm(logs["q"] - q_d, axis=1)
    return float(np.abs(np.diff(error)).sum() / max(error[0] - error[-1], 1e-300))


def summarize(config, logs, q_d, controller, beta=None):
    """The results.json fields of one run; adaptive runs count the samples below ``beta`` (default the config's).
    A run that diverged (a sweep's or a variant's: on a light arm a long period can be unstable) gets
    ``diverged`` with the simulator's message and no numbers."""
    if isinstance(logs, runs.RunFailure):
        return {"diverged": logs.message, "settling_time_1e-3": None, "settling_time_1e-6": None, "final_error_norm": None}
    if controller in ("acpp", "adaptive") and beta is None:
        beta = config.beta
    summary = joint_space_summary(logs, q_d, beta)
    summary["final_joint_error"] = [float(e) for e in np.abs(logs["q"][-1] - q_d)]
    summary["error_norm_variation_ratio"] = smoothness(logs, q_d)
    return summary


def execute(prepared) -> None:
    config, out, plan, layout, variants = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    print(f"{PROGRAM}: {len(plan.specs)} distinct runs of {config.duration:g} s on {config.workers} processes")
    logs = runs.execute_all(list(plan.specs.values()), workers=config.workers, record_failures=True)
    nominal = [*layout["simulation_1"].values(), *layout["simulation_3"].values(), layout["idfl_long"]]
    for name in nominal:  # the paper's own set-up must run: its failure is the program's
        if isinstance(logs[name], runs.RunFailure):
            raise RuntimeError(f"run {name} failed: {logs[name].message}")
    q_d = np.array(config.q_d)
    control = models.make_control_plant(config.model)
    true = models.make_true_plant(config.model, actuator_set=config.actuator_set, reflected_inertia_scale=config.reflected_inertia_scale)
    results = {
        "model": {
            "cond_M_q0": float(mass_matrix_conditions(control, config.q0)[0]),
            "cond_M_qd": float(mass_matrix_conditions(control, config.q_d)[0]),
            "cond_M_plus_true_Mm_qd": float(mass_matrix_conditions(true, config.q_d)[0]),
            "name": config.model,
            "true_reflected_inertia": [float(a) for a in models.true_reflected_inertia(config.model, config.actuator_set, config.reflected_inertia_scale)],
            "actuator_set": config.actuator_set,
            "reflected_inertia_scale": config.reflected_inertia_scale,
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
            **{key: [e.get(key) for e in entries] for key in (
                "negative_joints", "min_estimate", "samples_below_beta", "final_error_norm", "min_eig_M_plus_estimate",
                "samples_not_positive_definite", "diverged")},
        }
    sim3 = {name: logs[run] for name, run in layout["simulation_3"].items()}
    for name, run_logs in sim3.items():
        results["simulation_3"][name] = summarize(config, run_logs, q_d, name)
    idfl = results["simulation_3"]["idfl"]
    idfl["predicted_time_constant_per_joint"] = idfl_time_constants(config, q_d)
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
            np.abs(np.hstack([sim3["idfl"]["q"] - sim3["drake_idc"]["q"], sim3["idfl"]["v"] - sim3["drake_idc"]["v"]])).max()
        )
    }
    results["comparisons"] = {"simulation_3": comparison}
    baseline = {name: results["simulation_3"][name] for name in SENSITIVITY_CONTROLLERS}
    table = {f"{config.actuator_set or 'file'} x{config.reflected_inertia_scale:g} (default)": baseline}
    for (label, actuator_set, scale) in variants:
        entry = {name: summarize(config, logs[run], q_d, name) for name, run in layout["sensitivity"][label].items()}
        table[label] = entry
        results["sensitivity"][label] = {
            "actuator_set": actuator_set,
            "reflected_inertia_scale": scale,
            "true_reflected_inertia": [float(a) for a in models.true_reflected_inertia(config.model, actuator_set, scale)],
            **entry,
        }
    for label, entry in table.items():
        ordering = sorted(entry, key=lambda n: (entry[n]["settling_time_1e-3"] is None, entry[n]["settling_time_1e-3"] or 0.0))
        if label in results["sensitivity"]:
            results["sensitivity"][label]["ordering_by_settling_1e-3"] = ordering
        else:
            comparison["ordering_by_settling_1e-3"] = ordering

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in ((n, r) for n, r in logs.items() if not isinstance(r, runs.RunFailure)):
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    s1 = layout["simulation_1"]
    plotting.estimates_pair(logs[s1["adaptive"]], logs[s1["acpp"]], config.beta, out / "fig1_estimates.png")
    sweep_rows = {
        f"{setup} (beta = {results['simulation_2'][setup]['beta']:g})": {
            T: None if isinstance(logs[run], runs.RunFailure) else logs[run] for T, run in by_period.items()
        }
        for setup, by_period in layout["simulation_2"].items()
    }
    betas = {label: results["simulation_2"][setup]["beta"] for label, setup in zip(sweep_rows, layout["simulation_2"])}
    plotting.sampling_sweep(sweep_rows, betas, out / "fig2_sampling_sweep.png")
    plotting.error_norms(sim3, q_d, out / "fig3_error_norm.png")
    plotting.joint_configurations({n: sim3[n] for n in ("idfl", "pd", "acpp")}, q_d, out / "fig4_joint_configurations.png")
    plotting.singular_values(sim3["idfl"], out / "fig5_singular_values_idfl.png")
    plotting.condition_numbers(sim3["acpp"], mass_matrix_conditions(true, sim3["acpp"]["q"]), out / "fig6_condition_numbers.png")
    plotting.sensitivity(table, out / "sensitivity.png")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def ordering_text(entry: dict) -> str:
    """Controllers by settling time to 1e-3, ``a < b`` or ``a = b`` for a tie, those that never settle last."""
    key = lambda n: (entry[n]["settling_time_1e-3"] is None, entry[n]["settling_time_1e-3"] or 0.0)  # noqa: E731
    order = sorted((n for n in entry if isinstance(entry[n], dict) and "settling_time_1e-3" in entry[n]), key=key)
    text = order[0]
    for previous, name in zip(order, order[1:]):
        text += (" = " if key(previous) == key(name) else " < ") + name
    return text


def _t(value, diverged=False) -> str:
    return "diverged" if diverged else "never" if value is None else f"{value:.2f} s"


def report(config, results) -> str:
    """REPORT.md: the paper's claims one by one, with the numbers this run produced."""
    m, s1, s2, s3 = results["model"], results["simulation_1"], results["simulation_2"], results["simulation_3"]
    comparison = results["comparisons"]["simulation_3"]
    rows = []

    def claim(text, ours, verdict):
        rows.append(f"| {text} | {ours} | {verdict} |")

    neg_plain = s1["adaptive"]["negative_joints"]
    claim("Fig 1a: two estimates of the plain adaptive law go negative", f"negative joints {neg_plain}, min {min(s1['adaptive']['min_estimate']):.4f}",
          "reproduced" if len(neg_plain) == 2 else "not reproduced")
    acpp = s1["acpp"]
    claim("Fig 1b: every ACPP estimate stays positive", f"min {min(acpp['min_estimate']):.4f}; {acpp['samples_below_beta']} samples below beta = {config.beta:g} (Remark 3)",
          "reproduced" if not acpp["negative_joints"] else "not reproduced")
    for setup, paper in (("paper_setup", None), ("beta_1e-3", [2, 1, 0, 0])):
        entry = s2[setup]
        counts = [None if n is None else len(n) for n in entry["negative_joints"]]
        ours = ", ".join(f"T = {T * 1e3:g} ms: {'diverged' if d else n or 'none'}" for T, n, d in zip(entry["T"], entry["negative_joints"], entry["diverged"]))
        if paper is None:
            claim("Fig 2 with the fig-1 set-up (beta = 0.015, paper a_hat(0))", ours, "ERRATA A5: fig 1b and fig 2 cannot share a set-up; reported for completeness")
        else:
            expected = dict(zip([0.05, 0.025, 0.01, 0.005], paper))
            pairs = [(expected[T], c) for T, c in zip(entry["T"], counts) if T in expected]
            if not pairs:
                verdict = "not comparable: none of the paper's periods was run"
            elif all(e == c for e, c in pairs):
                verdict = "reproduced"
            else:
                verdict = f"not reproduced: {[c for _, c in pairs]} negative estimates against the paper's {[e for e, _ in pairs]}"
                if pairs[-1][1] == 0:
                    verdict += "; none at the shortest period, as in the paper"
            claim("Fig 2 (beta = 1e-3, a_hat(0) = 0.05, ERRATA A5): 2, 1, 0, 0 negative estimates for T = 50, 25, 10, 5 ms",
                  ours, verdict)
    order = [n for n in comparison["ordering_by_settling_1e-3"] if n in ("acpp", "pd", "idfl")]
    settle = ", ".join(f"{n}: {_t(s3[n]['settling_time_1e-3'])}" for n in ("idfl", "pd", "acpp"))
    claim("Fig 3: ACPP reaches the equilibrium before PD; IDFL is slowest", f"settling to 1e-3: {settle}",
          "reproduced" if order == ["acpp", "pd", "idfl"] else f"not reproduced (order {order})")
    variation = ", ".join(f"{n}: {s3[n]['error_norm_variation_ratio']:.2f}" for n in ("idfl", "pd", "acpp"))
    claim("Fig 3: ACPP has the smoothest decay; IDFL oscillates", f"total variation / net decrease of the error norm (1 = monotone): {variation}",
          "reproduced" if s3["acpp"]["error_norm_variation_ratio"] <= min(s3["pd"]["error_norm_variation_ratio"], s3["idfl"]["error_norm_variation_ratio"]) else "not reproduced")
    settle6 = ", ".join(f"{n}: {_t(s3[n]['settling_time_1e-6'])}" for n in ("idfl", "pd", "acpp"))
    claim(f"Section 4: within the run ({config.duration:g} s) every controller but IDFL reaches ||q~|| <= 1e-6", f"settling to 1e-6: {settle6}",
          "reproduced" if s3["idfl"]["settling_time_1e-6"] is None and s3["pd"]["settling_time_1e-6"] is not None and s3["acpp"]["settling_time_1e-6"] is not None else "not reproduced")
    idfl = s3["idfl"]
    joints = ", ".join(f"{e:.1e}" for e in idfl["final_joint_error"])
    tau = ", ".join(f"{t:.3g}" for t in idfl["predicted_time_constant_per_joint"])
    long = idfl["long_run"]
    ratio = long["error_norm_peak_quarter_4_over_quarter_2"]
    if ratio is None:
        verdict = "no error to decay (q0 = q_d)"
        ratio = float("nan")
    elif ratio < 0.9:
        verdict = "ERRATA A6: a slow convergence, not a steady-state error (the error keeps decaying in the long run)"
    else:
        verdict = "a persistent error (the long run does not decay)"
    claim("Fig 4: IDFL leaves a steady-state error on the last joints",
          f"final |q~_j|: {joints}; predicted time constants [s] {tau}; run {long['duration']:g} s long: final ||q~|| "
          f"{long['final_error_norm']:.2g}, error peak of its last quarter / second quarter {ratio:.3g}",
          verdict)
    claim("Fig 6: cond(M) is close to 8e3", f"cond M(q0) = {m['cond_M_q0']:.3g}, cond M(q_d) = {m['cond_M_qd']:.3g}", "ERRATA A4: the CAD link set gives about 2e4 (link 7's axial inertia)")
    claim("Fig 6: cond(M + M_m_hat) is close to 100", f"final {acpp['cond_M_plus_estimate_final']:.3g}; min eigenvalue of M + diag(a_hat) over the run {acpp['min_eig_M_plus_estimate']:.3g}, {acpp['samples_not_positive_definite']} samples not positive definite",
          "reproduced" if 30 <= acpp["cond_M_plus_estimate_final"] <= 300 else "not reproduced")
    claim("(beyond) the true plant's cond(M + M_m) at q_d", f"{m['cond_M_plus_true_Mm_qd']:.3g}", "the real arm is well conditioned: its rotors dominate")
    difference = comparison["idfl_vs_drake_idc_max_abs_state_difference"]
    claim("(beyond) our IDFL equals Drake's C++ InverseDynamicsController + ZeroOrderHold", f"max state difference over the run {difference:.2g}",
          "equal to integration accuracy" if difference < 1e-9 else "they differ")
    lines = [
        "# ACPP reproduction report (generated by experiments/acpp_lbr4p.py)",
        "",
        f"True plant: {'LBR4+ CAD links' if m['name'] == 'lbr4p' else 'the links of ' + m['name']} + reflected rotor inertia `{m['actuator_set'] or 'of the file'}` x{m['reflected_inertia_scale']:g} = "
        f"{', '.join(f'{a:.3g}' for a in m['true_reflected_inertia'])} kg m^2 (ERRATA A3). Controllers sampled at T = {config.period:g} s, "
        f"{config.duration:g} s per run, gains Kp = {config.kp:g} I, Kv = {config.kv:g} I, alpha = {config.alpha:g}, L_m = {config.adaptation_gain:g} I, beta = {config.beta:g}.",
        "",
        "| paper's claim | ours | verdict |",
        "|---|---|---|",
        *rows,
        "",
        "## Sensitivity to the true reflected inertia (not in the paper)",
        "",
        "| variant | ordering by settling time to 1e-3 | settling 1e-3 (idfl, pd, acpp, adaptive) | final error (idfl, pd, acpp, adaptive) |",
        "|---|---|---|---|",
    ]
    for label, entry in results["sensitivity"].items():
        names = SENSITIVITY_CONTROLLERS
        lines.append(
            f"| {label} | {ordering_text(entry)} | {', '.join(_t(entry[n]['settling_time_1e-3'], 'diverged' in entry[n]) for n in names)} | "
            f"{', '.join('diverged' if 'diverged' in entry[n] else format(entry[n]['final_error_norm'], '.1e') for n in names)} |"
        )
    lines += ["", f"Default variant ordering: {ordering_text({n: s3[n] for n in comparison['ordering_by_settling_1e-3']})}.", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
