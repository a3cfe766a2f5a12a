"""The ACPP paper's set-point task on the LBR4+ over Drake's iiwa LCM interface: the simulated station and the
LCM controller in one process over an in-memory LCM (memq://), against the direct diagram.

The law (ACPP by default) runs behind acpp_drake.hardware.controller.build_lcm_controller; the station
(acpp_drake.hardware.station.build_lcm_station) is the library's true plant behind Drake's SimIiwaDriver, publishing
status every 5 ms. The same law is also run, from the same spec, in the direct diagram
(acpp_drake.diagrams.build_joint_space_loop) and in the direct diagram with a one-sample measurement delay
(PlantEffects(delay=True)), the LCM loop's timing; and compiled (acpp_drake.controllers.compiled). With --realtime the
loop is also paced at real time (Simulator.set_target_realtime_rate(1)) for each law (Python, compiled) at
each of realtime_periods (200 Hz and 1 kHz): achieved rate, and the wall-clock lateness of every command.
Writes to --out: results.json, REPORT.md, fig*.png, config.yaml, logs/*.npz and, with --meshcat,
replay_lcm.html.

    python experiments/lcm_loop.py [--config FILE] [--out DIR] [--smoke] [--meshcat] [--realtime]
"""

import functools
import os
import sys
import time
from pathlib import Path

import numpy as np

from acpp_drake import cli, hardware, studies
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.config import dump_config
from acpp_drake.controllers.compiled import COMPILABLE
from acpp_drake.hardware.config import (
    LcmLoopConfig,
    check_config,
    law_spec,
    make_law,
    quietest,
    run_controller_alone,
    run_lcm_loop,
    run_timing,
)
from acpp_drake.recording import write_replay
from acpp_drake.reports import lcm_loop as lcm_report
from acpp_drake.validation import positive_scalar

PROGRAM = "lcm_loop.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "lcm_loop.yaml"


def prepare(argv=None):
    def extra(parser):
        parser.add_argument(
            "--realtime",
            action="store_true",
            help="also pace the loop at real time and report the achieved rate and the commands' timing",
        )

    arguments, config = cli.load_experiment(
        LcmLoopConfig, DEFAULT_CONFIG, "out/lcm_loop", __doc__.splitlines()[0], argv, extra
    )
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
            hardware.StatusWatchdog(len(config.q0), positive_scalar(period, "period"), config.watchdog_timeout)
            make_law(config, False, period)
    return config, arguments


def summary(run_logs: dict, q_d: np.ndarray, beta: float) -> dict:
    entry = joint_space_summary(run_logs, q_d, beta if "estimate" in run_logs else None)
    return {
        key: entry[key] for key in ("final_error_norm", "settling_time_1e-3", "settling_time_1e-6", "max_abs_torque")
    } | (
        {"final_estimate": entry["final_estimate"], "min_estimate": entry["min_estimate"]}
        if "estimate" in entry
        else {}
    )


def difference(a: dict, b: dict) -> dict:
    """Settling time of ``a`` minus that of ``b`` (None where either never settles)."""
    settle = {}
    for key in ("settling_time_1e-3", "settling_time_1e-6"):
        ta, tb = a[key], b[key]
        settle[key] = None if ta is None or tb is None else float(ta - tb)
    return settle


def lcm_entry(run: hardware.LcmRun, q_d, beta) -> dict:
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
    direct_specs = [
        law_spec(config, name="direct"),
        law_spec(config, effects=PlantEffects(delay=True), name="direct_delayed"),
    ]
    direct = studies.execute_all(direct_specs, workers=config.workers)
    print(
        f"{PROGRAM}: LCM loop over memq://, {config.controller} at T = {config.period * 1e3:g} ms, {config.duration:g} s"
    )
    python_run = run_lcm_loop(config, False, config.period, config.duration, realtime=False)
    compiled_run = (
        run_lcm_loop(config, True, config.period, config.duration, realtime=False)
        if isinstance(make_law(config, False), COMPILABLE)
        else None
    )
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
        "task": {
            "controller": config.controller,
            "period": config.period,
            "duration": config.duration,
            "status_period": hardware.STATUS_PERIOD,
            "phase": hardware.PHASE,
            "q0": list(config.q0),
            "q_d": list(config.q_d),
        },
        "lcm": main,
        "direct": summary(direct["direct"], q_d, config.beta),
        "direct_delayed": summary(direct["direct_delayed"], q_d, config.beta),
    }
    compare = {}
    for name in ("direct", "direct_delayed"):
        other = direct[name]
        compare[f"lcm_minus_{name}"] = {
            **{f"{key}_s": value for key, value in difference(main, results[name]).items()},
            "max_abs_q_difference": float(np.abs(python_run.logs["q"] - other["q"]).max()),
            "final_q_difference_norm": float(np.linalg.norm(python_run.logs["q"][-1] - other["q"][-1])),
            "max_abs_torque_difference": float(np.abs(python_run.logs["torque"] - other["torque"]).max()),
        }
    compare["direct_delayed_minus_direct"] = {
        f"{key}_s": value for key, value in difference(results["direct_delayed"], results["direct"]).items()
    }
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
        results["realtime"] = {
            "duration": config.realtime_duration,
            "load_average_before": os.getloadavg()[0],
            "runs": {},
        }
        laws = [False, True] if compiled_run is not None else [False]
        for period in config.realtime_periods:
            for compiled in laws:
                label = f"{'compiled' if compiled else 'python'}_{1 / period:g}hz"
                loop_run = functools.partial(
                    run_lcm_loop, config, compiled, period, config.realtime_duration, realtime=True
                )
                paced, others, attempts = quietest(loop_run, config, f"{label}, station and controller", PROGRAM)

                alone_run = functools.partial(
                    run_controller_alone, config, compiled, period, config.realtime_duration, realtime=True
                )

                alone, alone_others, alone_attempts = quietest(alone_run, config, f"{label}, controller alone", PROGRAM)
                unpaced = run_lcm_loop(config, compiled, period, config.realtime_duration, realtime=False)
                realtime_runs[label] = (period, paced)
                results["realtime"]["runs"][label] = {
                    "period": period,
                    "paced": run_timing(paced, period),
                    "other_processes_cpu_cores": others,
                    "attempts": attempts,
                    "unpaced_realtime_rate": float(unpaced.realtime_rate),
                    "final_error_norm": summary(paced.logs, q_d, config.beta)["final_error_norm"],
                    "settling_time_1e-3": summary(paced.logs, q_d, config.beta)["settling_time_1e-3"],
                    "same_logs_as_unpaced": bool(
                        all(np.array_equal(paced.logs[k], unpaced.logs[k]) for k in paced.logs)
                    ),
                    "watchdog_trips": int(paced.watchdog["tripped"]),
                    "messages_published": paced.messages_published,
                    "controller_alone": {
                        "paced": alone,
                        "other_processes_cpu_cores": alone_others,
                        "attempts": alone_attempts,
                        "unpaced_realtime_rate": run_controller_alone(
                            config, compiled, period, config.realtime_duration, realtime=False
                        )["achieved_realtime_rate"],
                    },
                }

    (out / "logs").mkdir(exist_ok=True)
    for name, run_logs in logs.items():
        np.savez_compressed(out / "logs" / f"{name}.npz", **run_logs)
    lcm_report.figures(logs, q_d, config, realtime_runs, out)
    if arguments.meshcat:
        write_replay(config.model, python_run.logs["t"], python_run.logs["q"], out / "replay_lcm.html")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    (out / "REPORT.md").write_text(lcm_report.report(config, results, arguments), encoding="utf-8")
    trips = (
        "no watchdog trip"
        if not results["watchdog_trips"]
        else f"WATCHDOG TRIPPED at t = {main['watchdog']['trip_time']:.6g} s"
    )
    print(
        f"{PROGRAM}: final |q - q_d| = {results['final_error_norm']:.3g} rad, settling (1e-3) {lcm_report.format_time(results['settling_time_1e-3'])} "
        f"(direct {lcm_report.format_time(results['direct']['settling_time_1e-3'])}), {trips}; wrote {out} in {time.perf_counter() - start:.1f} s"
    )
    if python_run.faults:  # a fault-free station: a latched fault is a failed run
        raise RuntimeError(f"fault latched: {python_run.faults[0].describe()}")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
