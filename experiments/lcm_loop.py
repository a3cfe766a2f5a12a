"""The ACPP paper's set-point task on the LBR4+ over Drake's iiwa LCM interface: the simulated station and the
LCM controller in one process over an in-memory LCM (memq://), against the direct diagram.

The law (ACPP by default) runs behind acpp_drake.lcm.build_lcm_controller; the station
(acpp_drake.lcm.build_lcm_station) is the library's true plant behind Drake's SimIiwaDriver, publishing
status every 5 ms. The same law is also run, from the same spec, in the direct diagram
(acpp_drake.diagrams.build_joint_space_loop) and in the direct diagram with a one-sample measurement delay
(PlantEffects(delay=True)), the LCM loop's timing; and compiled (acpp_drake.compiled). With --realtime the
loop is also paced at real time (Simulator.set_target_realtime_rate(1)) for each law (Python, compiled) at
each of realtime_periods (200 Hz and 1 kHz): achieved rate, and the wall-clock lateness of every command.
Writes to --out: results.json, REPORT.md, fig*.png, config.yaml, logs/*.npz and, with --meshcat,
replay_lcm.html.

    python experiments/lcm_loop.py [--config FILE] [--out DIR] [--smoke] [--meshcat] [--realtime]
"""

import contextlib
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.lcm import DrakeLcm  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from acpp_drake import cli, lcm, runs  # noqa: E402
from acpp_drake.compiled import COMPILABLE  # noqa: E402
from acpp_drake.config import dump_config  # noqa: E402
from acpp_drake.lcm_config import LcmLoopConfig, check_config, controller_options, law_spec, make_law, station_options, timing  # noqa: E402
from acpp_drake.diagrams import write_replay  # noqa: E402
from acpp_drake.metrics import joint_space_summary  # noqa: E402
from acpp_drake.plant_effects import PlantEffects  # noqa: E402
from acpp_drake.validation import positive_scalar  # noqa: E402

PROGRAM = "lcm_loop.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "lcm_loop.yaml"


def prepare(argv=None):
    def extra(parser):
        parser.add_argument("--realtime", action="store_true", help="also pace the loop at real time and report the achieved rate and the commands' timing")

    arguments, config = cli.load_experiment(LcmLoopConfig, DEFAULT_CONFIG, "out/lcm_loop", __doc__.splitlines()[0], argv, extra)
    check_config(config)
    if config.duration < 10 * config.period:
        raise ValueError(f"duration: must be at least 10 sampling periods, got {config.duration:g} s")
    if arguments.smoke:
        config.realtime_duration = min(config.realtime_duration, config.duration)
    positive_scalar(config.realtime_duration, "realtime_duration")
    if config.realtime_attempts < 1:
        raise ValueError(f"realtime_attempts: must be >= 1, got {config.realtime_attempts}")
    if not config.quiet_cores >= 0:
        raise ValueError(f"quiet_cores: must be >= 0, got {config.quiet_cores!r}")
    if arguments.realtime and not config.realtime_periods:
        raise ValueError("realtime_periods: needs at least one period for --realtime")
    for i, period in enumerate(config.realtime_periods):
        with cli.config_keys({"period": f"realtime_periods[{i}]", "watchdog_timeout": "watchdog_timeout"}):
            lcm.StatusWatchdog(len(config.q0), positive_scalar(period, "period"), config.watchdog_timeout)
            make_law(config, False, period)
    return config, arguments


def run_lcm(config: LcmLoopConfig, compiled: bool, period: float, duration: float, realtime: bool) -> lcm.LcmRun:
    """One run of the LCM loop (a fresh memq:// bus)."""
    loop = lcm.build_lcm_loop(make_law(config, compiled, period), np.array(config.q_d), station_options=station_options(config), **controller_options(config))
    return lcm.simulate_lcm_loop(loop, np.array(config.q0), duration, accuracy=config.accuracy, target_realtime_rate=1.0 if realtime else None)


def run_controller_alone(config: LcmLoopConfig, compiled: bool, period: float, duration: float, realtime: bool) -> dict:
    """The LCM controller with no station: what the controller's process costs by itself. On its memq:// bus a
    scripted driver answers the commands with the status of the arm held at the target q_d (at rest there the
    law computes everything it does in the loop, while its estimates stay put: held at q0, a full-parameter law's
    estimates would be driven open loop until its divergence guard stops it), one every status period (as
    a driver reports every cycle); the timing of the commands as :func:`timing` gives it."""
    bus = DrakeLcm("memq://")
    controller = lcm.build_lcm_controller(make_law(config, compiled, period), bus, np.array(config.q_d), **controller_options(config))
    tap = lcm.LcmTap(bus, len(config.q0), config.status_channel, config.command_channel)
    held, every, answered = np.concatenate([config.q_d, np.zeros(len(config.q_d))]), max(1, round(lcm.STATUS_PERIOD / period)), []

    def driver(data: bytes) -> None:
        answered.append(data)
        if len(answered) % every == 0:
            bus.Publish(config.status_channel, lcm.status_message(held[: len(config.q0)], held[len(config.q0):], len(answered) * period * 1e6))

    bus.Subscribe(config.command_channel, driver)
    bus.Publish(config.status_channel, lcm.status_message(held[: len(config.q0)], held[len(config.q0):], 0))
    simulator = Simulator(controller)
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    with lcm.frozen_garbage() if realtime else contextlib.nullcontext():
        start = time.perf_counter()
        simulator.Initialize()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - start
    entry = timing(simulator.get_actual_realtime_rate(), wall, *lcm.command_timing(tap.messages[config.command_channel]), period)
    return entry | {"watchdog_trips": int(controller.watchdog_report(simulator.get_context())["tripped"])}


def busy_cpu_seconds() -> float | None:
    """CPU seconds every process of this machine has used since boot (Linux's /proc/stat), or None."""
    try:
        fields = [float(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None
    return (sum(fields[:8]) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")  # less idle and iowait


def quietest(measure, config: LcmLoopConfig, label: str):
    """``(result, other processes' CPU [cores], attempts)``: ``measure()`` (a paced run) made up to
    ``realtime_attempts`` times, until the machine's other processes used at most ``quiet_cores`` meanwhile;
    the quietest attempt is kept (a loaded machine's pacing is not the loop's)."""
    attempts = []
    while len(attempts) < config.realtime_attempts:
        busy, own, wall = busy_cpu_seconds(), time.process_time(), time.perf_counter()
        result = measure()
        wall, own = time.perf_counter() - wall, time.process_time() - own
        others = None if busy is None else max(0.0, (busy_cpu_seconds() - busy - own) / wall)
        attempts.append((others, result))
        print(f"{PROGRAM}: real time, {label}, {config.realtime_duration:g} s: other processes "
              f"{'?' if others is None else format(others, '.2f')} cores")  # fmt: skip
        if others is None or others <= config.quiet_cores:
            break
    others, result = min(attempts, key=lambda attempt: attempt[0] or 0.0)
    return result, others, len(attempts)


def run_timing(run: lcm.LcmRun, period: float) -> dict:
    return timing(run.realtime_rate, run.wall_time, run.command_lateness, run.command_intervals, period)


def summary(run_logs: dict, q_d: np.ndarray, beta: float) -> dict:
    entry = joint_space_summary(run_logs, q_d, beta if "estimate" in run_logs else None)
    return {key: entry[key] for key in ("final_error_norm", "settling_time_1e-3", "settling_time_1e-6", "max_abs_torque")} | (
        {"final_estimate": entry["final_estimate"], "min_estimate": entry["min_estimate"]} if "estimate" in entry else {}
    )


def difference(a: dict, b: dict) -> dict:
    """Settling time of ``a`` minus that of ``b`` (None where either never settles)."""
    settle = {}
    for key in ("settling_time_1e-3", "settling_time_1e-6"):
        ta, tb = a[key], b[key]
        settle[key] = None if ta is None or tb is None else float(ta - tb)
    return settle


def lcm_entry(run: lcm.LcmRun, q_d, beta) -> dict:
    return {
        **summary(run.logs, q_d, beta),
        "messages_published": run.messages_published,
        "messages_received": run.messages_received,
        "decode_errors": run.decode_errors,
        "watchdog_trips": int(run.watchdog["tripped"]),
        "watchdog": run.watchdog,
        "faults": [fault.as_dict() for fault in run.faults],
        "rate_limited_samples": run.rate_limited_samples,
        "max_abs_command": [float(x) for x in np.abs(run.logs["command"]).max(axis=0)],
        "max_abs_applied_torque": [float(x) for x in np.abs(run.logs["applied_torque"]).max(axis=0)],
        "unpaced": {"achieved_realtime_rate": float(run.realtime_rate), "wall_time_s": float(run.wall_time)},
    }


def execute(prepared) -> None:
    config, arguments = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    q_d = np.array(config.q_d)
    print(f"{PROGRAM}: direct diagram, without and with a one-sample delay, on {config.workers} processes")
    direct_specs = [law_spec(config, name="direct"), law_spec(config, effects=PlantEffects(delay=True), name="direct_delayed")]
    direct = runs.execute_all(direct_specs, workers=config.workers)
    print(f"{PROGRAM}: LCM loop over memq://, {config.controller} at T = {config.period * 1e3:g} ms, {config.duration:g} s")
    python_run = run_lcm(config, False, config.period, config.duration, realtime=False)
    compiled_run = run_lcm(config, True, config.period, config.duration, realtime=False) if isinstance(make_law(config, False), COMPILABLE) else None
    logs = {"lcm": python_run.logs, **direct}
    if compiled_run is not None:
        logs["lcm_compiled"] = compiled_run.logs

    main = lcm_entry(python_run, q_d, config.beta)
    results = {
        "final_error_norm": main["final_error_norm"],
        "settling_time_1e-3": main["settling_time_1e-3"],
        "messages_received": main["messages_received"],
        "messages_published": main["messages_published"],
        "watchdog_trips": main["watchdog_trips"],
        "task": {"controller": config.controller, "period": config.period, "duration": config.duration,
                 "status_period": lcm.STATUS_PERIOD, "phase": lcm.PHASE, "q0": list(config.q0), "q_d": list(config.q_d)},
        "lcm": main,
        "direct": summary(direct["direct"], q_d, config.beta),
        "direct_delayed": summary(direct["direct_delayed"], q_d, config.beta),
    }  # fmt: skip
    compare = {}
    for name in ("direct", "direct_delayed"):
        other = direct[name]
        compare[f"lcm_minus_{name}"] = {
            **{f"{key}_s": value for key, value in difference(main, results[name]).items()},
            "max_abs_q_difference": float(np.abs(python_run.logs["q"] - other["q"]).max()),
            "final_q_difference_norm": float(np.linalg.norm(python_run.logs["q"][-1] - other["q"][-1])),
            "max_abs_torque_difference": float(np.abs(python_run.logs["torque"] - other["torque"]).max()),
        }
    compare["direct_delayed_minus_direct"] = {f"{key}_s": value for key, value in difference(results["direct_delayed"], results["direct"]).items()}
    if compiled_run is not None:
        results["lcm_compiled"] = lcm_entry(compiled_run, q_d, config.beta)
        compare["lcm_compiled_minus_lcm"] = {
            "max_abs_q_difference": float(np.abs(compiled_run.logs["q"] - python_run.logs["q"]).max()),
            "max_abs_torque_difference": float(np.abs(compiled_run.logs["torque"] - python_run.logs["torque"]).max()),
        }
    results["differences"] = compare
    results["realtime"] = None
    realtime_runs = {}
    if arguments.realtime:
        results["realtime"] = {"duration": config.realtime_duration, "load_average_before": os.getloadavg()[0], "runs": {}}
        laws = [False, True] if compiled_run is not None else [False]
        for period in config.realtime_periods:
            for compiled in laws:
                label = f"{'compiled' if compiled else 'python'}_{1 / period:g}hz"
                loop_run = lambda: run_lcm(config, compiled, period, config.realtime_duration, realtime=True)  # noqa: E731
                paced, others, attempts = quietest(loop_run, config, f"{label}, station and controller")
                alone_run = lambda: run_controller_alone(config, compiled, period, config.realtime_duration, realtime=True)  # noqa: E731
                alone, alone_others, alone_attempts = quietest(alone_run, config, f"{label}, controller alone")
                unpaced = run_lcm(config, compiled, period, config.realtime_duration, realtime=False)
                realtime_runs[label] = (period, paced)
                results["realtime"]["runs"][label] = {
                    "period": period,
                    "paced": run_timing(paced, period),
                    "other_processes_cpu_cores": others,
                    "attempts": attempts,
                    "unpaced_realtime_rate": float(unpaced.realtime_rate),
                    "final_error_norm": summary(paced.logs, q_d, config.beta)["final_error_norm"],
                    "settling_time_1e-3": summary(paced.logs, q_d, config.beta)["settling_time_1e-3"],
                    "same_logs_as_unpaced": bool(all(np.array_equal(paced.logs[k], unpaced.logs[k]) for k in paced.logs)),
                    "watchdog_trips": int(paced.watchdog["tripped"]),
                    "messages_published": paced.messages_published,
                    "controller_alone": {
                        "paced": alone,
                        "other_processes_cpu_cores": alone_others,
                        "attempts": alone_attempts,
                        "unpaced_realtime_rate": run_controller_alone(config, compiled, period, config.realtime_duration, realtime=False)["achieved_realtime_rate"],
                    },
                }

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in logs.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    figures(logs, q_d, config, realtime_runs, out)
    if arguments.meshcat:
        write_replay(config.model, python_run.logs["t"], python_run.logs["q"], out / "replay_lcm.html")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results, arguments), encoding="utf-8")
    trips = "no watchdog trip" if not results["watchdog_trips"] else f"WATCHDOG TRIPPED at t = {main['watchdog']['trip_time']:.6g} s"
    print(
        f"{PROGRAM}: final |q - q_d| = {results['final_error_norm']:.3g} rad, settling (1e-3) {_t(results['settling_time_1e-3'])} "
        f"(direct {_t(results['direct']['settling_time_1e-3'])}), {trips}; wrote {out} in {time.perf_counter() - start:.1f} s"
    )
    if python_run.faults:  # a fault-free station: a latched fault is a failed run
        raise RuntimeError(f"fault latched: {python_run.faults[0].describe()}")


LABELS = {
    "lcm": "LCM loop (Python law)",
    "lcm_compiled": "LCM loop (compiled law)",
    "direct": "direct diagram",
    "direct_delayed": "direct diagram + one-sample delay",
}
STYLES = {"lcm": ("tab:green", "-"), "lcm_compiled": ("black", ":"), "direct": ("tab:blue", "--"), "direct_delayed": ("tab:orange", "-.")}


def _save(figure, path: Path) -> None:
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def figures(logs: dict, q_d: np.ndarray, config: LcmLoopConfig, realtime_runs: dict, out: Path) -> None:
    title = f"{config.controller.upper()}, T = {config.period * 1e3:g} ms"
    figure, axis = plt.subplots(figsize=(8, 4.5))
    for name, run_logs in logs.items():
        color, style = STYLES[name]
        axis.semilogy(run_logs["t"], np.linalg.norm(run_logs["q"] - q_d, axis=1), style, color=color, label=LABELS[name])
    axis.axhline(1e-3, color="0.5", linewidth=0.8)
    axis.set(xlabel="time [s]", ylabel="||q - q_d|| [rad]", title=f"Set-point error, {title}")
    axis.set_ylim(bottom=1e-8)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    _save(figure, out / "fig1_error_norm.png")

    figure, axis = plt.subplots(figsize=(8, 4.5))
    lcm_logs = logs["lcm"]
    for name in ("direct", "direct_delayed", "lcm_compiled"):
        if name in logs:
            color, style = STYLES[name]
            gap = np.maximum(np.abs(lcm_logs["q"] - logs[name]["q"]).max(axis=1), 1e-17)  # 0 drawn at 1e-17
            axis.semilogy(lcm_logs["t"], gap, style, color=color, label=f"LCM loop - {LABELS[name]}")
    axis.set(xlabel="time [s]", ylabel="max_j |q_j difference| [rad] (0 drawn at 1e-17)", title=f"Difference of the LCM loop from the other runs, {title}")
    axis.set_ylim(1e-17, 1.0)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    _save(figure, out / "fig2_difference_from_direct.png")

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
    _save(figure, out / "fig3_joint_configurations.png")

    if "estimate" in lcm_logs:
        figure, axis = plt.subplots(figsize=(8, 4.5))
        for j in range(lcm_logs["estimate"].shape[1]):
            line = axis.plot(lcm_logs["t"], lcm_logs["estimate"][:, j], label=f"joint {j + 1}")[0]
            axis.plot(logs["direct"]["t"], logs["direct"]["estimate"][:, j], "--", color=line.get_color(), linewidth=0.8)
        axis.axhline(config.beta, color="k", linestyle=":", linewidth=0.8, label=f"beta = {config.beta:g}")
        axis.set(xlabel="time [s]", ylabel="estimate a_hat [kg m^2]", title=f"Estimates: LCM loop (solid), direct diagram (dashed), {title}")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7, ncol=2)
        _save(figure, out / "fig4_estimates.png")

    figure, axes = plt.subplots(2, (n + 1) // 2, figsize=(14, 6), sharex=True)
    for j, axis in enumerate(axes.flat):
        if j >= n:
            axis.axis("off")
            continue
        axis.plot(lcm_logs["t"], lcm_logs["torque"][:, j], color="tab:green", label="law's torque")
        axis.plot(lcm_logs["t"], lcm_logs["command"][:, j], color="tab:purple", label="command sent (law - g(q_s))")
        axis.plot(lcm_logs["t"], lcm_logs["applied_torque"][:, j], "--", color="k", linewidth=0.8, label="applied by the driver (+ g(q))")
        axis.set(title=f"joint {j + 1}", xlabel="time [s]", ylabel="torque [N m]")
        axis.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    _save(figure, out / "fig5_torques.png")

    if realtime_runs:
        figure, axis = plt.subplots(figsize=(8, 4.5))
        for label, (period, run) in realtime_runs.items():
            lateness = np.sort(run.command_lateness) * 1e3
            axis.semilogx(np.maximum(lateness, 1e-3), np.arange(1, lateness.size + 1) / lateness.size, label=f"{label} (rate {run.realtime_rate:.3f})")
        for period in sorted({period for period, _ in realtime_runs.values()}):
            axis.axvline(period * 1e3, color="0.5", linestyle="--", linewidth=0.8)
            axis.text(period * 1e3, 0.02, f" T = {period * 1e3:g} ms", fontsize=7, color="0.4")
        axis.set(xlabel="command lateness against the real-time schedule [ms] (floored at 1 us)", ylabel="fraction of commands",
                 title="Real-time pacing of the LCM loop (station and controller in one process)")  # fmt: skip
        axis.grid(alpha=0.3, which="both")
        axis.legend(fontsize=8)
        _save(figure, out / "fig6_realtime_lateness.png")


def _t(value) -> str:
    return "never" if value is None else f"{value:.3f} s"


def _d(value) -> str:
    return "–" if value is None else f"{value * 1e3:+.0f} ms"


def _timing_row(label: str, paced: dict, unpaced_rate: float, others, attempts: int) -> str:
    late, interval = paced["command_lateness_ms"], paced["command_interval_error_ms"]
    return (
        f"| {label} | {paced['achieved_realtime_rate']:.4f} | {unpaced_rate:.2f} | "
        f"{late['p50']:.3f} / {late['p99']:.3f} / {late['max']:.3f} | {interval['p50']:.3f} / {interval['p99']:.3f} / {interval['max']:.3f} | "
        f"{paced['commands_later_than_one_period']} of {paced['commands']} | {'–' if others is None else format(others, '.2f')} ({attempts}) |"
    )


def report(config, results, arguments) -> str:
    main, compare = results["lcm"], results["differences"]
    rows = [
        ("LCM loop (Python law)", main),
        *([("LCM loop (compiled law)", results["lcm_compiled"])] if "lcm_compiled" in results else []),
        ("direct diagram", results["direct"]),
        ("direct diagram + one-sample delay", results["direct_delayed"]),
    ]
    command = "python experiments/lcm_loop.py" + (" --realtime" if arguments.realtime else "") + (" --smoke" if arguments.smoke else "")
    lines = [
        "# The set-point task over Drake's iiwa LCM interface (generated by experiments/lcm_loop.py)",
        "",
        f"`{command}`. The ACPP paper's set-point task on the LBR4+ (true plant: links + the Ott 2008 reflected rotor inertia), "
        f"{config.controller} with K_p = {config.kp:g}, K_v = {config.kv:g}, alpha = {config.alpha:g}, L_m = {config.adaptation_gain:g}, "
        f"beta = {config.beta:g}, T = {config.period * 1e3:g} ms, {config.duration:g} s. LCM loop: station (Drake's SimIiwaDriver "
        f"in torque-only mode, status every {lcm.STATUS_PERIOD * 1e3:g} ms) and controller (watchdog {config.watchdog_timeout:g} s) in one "
        "Simulator over memq://; the direct runs use the same law from the same spec.",
        "",
        "| run | final error [rad] | settling 1e-3 | settling 1e-6 |",
        "|---|---|---|---|",
        *[f"| {name} | {entry['final_error_norm']:.3g} | {_t(entry['settling_time_1e-3'])} | {_t(entry['settling_time_1e-6'])} |" for name, entry in rows],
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
        + (f", {results['lcm_compiled']['unpaced']['achieved_realtime_rate']:.2f}x (compiled)" if "lcm_compiled" in results else "") + ".",
    ]
    if "lcm_compiled_minus_lcm" in compare:
        lines.append(f"- Compiled law against the Python law over LCM: largest joint difference {compare['lcm_compiled_minus_lcm']['max_abs_q_difference']:.2g} rad.")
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
            lines.append(_timing_row(label, entry["paced"], entry["unpaced_realtime_rate"], entry["other_processes_cpu_cores"], entry["attempts"]))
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
            lines.append(_timing_row(label, alone["paced"], alone["unpaced_realtime_rate"], alone["other_processes_cpu_cores"], alone["attempts"]))
    lines.append("")
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
