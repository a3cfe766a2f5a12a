"""Stability of the sampled loop on the LBR4+ (or ``model``): spectral radius of the one-period map vs T for IDFL, PD and
ACPP at the ACPP paper's set-point and gains, the largest stable period of each, and simulations just below
and just above it that check the prediction (the paper's A8 divergence, ERRATA A8).

The map is the exact Jacobian of one period of the true plant with the compiled law (acpp_drake.analysis.stability),
by AutoDiff; ACPP's estimates sit at the paper's initial values (they are neutral at a set-point, so
stability is judged on the arm's block). On an arm of your own (``model``) the set-point and estimates are
derived from the model where the config leaves them out (:mod:`acpp_drake.arms.setups`), and the bisection bracket
is widened until it holds the crossing. Writes to --out: results.json, REPORT.md, spectral_radius.png,
config.yaml.

    python experiments/stability_lbr4p.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import analysis, cli, studies
from acpp_drake.config import AcppSetPointGains, dump_config, fill_set_point
from acpp_drake.validation import positive_scalar

PROGRAM = "stability_lbr4p.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "stability_lbr4p.yaml"
LAWS = ("idfl", "pd", "acpp")


@dataclass
class StabilityExperimentConfig(AcppSetPointGains):
    """The ACPP paper's set-point and gains; periods in s."""

    MODEL_KEYS: ClassVar[tuple[str, ...]] = ("q_d", "initial_estimate")  # another model: derived unless given

    periods: list[float] = field(default_factory=lambda: [0.005, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8])
    search_lower: float = 0.1
    search_upper: float = 0.8
    search_tolerance: float = 0.005
    check_margin: float = 0.05
    check_offset: float = 0.01
    duration: float = 120.0
    accuracy: float = 1e-8
    workers: int = 2
    smoke_duration: float = 10.0


def spec(config, law: str, period: float, duration: float, q0, v0=()) -> studies.JointSpaceRun:
    return studies.JointSpaceRun(
        name=f"{law}_T{period:.6g}",
        controller=law,
        q0=tuple(q0),
        v0=tuple(v0),
        q_d=tuple(config.q_d),
        duration=duration,
        period=period,
        kp=config.kp,
        kv=config.kv,
        alpha=config.alpha,
        adaptation_gain=config.adaptation_gain,
        beta=config.beta,
        initial_estimate=tuple(config.initial_estimate),
        accuracy=config.accuracy,
        model=config.model,
    )


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        StabilityExperimentConfig, DEFAULT_CONFIG, "out/stability_lbr4p", __doc__.splitlines()[0], argv
    )
    fill_set_point(config)
    if not config.periods:
        raise ValueError("periods: needs at least one period")
    for i, period in enumerate(config.periods):
        positive_scalar(period, f"periods[{i}]")
    for name in ("search_lower", "search_upper", "search_tolerance", "check_margin", "check_offset"):
        positive_scalar(getattr(config, name), name)
    if config.search_upper <= config.search_lower:
        raise ValueError(f"search_upper: must be > search_lower = {config.search_lower:g}, got {config.search_upper:g}")
    if arguments.smoke:
        config.periods = config.periods[::3]
        config.search_tolerance = max(config.search_tolerance, 0.05)
    with cli.config_keys({"period": "periods", "beta": "beta", "initial_estimate": "initial_estimate"}):
        for law in LAWS:
            spec(config, law, config.periods[0], config.duration, config.q_d).make_controller()
    return config, arguments.out


def dominant_mode(config, law: str, period: float, q_d) -> tuple[np.ndarray, np.ndarray, float]:
    """``(dq, dv, |lambda|)``: the [q; v] part of the real part of the arm block's dominant eigenvector at
    ``period``, scaled so that its largest joint offset is ``check_offset``. The held torque's part does
    not matter: the update at t_0 replaces it."""
    result = analysis.one_period_map(spec(config, law, period, 1.0, q_d).make_controller(), q_d, model=config.model)
    k = int(np.argmax(np.abs(result.eigenvalues)))
    vector = np.linalg.eig(result.arm_block)[1][:, k].real
    n = len(q_d)
    scale = config.check_offset / np.abs(vector[:n]).max()
    return scale * vector[:n], scale * vector[n : 2 * n], float(np.abs(result.eigenvalues[k]))


def outcome(logs_or_failure, q_d, predicted: float, period: float) -> dict:
    """Stable when the error's peak over the last 10 s is below its peak over the first 10 s."""
    entry = {"predicted_growth_per_period": predicted, "predicted_growth_over_run": None}
    if isinstance(logs_or_failure, studies.RunFailure):
        return entry | {"stable": False, "diverged": True, "message": logs_or_failure.message, "error_growth": None}
    t = logs_or_failure["t"]
    error = np.linalg.norm(logs_or_failure["q"] - np.asarray(q_d), axis=1)
    window = min(10.0, t[-1] / 4)
    growth = float(error[t >= t[-1] - window].max() / error[t <= window].max())
    entry["predicted_growth_over_run"] = float(predicted ** ((t[-1] - window) / period))
    return entry | {"stable": growth < 1.0, "diverged": False, "message": None, "error_growth": growth}


def execute(prepared) -> None:
    config, out = prepared
    cli.prepare_output_folder(out)
    start = time.perf_counter()
    q_d = np.array(config.q_d)
    results = {"q_d": [float(x) for x in q_d], "laws": {}}
    checks = []
    for law in LAWS:
        make = lambda T, law=law: spec(config, law, T, 1.0, q_d).make_controller()  # noqa: E731
        radii = analysis.spectral_radius_curve(make, config.periods, q_d, model=config.model)
        critical = analysis.largest_stable_period(
            make,
            q_d,
            config.search_lower,
            config.search_upper,
            model=config.model,
            tolerance=config.search_tolerance,
            expand=True,
        )
        results["laws"][law] = {
            "periods": list(config.periods),
            "spectral_radius": radii,
            "largest_stable_period": critical,
        }
        print(f"{PROGRAM}: {law}: largest stable T = {critical:.4g} s")
        for side, factor in (("below", 1.0 - config.check_margin), ("above", 1.0 + config.check_margin)):
            dq, dv, predicted = dominant_mode(config, law, factor * critical, q_d)
            checks.append((law, side, predicted, spec(config, law, factor * critical, config.duration, q_d + dq, dv)))
    logs = studies.execute_all([c[3] for c in checks], workers=config.workers, record_failures=True)
    for law, side, predicted, run in checks:
        entry = outcome(logs[run.name], q_d, predicted, run.period) | {"period": run.period}
        entry["agrees"] = entry["stable"] == (side == "below")
        results["laws"][law][f"simulation_{side}"] = entry
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for law in LAWS:
        entry = results["laws"][law]
        line = axis.plot(
            entry["periods"],
            entry["spectral_radius"],
            marker="o",
            label=f"{law.upper()} (largest stable T {entry['largest_stable_period']:.3g} s)",
        )
        axis.axvline(entry["largest_stable_period"], color=line[0].get_color(), linestyle=":", linewidth=1)
    axis.axhline(1.0, color="k", linewidth=0.8)
    axis.set(
        xlabel="sampling period T [s]",
        ylabel="spectral radius of the one-period map (arm block)",
        title=f"{arm_name(config)} at q_d, K_p = {config.kp:g}, K_v = {config.kv:g}: sampled-loop stability",
    )
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / "spectral_radius.png", dpi=110)
    plt.close(figure)
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results), encoding="utf-8")
    print(f"{PROGRAM}: wrote {out} in {time.perf_counter() - start:.1f} s")


def arm_name(config) -> str:
    return "LBR4+" if config.model == "lbr4p" else Path(config.model).stem


def report(config, results) -> str:
    rows = []
    for law in LAWS:
        e = results["laws"][law]

        def describe(check):
            if check["diverged"]:
                return f"T = {check['period']:.4g} s: diverged ({check['message'].split(': ')[-1][:80]})"
            return (
                f"T = {check['period']:.4g} s: error x{check['error_growth']:.3g} ({'decays' if check['stable'] else 'grows'}; "
                f"predicted x{check['predicted_growth_over_run']:.3g})"
            )

        agree = e["simulation_below"]["agrees"] and e["simulation_above"]["agrees"]
        rows.append(
            f"| {law.upper()} | {e['largest_stable_period']:.4g} | {describe(e['simulation_below'])} | {describe(e['simulation_above'])} | {'yes' if agree else 'NO'} |"
        )
    radii = "\n".join(
        f"| {law.upper()} | " + " | ".join(f"{r:.4f}" for r in results["laws"][law]["spectral_radius"]) + " |"
        for law in LAWS
    )
    return "\n".join(
        [
            f"# Sampled-loop stability on the {arm_name(config)} (generated by experiments/stability_lbr4p.py)",
            "",
            f"Set-point q_d = {tuple(round(x, 4) for x in config.q_d)}, K_p = {config.kp:g}, K_v = {config.kv:g}, alpha = {config.alpha:g}; "
            f"true plant: links + {'the Ott 2008' if config.model == 'lbr4p' else 'the file' + chr(39) + 's'} reflected rotor inertia; "
            f"every model links only; ACPP's estimates at their initial values {tuple(config.initial_estimate)}. Spectral radius of the arm block of the exact "
            "one-period map (AutoDiff through one period of the compiled loop). Checks: the Python law simulated for "
            f"{config.duration:g} s at {100 * (1 - config.check_margin):g} % and {100 * (1 + config.check_margin):g} % of the "
            "predicted largest stable period, started on the dominant mode of the map at that period (largest joint "
            f"offset {config.check_offset:g} rad); 'error x' is the peak error norm over the last 10 s over the peak over "
            "the first 10 s, beside the growth that the dominant eigenvalue predicts over the same span.",
            "",
            "| law | largest stable T [s] | just below | just above | agrees |",
            "|---|---|---|---|---|",
            *rows,
            "",
            "| law | " + " | ".join(f"T = {T:g}" for T in config.periods) + " |",
            "|---|" + "---|" * len(config.periods),
            radii,
            "",
            "IDFL's radius is within 1e-4 of 1 at every small T: its slowest joints converge with time constants of "
            "hundreds to thousands of seconds (ERRATA A6), and near its limit the dominant eigenvalue is within 1e-3 of "
            "1, so its checks move slowly either way.",
            "",
        ]
    )


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
