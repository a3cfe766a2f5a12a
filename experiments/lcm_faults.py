"""The hardware path under faults: the ACPP set-point task over memq:// at T = 5 ms with a lossy status link
(acpp_drake.hardware.lossy_link) against the controller's checks and watchdog (acpp_drake.hardware.safety).

Runs, each a seeded acpp_drake.hardware.loop.LcmLoopRun on worker processes: the fault-free loop; each drop rate x seed
and each max_delay x seed (statuses held back 0 ... max_delay periods, in order), with settling time and final
error against the fault-free loop, watchdog trips and faults; one run per corruption kind at corrupt_at, from rest at q_d
(the arm settled), with the latch time and how still the damped stop holds the arm after; the same corruption
while the arm moves, with the stop's time and distance against its bound; one run with an outage of outage_duration at outage_start (the watchdog's trip). Every command of every run
is checked finite and within the effort limits. Writes to --out: results.json, REPORT.md, fig1_settling.png,
fig2_latch.png, config.yaml, logs/*.npz and, with --meshcat, replay_corrupt_while_moving.html.

    python experiments/lcm_faults.py [--config FILE] [--out DIR] [--smoke] [--meshcat]
"""

import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from acpp_drake import arms, cli, hardware, studies
from acpp_drake.config import dump_config
from acpp_drake.hardware.config import LcmLoopConfig, check_config, controller_options, law_spec
from acpp_drake.hardware.lossy_link import CORRUPTIONS, LinkFaults, first_status_at_or_after
from acpp_drake.recording import write_replay

PROGRAM = "lcm_faults.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "lcm_faults.yaml"


@dataclass
class LcmFaultsConfig(LcmLoopConfig):
    """lcm_loop.py's task and controller, and the faults to study (fractions, status periods, s)."""

    drop_rates: list[float] = field(default_factory=lambda: [0.0, 0.01, 0.05, 0.1, 0.2])
    max_delays: list[int] = field(default_factory=lambda: [1, 2, 3])
    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    corrupt_at: float = 1.0
    outage_start: float = 1.0
    outage_duration: float = 0.2
    event_duration: float = 2.0  # the corruption and outage runs' length; they start at rest at q_d (the arm settled)
    duration: float = 12.0


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        LcmFaultsConfig, DEFAULT_CONFIG, "out/lcm_faults", __doc__.splitlines()[0], argv
    )
    if arguments.smoke:
        config.corrupt_at = config.outage_start = min(config.corrupt_at, config.duration / 2)
        config.event_duration = min(config.event_duration, config.duration)
        config.drop_rates, config.max_delays, config.seeds = [0.0, 0.05], config.max_delays[:1], config.seeds[:1]
    check_config(config)
    for name, key in (("drop_rates", "drop"), ("max_delays", "max_delay"), ("seeds", "seed")):
        if not getattr(config, name):
            raise ValueError(f"{name}: needs at least one entry")
        for i, value in enumerate(getattr(config, name)):
            with cli.config_keys({key: f"{name}[{i}]"}):
                LinkFaults(**{key: value}).check()
    with cli.config_keys(
        {"outage_start": "outage_start", "outage_duration": "outage_duration", "corrupt_at": "corrupt_at"}
    ):
        LinkFaults(
            corruption="garbage",
            corrupt_at=config.corrupt_at,
            outage_start=config.outage_start,
            outage_duration=config.outage_duration,
        ).check()
    if (
        not config.corrupt_at < config.event_duration
        or not config.outage_start + config.outage_duration < config.event_duration
    ):
        raise ValueError(f"event_duration: must outlast corrupt_at and the outage, got {config.event_duration:g} s")
    return config, arguments


def specs(config: LcmFaultsConfig) -> dict[str, hardware.LcmLoopRun]:
    options = tuple(controller_options(config).items())
    law = law_spec(config)
    event_law = replace(law, q0=tuple(config.q_d), duration=config.event_duration)
    run = {"fault_free": hardware.LcmLoopRun("fault_free", law, None, options)}
    for rate in (rate for rate in config.drop_rates if rate != 0.0):
        for seed in config.seeds:
            run[f"drop_{rate:g}_seed_{seed}"] = hardware.LcmLoopRun(
                f"drop_{rate:g}_seed_{seed}", law, LinkFaults(seed=seed, drop=rate), options
            )
    for delay in config.max_delays:
        for seed in config.seeds:
            run[f"delay_{delay}_seed_{seed}"] = hardware.LcmLoopRun(
                f"delay_{delay}_seed_{seed}", law, LinkFaults(seed=seed, max_delay=delay), options
            )
    for kind in CORRUPTIONS:
        run[f"corrupt_{kind}"] = hardware.LcmLoopRun(
            f"corrupt_{kind}", event_law, LinkFaults(corruption=kind, corrupt_at=config.corrupt_at), options
        )
    moving = LinkFaults(corruption="nan_position", corrupt_at=config.corrupt_at)
    run["corrupt_while_moving"] = hardware.LcmLoopRun(
        "corrupt_while_moving", replace(law, duration=config.event_duration), moving, options
    )
    outage = LinkFaults(outage_start=config.outage_start, outage_duration=config.outage_duration)
    run["outage"] = hardware.LcmLoopRun("outage", event_law, outage, options)
    return run


def kept(logs: dict) -> dict:
    """What travels back from a worker: the logs the report and the figures read."""
    return {
        key: logs[key]
        for key in (
            "t",
            "q",
            "v",
            "command",
            "sampled_gravity",
            "faults",
            "watchdog",
            "messages",
            "link_fates",
            "stop_damping",
        )
    }


def execute(prepared) -> None:
    config, arguments = prepared
    out = cli.prepare_output_folder(arguments.out)
    start = time.perf_counter()
    q_d, status_period = np.array(config.q_d), hardware.STATUS_PERIOD
    every = specs(config)
    print(f"{PROGRAM}: {len(every)} runs of the LCM loop on {config.workers} processes")
    logs = studies.execute_all(list(every.values()), workers=config.workers, reduce=kept)
    entries = {name: every[name].summary(run_logs) for name, run_logs in logs.items()}
    base = entries["fault_free"]["settling_time_1e-3"]
    drop_rates = [float(rate) for rate in config.drop_rates]

    def seeds_of(prefix):
        return {str(seed): entries[f"{prefix}_seed_{seed}"] for seed in config.seeds}

    drops = {
        f"{rate:g}": ({"fault_free": entries["fault_free"]} if rate == 0.0 else seeds_of(f"drop_{rate:g}"))
        for rate in drop_rates
    }
    delays = {str(delay): seeds_of(f"delay_{delay}") for delay in config.max_delays}
    bad_status_time = (
        first_status_at_or_after(config.corrupt_at, status_period, hardware.PHASE) * status_period + hardware.PHASE
    )
    faults = {}
    for kind, expected in CORRUPTIONS.items():
        entry = entries[f"corrupt_{kind}"]
        fault = entry["faults"][0] if entry["faults"] else None
        faults[kind] = {
            "latch_time": None if fault is None else fault["time"],
            "fault_kind": None if fault is None else fault["kind"],
            "expected_kind": expected,
            "bad_status_time": bad_status_time,
            "latency": None if fault is None else fault["time"] - bad_status_time,
            "within_one_status_period": bool(fault is not None)
            and fault["time"] - bad_status_time <= status_period + 1e-9,
            **{
                key: entry.get(key)
                for key in (
                    "max_abs_command_after",
                    "max_motion_after",
                    "max_speed_after",
                    "watchdog_trip_time",
                    "stop_time",
                    "stop_distance",
                    "stop_distance_bound",
                )
            },
        }
    moving = entries["corrupt_while_moving"]
    outage = entries["outage"]
    bound = config.watchdog_timeout + 2 * config.period
    trip = outage["watchdog_trip_time"]
    results = {
        "task": {
            "controller": config.controller,
            "period": config.period,
            "duration": config.duration,
            "status_period": status_period,
            "watchdog_timeout": config.watchdog_timeout,
            "q0": list(config.q0),
            "q_d": list(config.q_d),
        },
        "fault_free": entries["fault_free"],
        "drop_rates": drop_rates,
        "seeds": list(config.seeds),
        "settling_time_1e-3": {
            rate: {seed: e["settling_time_1e-3"] for seed, e in per.items()} for rate, per in drops.items()
        },
        "settling_ratio_worst": {rate: _worst_ratio(per, base) for rate, per in drops.items()},
        "delays": {
            "max_delays": list(config.max_delays),
            "settling_time_1e-3": {
                d: {s: e["settling_time_1e-3"] for s, e in per.items()} for d, per in delays.items()
            },
            "settling_ratio_worst": {d: _worst_ratio(per, base) for d, per in delays.items()},
        },
        "faults": faults,
        "corrupt_while_moving": {
            key: moving.get(key)
            for key in (
                "faults",
                "max_abs_command_after",
                "max_speed_after",
                "max_motion_after",
                "stop_time",
                "stop_distance",
                "stop_distance_bound",
                "speed_at_latch",
            )
        }
        | {
            "max_abs_command_before": float(
                np.abs(
                    logs["corrupt_while_moving"]["command"][logs["corrupt_while_moving"]["t"] < config.corrupt_at]
                ).max()
            )
        },
        "outage": {
            "start": config.outage_start,
            "duration": config.outage_duration,
            "trip_time": trip,
            "trip_after_outage_start": None if trip is None else trip - config.outage_start,
            "bound": bound,
            "within_bound": trip is not None and trip - config.outage_start <= bound + 1e-9,
        },
        "watchdog_trips": {
            "drop": sum(e["watchdog_trip_time"] is not None for per in drops.values() for e in per.values()),
            "delay": sum(e["watchdog_trip_time"] is not None for per in delays.values() for e in per.values()),
            "corruption": sum(f["watchdog_trip_time"] is not None for f in faults.values()),
            "outage": int(trip is not None),
        },
        "faults_latched": {
            "drop": sum(bool(e["faults"]) for per in drops.values() for e in per.values()),
            "delay": sum(bool(e["faults"]) for per in delays.values() for e in per.values()),
        },
        "non_finite_commands": sum(e["non_finite_commands"] for e in entries.values()),
        "commands_over_limits": sum(e["commands_over_limits"] for e in entries.values()),
        "runs": entries,
        "wall_time_s": time.perf_counter() - start,
    }
    figures(logs, config, results, q_d, out)
    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in logs.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    if arguments.meshcat:
        write_replay(
            config.model,
            logs["corrupt_while_moving"]["t"],
            logs["corrupt_while_moving"]["q"],
            out / "replay_corrupt_while_moving.html",
        )
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(report(config, results, arguments), encoding="utf-8")
    worst = results["settling_ratio_worst"].get("0.05")
    print(
        f"{PROGRAM}: fault-free settling {_t(base)}; at 5 % drop worst {worst if worst is None else f'{worst:.3f}'} x; "
        f"{sum(f['within_one_status_period'] for f in faults.values())}/{len(faults)} corruptions latched within one status period; "
        f"outage trip {_t(results['outage']['trip_after_outage_start'])} after its start; wrote {out} in {results['wall_time_s']:.0f} s"
    )


def _worst_ratio(per_seed: dict, base) -> float | None:
    times = [entry["settling_time_1e-3"] for entry in per_seed.values()]
    return None if base is None or any(t is None for t in times) else max(times) / base


def _t(value) -> str:
    return "never" if value is None else f"{value:.3f} s"


def figures(logs: dict, config: LcmFaultsConfig, results: dict, q_d: np.ndarray, out: Path) -> None:
    base = results["fault_free"]["settling_time_1e-3"]
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for axis, (label, xs, table) in zip(
        axes,
        (
            ("status drop rate [%]", results["drop_rates"], results["settling_time_1e-3"]),
            ("max delay [status periods]", results["delays"]["max_delays"], results["delays"]["settling_time_1e-3"]),
        ),
    ):
        for x, key in zip(xs, table):
            values = [v for v in table[key].values() if v is not None]
            scale = 100.0 if label.startswith("status drop") else 1.0
            axis.plot([x * scale] * len(values), values, "o", color="tab:blue", alpha=0.7)
        if base is not None:
            axis.axhline(base, color="k", linewidth=0.8, label=f"fault-free {base:.2f} s")
            axis.axhspan(0.9 * base, 1.1 * base, color="tab:green", alpha=0.15, label="within 10 %")
        axis.set(
            xlabel=label,
            title=f"Settling to 1e-3 rad, {len(results['seeds'])} seeds",
            xticks=[x * (100.0 if label.startswith("status drop") else 1.0) for x in xs],
        )
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    axes[0].set_ylabel("settling time [s]")
    figure.tight_layout()
    figure.savefig(out / "fig1_settling.png", dpi=110)
    plt.close(figure)

    figure, axes = plt.subplots(2, 1, figsize=(9, 7))
    start = max(0.0, config.corrupt_at - 0.5)
    for kind, fault in results["faults"].items():
        run_logs = logs[f"corrupt_{kind}"]
        window = run_logs["t"] >= start
        error = np.maximum(np.linalg.norm(run_logs["q"][window] - q_d, axis=1), 1e-12)
        axes[0].semilogy(run_logs["t"][window], error, label=f"{kind} ({fault['fault_kind']})")
        axes[1].plot(run_logs["t"][window], np.linalg.norm(run_logs["command"][window], axis=1), label=kind)
    for name, style, label in (
        ("corrupt_while_moving", "m-", "nan_position while moving"),
        ("outage", "k--", "outage (watchdog)"),
    ):
        run_logs = logs[name]
        window = run_logs["t"] >= max(0.0, config.outage_start - 0.5)
        axes[1].plot(run_logs["t"][window], np.linalg.norm(run_logs["command"][window], axis=1), style, label=label)
    moving = logs["corrupt_while_moving"]
    window = moving["t"] >= start
    axes[0].semilogy(
        moving["t"][window],
        np.linalg.norm(moving["q"][window] - q_d, axis=1),
        "m-",
        label="nan_position while moving (from q0)",
    )
    latch = results["faults"]["nan_position"]["latch_time"]
    for axis in axes:
        axis.axvline(config.corrupt_at, color="tab:red", linestyle=":", label="first corrupted status due")
        if latch is not None:
            axis.axvline(latch, color="k", linewidth=0.8, label="latch")
        axis.grid(alpha=0.3, which="both")
    axes[0].set(
        ylabel="||q - q_d|| [rad] (0 drawn at 1e-12)",
        title="Joint error around the corrupted status: from rest at q_d it stays 0; moving, the damped stop holds it",
    )
    axes[1].set(
        xlabel="time [s]",
        ylabel="||command|| [N m]",
        title="Command sent: the damped stop from the latch (zero from rest; on the driver's gravity compensation)",
    )
    axes[0].legend(fontsize=6, ncol=2)
    axes[1].legend(fontsize=6, ncol=2)
    figure.tight_layout()
    figure.savefig(out / "fig2_latch.png", dpi=110)
    plt.close(figure)


def report(config: LcmFaultsConfig, results: dict, arguments) -> str:
    base = results["fault_free"]
    lines = [
        "# The hardware path under faults (generated by experiments/lcm_faults.py)",
        "",
        f"`python experiments/lcm_faults.py{' --smoke' if arguments.smoke else ''}`: {config.controller} on the {arms.arm_name(config.model)}'s set-point task over "
        f"memq:// at T = {config.period * 1e3:g} ms, statuses every {hardware.STATUS_PERIOD * 1e3:g} ms through a seeded lossy link; "
        f"watchdog {config.watchdog_timeout * 1e3:g} ms. {len(results['runs'])} runs in {results['wall_time_s']:.0f} s of wall time on "
        f"{config.workers} processes.",
        "",
        f"Fault-free: settling to 1e-3 rad in {_t(base['settling_time_1e-3'])}, final error {base['final_error_norm']:.2g} rad.",
        "",
        "| link | " + " | ".join(f"seed {s}" for s in results["seeds"]) + " | worst / fault-free |",
        "|---|" + "---|" * (len(results["seeds"]) + 1),
    ]
    for name, table, worst in (
        ("drop {} %", results["settling_time_1e-3"], results["settling_ratio_worst"]),
        ("delay 0-{} periods", results["delays"]["settling_time_1e-3"], results["delays"]["settling_ratio_worst"]),
    ):
        for key, per in table.items():
            label = name.format(f"{100 * float(key):g}" if name.startswith("drop") else key)
            cells = [_t(per["fault_free"] if "fault_free" in per else per[str(seed)]) for seed in results["seeds"]]
            lines.append(
                f"| {label} | " + " | ".join(cells) + f" | {'–' if worst[key] is None else format(worst[key], '.3f')} |"
            )
    trips, latched = results["watchdog_trips"], results["faults_latched"]
    lines += [
        "",
        f"Watchdog trips: {trips['drop']} in the drop runs, {trips['delay']} in the delay runs; faults latched: {latched['drop']} and {latched['delay']}.",
        "",
        f"One corruption per run, of the first status at or after t = {config.corrupt_at:g} s, the run started at rest at q_d (the arm "
        "settled); the arm's motion and speed after the latch:",
        "",
        "| corruption | fault latched | latch time | after the bad status [ms] | max command after [N m] | max motion after [rad] | max speed after [rad/s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for kind, fault in results["faults"].items():
        lines.append(
            f"| {kind} | {fault['fault_kind']} (expected {fault['expected_kind']}) | {_t(fault['latch_time'])} | "
            f"{'–' if fault['latency'] is None else format(1e3 * fault['latency'], '.3f')} | {fault['max_abs_command_after']} | "
            f"{fault['max_motion_after']:.2g} | {fault['max_speed_after']:.2g} |"
        )
    moving, outage = results["corrupt_while_moving"], results["outage"]
    lines += [
        "",
        f"The same NaN position while the arm moves (from q0, the task's start): the command, up to {moving['max_abs_command_before']:.3g} N m "
        f"before, is the damped stop from the latch at {_t(moving['faults'][0]['time'] if moving['faults'] else None)} (up to "
        f"{moving['max_abs_command_after']:.3g} N m, `-D v` with `D = e / v_max` per joint, on the driver's gravity compensation): from "
        f"{moving['speed_at_latch']:.3g} rad/s at the latch the arm stops in {_t(moving['stop_time'])} (every speed below "
        f"{hardware.STOP_SPEED:g} rad/s) after {moving['stop_distance']:.3g} rad (bound from the speed at the latch, each joint's "
        f"`|v| H / D` alone: {moving['stop_distance_bound']:.3g} rad), and is held there: {moving['max_motion_after']:.3g} rad of motion "
        f"in the {config.event_duration - config.corrupt_at:g} s after the fault.",
        "",
        f"Outage of {1e3 * outage['duration']:g} ms at t = {outage['start']:g} s: the watchdog tripped "
        f"{'never' if outage['trip_after_outage_start'] is None else format(1e3 * outage['trip_after_outage_start'], '.1f') + ' ms'} after its start "
        f"(bound: timeout + 2 periods = {1e3 * outage['bound']:g} ms).",
        "",
        f"Every command of every run: {results['non_finite_commands']} non-finite, {results['commands_over_limits']} asking for more than the "
        "effort limits (command + the driver's gravity at the status).",
        "",
        "Figures: `fig1_settling.png` (settling time against the drop rate and the delay), `fig2_latch.png` (the joint error and "
        "the command around each corruption and the outage).",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
