"""The LCM loop program's figures and ``REPORT.md`` (``experiments/lcm_loop.py``: the set-point task over
Drake's iiwa LCM interface against the direct diagram, and its real-time pacing)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms, hardware, studies
from acpp_drake.hardware.config import LcmLoopConfig
from acpp_drake.reports import save_figure

__all__ = ["LABELS", "STYLES", "figures", "format_time", "report"]

LABELS = {
    "lcm": "LCM loop (Python law)",
    "lcm_compiled": "LCM loop (compiled law)",
    "direct": "direct diagram",
    "direct_delayed": "direct diagram + one-sample delay",
}
STYLES = {
    "lcm": ("tab:green", "-"),
    "lcm_compiled": ("black", ":"),
    "direct": ("tab:blue", "--"),
    "direct_delayed": ("tab:orange", "-."),
}


def figures(logs: dict, q_d: np.ndarray, config: LcmLoopConfig, realtime_runs: dict, out: Path) -> None:
    """``fig1_error_norm.png`` to ``fig5_torques.png`` (``fig4_estimates.png`` for an adaptive law) and, with real-time
    runs, ``fig6_realtime_lateness.png`` in ``out``.

    Args:
        logs: the runs' logs by name (``lcm``, ``direct``, ``direct_delayed``, ``lcm_compiled``).
        q_d: the set-point [rad].
        config: the LCM programs' config.
        realtime_runs: per label, ``(period, paced run)`` of the real-time runs (empty without).
        out: the output folder.
    """
    title = f"{config.controller.upper()}, T = {config.period * 1e3:g} ms"
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for name, run_logs in logs.items():
        color, style = STYLES[name]
        axis.semilogy(
            run_logs["t"], np.linalg.norm(run_logs["q"] - q_d, axis=1), style, color=color, label=LABELS[name]
        )
    axis.axhline(1e-3, color="0.5", linewidth=0.8)
    axis.set(xlabel="time [s]", ylabel="||q - q_d|| [rad]", title=f"Set-point error, {title}")
    axis.set_ylim(bottom=1e-8)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    save_figure(figure, out / "fig1_error_norm.png")

    figure, axis = plt.subplots(figsize=(8, 4.5))
    lcm_logs = logs["lcm"]
    for name in ("direct", "direct_delayed", "lcm_compiled"):
        if name in logs:
            color, style = STYLES[name]
            gap = np.maximum(np.abs(lcm_logs["q"] - logs[name]["q"]).max(axis=1), 1e-17)  # 0 drawn at 1e-17
            axis.semilogy(lcm_logs["t"], gap, style, color=color, label=f"LCM loop - {LABELS[name]}")
    axis.set(
        xlabel="time [s]",
        ylabel="max_j |q_j difference| [rad] (0 drawn at 1e-17)",
        title=f"Difference of the LCM loop from the other runs, {title}",
    )
    axis.set_ylim(1e-17, 1.0)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    save_figure(figure, out / "fig2_difference_from_direct.png")

    n = len(q_d)
    figure, axes = plt.subplots(2, (n + 1) // 2, figsize=(14, 6), sharex=True)
    for j, axis in enumerate(axes.flat):
        if j >= n:
            axis.axis("off")
            continue
        for name in ("lcm", "direct"):
            color, style = STYLES[name]
            axis.plot(logs[name]["t"], logs[name]["q"][:, j], style, color=color, label=LABELS[name])
        axis.axhline(q_d[j], color="k", linestyle=":", linewidth=0.8, label="q_d")
        axis.set(title=f"joint {j + 1}", xlabel="time [s]", ylabel="q [rad]")
        axis.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    save_figure(figure, out / "fig3_joint_configurations.png")

    if "estimate" in lcm_logs:
        figure, axis = plt.subplots(figsize=(8, 4.5))
        for j in range(lcm_logs["estimate"].shape[1]):
            line = axis.plot(lcm_logs["t"], lcm_logs["estimate"][:, j], label=f"joint {j + 1}")[0]
            axis.plot(
                logs["direct"]["t"], logs["direct"]["estimate"][:, j], "--", color=line.get_color(), linewidth=0.8
            )
        if config.controller in studies.FULL_PARAMETER_CONTROLLERS:
            for bound in config.rotor_bounds or ():
                axis.axhline(bound, color="k", linestyle=":", linewidth=0.8)
            ylabel = "rotor estimate a_hat [kg m^2]" + (
                f" (bounds {config.rotor_bounds}: dotted)" if config.rotor_bounds else ""
            )
        else:
            axis.axhline(config.beta, color="k", linestyle=":", linewidth=0.8, label=f"beta = {config.beta:g}")
            ylabel = "estimate a_hat [kg m^2]"
        axis.set(
            xlabel="time [s]", ylabel=ylabel, title=f"Estimates: LCM loop (solid), direct diagram (dashed), {title}"
        )
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7, ncol=2)
        save_figure(figure, out / "fig4_estimates.png")

    figure, axes = plt.subplots(2, (n + 1) // 2, figsize=(14, 6), sharex=True)
    for j, axis in enumerate(axes.flat):
        if j >= n:
            axis.axis("off")
            continue
        axis.plot(lcm_logs["t"], lcm_logs["torque"][:, j], color="tab:green", label="law's torque")
        axis.plot(lcm_logs["t"], lcm_logs["command"][:, j], color="tab:purple", label="command sent (law - g(q_s))")
        axis.plot(
            lcm_logs["t"],
            lcm_logs["applied_torque"][:, j],
            "--",
            color="k",
            linewidth=0.8,
            label="applied by the driver (+ g(q))",
        )
        axis.set(title=f"joint {j + 1}", xlabel="time [s]", ylabel="torque [N m]")
        axis.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    save_figure(figure, out / "fig5_torques.png")

    if realtime_runs:
        figure, axis = plt.subplots(figsize=(8, 4.5))
        for label, (_period, run) in realtime_runs.items():
            lateness = np.sort(run.command_lateness) * 1e3
            axis.semilogx(
                np.maximum(lateness, 1e-3),
                np.arange(1, lateness.size + 1) / lateness.size,
                label=f"{label} (rate {run.realtime_rate:.3f})",
            )
        for period in sorted({period for period, _ in realtime_runs.values()}):
            axis.axvline(period * 1e3, color="0.5", linestyle="--", linewidth=0.8)
            axis.text(period * 1e3, 0.02, f" T = {period * 1e3:g} ms", fontsize=7, color="0.4")
        axis.set(
            xlabel="command lateness against the real-time schedule [ms] (floored at 1 us)",
            ylabel="fraction of commands",
            title="Real-time pacing of the LCM loop (station and controller in one process)",
        )
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=8)
        save_figure(figure, out / "fig6_realtime_lateness.png")


def format_time(value) -> str:
    """A settling time for the report.

    Args:
        value: the time [s], or None.

    Returns:
        ``"never"`` or the time in seconds.
    """
    return "never" if value is None else f"{value:.3f} s"


def _d(value) -> str:
    return "–" if value is None else f"{value * 1e3:+.0f} ms"


def _law_parameters(config: LcmLoopConfig) -> str:
    """The adaptation settings of ``config``'s law, as the report states them."""
    if config.controller in studies.FULL_PARAMETER_CONTROLLERS:
        rate = "0.2 nepers per sample" if config.max_rate is None else f"{config.max_rate:g} nepers/s"
        return f"gamma = {config.parameter_gain:g}, trust region {rate}, rotor bounds {config.rotor_bounds} kg m^2"
    return f"L_m = {config.adaptation_gain:g}, beta = {config.beta:g}"


def _timing_row(label: str, paced: dict, unpaced_rate: float, others, attempts: int) -> str:
    late, interval = paced["command_lateness_ms"], paced["command_interval_error_ms"]
    return (
        f"| {label} | {paced['achieved_realtime_rate']:.4f} | {unpaced_rate:.2f} | "
        f"{late['p50']:.3f} / {late['p99']:.3f} / {late['max']:.3f} | {interval['p50']:.3f} / {interval['p99']:.3f} / {interval['max']:.3f} | "
        f"{paced['commands_later_than_one_period']} of {paced['commands']} | {'–' if others is None else format(others, '.2f')} ({attempts}) |"
    )


def report(config, results, arguments) -> str:
    """``REPORT.md``: the LCM loop against the direct diagrams and, with ``--realtime``, the pacing tables.

    Args:
        config: the LCM programs' config.
        results: the program's ``results.json`` content.
        arguments: the program's command-line arguments (``realtime``, ``smoke``).

    Returns:
        The Markdown text.
    """
    main, compare = results["lcm"], results["differences"]
    rows = [
        ("LCM loop (Python law)", main),
        *([("LCM loop (compiled law)", results["lcm_compiled"])] if "lcm_compiled" in results else []),
        ("direct diagram", results["direct"]),
        ("direct diagram + one-sample delay", results["direct_delayed"]),
    ]
    command = (
        "python experiments/lcm_loop.py"
        + (" --realtime" if arguments.realtime else "")
        + (" --smoke" if arguments.smoke else "")
    )
    lines = [
        "# The set-point task over Drake's iiwa LCM interface (generated by experiments/lcm_loop.py)",
        "",
        f"`{command}`. The ACPP paper's set-point task on the {arms.arm_name(config.model)} (true plant: links + "
        f"{'the Ott 2008 reflected rotor inertia' if config.model == 'lbr4p' else 'the reflected rotor inertia of its file or spec'}), "
        f"{config.controller} with K_p = {config.kp:g}, K_v = {config.kv:g}, alpha = {config.alpha:g}, {_law_parameters(config)}, "
        f"T = {config.period * 1e3:g} ms, {config.duration:g} s. LCM loop: station (Drake's SimIiwaDriver "
        f"in torque-only mode, status every {hardware.STATUS_PERIOD * 1e3:g} ms) and controller (watchdog {config.watchdog_timeout:g} s) in one "
        "Simulator over memq://; the direct runs use the same law from the same spec.",
        "",
        "| run | final error [rad] | settling 1e-3 | settling 1e-6 |",
        "|---|---|---|---|",
        *[
            f"| {name} | {entry['final_error_norm']:.3g} | {format_time(entry['settling_time_1e-3'])} | {format_time(entry['settling_time_1e-6'])} |"
            for name, entry in rows
        ],
        "",
        f"- Settling to 1e-3, LCM loop minus direct: {_d(compare['lcm_minus_direct']['settling_time_1e-3_s'])}; minus the direct "
        f"diagram with a one-sample delay: {_d(compare['lcm_minus_direct_delayed']['settling_time_1e-3_s'])}; the delay alone changes it by "
        f"{_d(compare['direct_delayed_minus_direct']['settling_time_1e-3_s'])} (settling times are log samples, {config.period * 1e3:g} ms apart).",
        f"- Largest joint difference over the run: {compare['lcm_minus_direct']['max_abs_q_difference']:.2g} rad from the direct diagram, "
        f"{compare['lcm_minus_direct_delayed']['max_abs_q_difference']:.2g} rad from the delayed one (the driver evaluates the gravity "
        "term at the current q, not at the sampled one).",
        f"- Messages published {main['messages_published']}, received {main['messages_received']}, decode errors "
        f"{main['decode_errors']}; watchdog trips: {main['watchdog_trips']}.",
        f"- Unpaced, this set-point run of the one-process loop ran at {main['unpaced']['achieved_realtime_rate']:.2f}x real time (Python law)"
        + (
            f", {results['lcm_compiled']['unpaced']['achieved_realtime_rate']:.2f}x (compiled)"
            if "lcm_compiled" in results
            else ""
        )
        + ".",
    ]
    if "lcm_compiled_minus_lcm" in compare:
        lines.append(
            f"- Compiled law against the Python law over LCM: largest joint difference {compare['lcm_compiled_minus_lcm']['max_abs_q_difference']:.2g} rad."
        )
    if results["realtime"] is not None:
        lines += [
            "",
            f"## Real time ({results['realtime']['duration']:g} s per run, station and controller in one process, "
            f"{os.cpu_count()} cores, 1-minute load average {results['realtime']['load_average_before']:.2f} before the first run)",
            "",
            "Lateness: each command's wall-clock time on the bus minus its stamp, relative to the earliest (0 = on the best-aligned "
            "real-time schedule); interval error: |time between consecutive commands - T|; other processes: the CPU the "
            f"machine's other processes used meanwhile (/proc/stat), in cores: a paced run is made up to "
            f"{config.realtime_attempts} times, until they used at most {config.quiet_cores:g} core; the quietest attempt is kept.",
            "",
            "| law, rate | achieved rate | unpaced rate | lateness p50 / p99 / max [ms] | interval error p50 / p99 / max [ms] | later than T | other processes [cores] (attempts) |",
            "|---|---|---|---|---|---|---|",
        ]
        for label, entry in results["realtime"]["runs"].items():
            lines.append(
                _timing_row(
                    label,
                    entry["paced"],
                    entry["unpaced_realtime_rate"],
                    entry["other_processes_cpu_cores"],
                    entry["attempts"],
                )
            )
        lines += [
            "",
            "The controller alone, its station replaced by a scripted driver that answers its commands with the status "
            "of the arm at rest at q_d every 5 ms (the cost of the controller's process by itself: its Simulator, LCM and law):",
            "",
            "| law, rate | achieved rate | unpaced rate | lateness p50 / p99 / max [ms] | interval error p50 / p99 / max [ms] | later than T | other processes [cores] (attempts) |",
            "|---|---|---|---|---|---|---|",
        ]
        for label, entry in results["realtime"]["runs"].items():
            alone = entry["controller_alone"]
            lines.append(
                _timing_row(
                    label,
                    alone["paced"],
                    alone["unpaced_realtime_rate"],
                    alone["other_processes_cpu_cores"],
                    alone["attempts"],
                )
            )
    lines.append("")
    return "\n".join(lines)
