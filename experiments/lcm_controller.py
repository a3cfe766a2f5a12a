"""A joint-space law of the library on Drake's iiwa LCM interface, as one real-time process: the ACPP
paper's set-point task (the law and gains of --config) behind acpp_drake.hardware.controller.build_lcm_controller, for a
real arm's driver (drake-iiwa-driver in torque-only mode) or for experiments/lcm_station.py.

It waits up to status_wait seconds for a first lcmt_iiwa_status on status_channel (exit 1 if none comes),
then runs duration seconds in real time, publishing torque-only lcmt_iiwa_command on command_channel at the
law's period: the law's torque clipped at the model file's effort limits, minus the driver's gravity
compensation. Every status is checked before the law sees it, and the command after it
(acpp_drake.hardware.safety): a status that does not decode, has another joint count, a non-finite value, a stamp
going backwards or jumping ahead, a position outside the limits or a speed over them, or a non-finite torque,
commands zero torque, latched, and the program exits 1 at the end of the run naming the fault (stderr,
results.json "faults"). Its watchdog commands zero torque, latched, once no new status has arrived for
watchdog_timeout seconds; at the end of the run, and if the run fails, a last zero-torque command leaves the
arm to the driver's gravity compensation. Writes to --out: results.json (the measured error, message counts,
watchdog, timing), config.yaml, logs/controller.npz and, with --meshcat, replay_measured.html (the motion as
the status messages reported it).

    python experiments/lcm_controller.py [--config FILE] [--out DIR] [--smoke] [--meshcat] [--lcm-url URL]
"""

import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from acpp_drake import cli, hardware
from acpp_drake.analysis.metrics import joint_space_summary
from acpp_drake.config import dump_config
from acpp_drake.hardware.config import (
    LcmLoopConfig,
    check_config,
    controller_options,
    lcm_url_option,
    make_law,
    make_lcm,
    publish_zero_torque,
    timing,
)
from acpp_drake.recording import log_outputs, read_logs, write_replay

PROGRAM = "lcm_controller.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "lcm_loop.yaml"


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        LcmLoopConfig, DEFAULT_CONFIG, "out/lcm_controller", __doc__.splitlines()[0], argv, lcm_url_option
    )
    check_config(config)
    return config, arguments


def execute(prepared) -> None:
    config, arguments = prepared
    out = cli.prepare_output_folder(arguments.out)
    bus = make_lcm(arguments.lcm_url)
    law = make_law(config, config.compiled)
    controller = hardware.build_lcm_controller(law, bus, np.array(config.q_d), **controller_options(config))
    builder = DiagramBuilder()
    builder.AddSystem(controller)
    loggers = log_outputs(builder, controller, controller.period, names=hardware.LOG_NAMES)
    diagram = builder.Build()
    n = controller.effort_limits.size
    tap = hardware.LcmTap(bus, n, config.status_channel, config.command_channel)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    print(
        f"{PROGRAM}: {config.controller}{' (compiled)' if config.compiled else ''} at T = {config.period * 1e3:g} ms on "
        f"{bus.get_lcm_url()}; waiting up to {config.status_wait:g} s for a status on {config.status_channel}",
        flush=True,
    )
    start = time.perf_counter()
    try:
        with hardware.frozen_garbage():
            simulator.Initialize()
            print(
                f"{PROGRAM}: status received; commanding on {config.command_channel} for {config.duration:g} s",
                flush=True,
            )
            simulator.AdvanceTo(config.duration)
    finally:  # the driver's gravity compensation holds the arm once this process stops commanding
        publish_zero_torque(bus, config.command_channel, n, context.get_time())
    wall = time.perf_counter() - start

    logs = read_logs(loggers, context, n)
    logs["q"] = logs["measured_state"][:, :n]
    measured = joint_space_summary(logs, np.array(config.q_d))
    report = controller.watchdog_report(context)
    commands = tap.messages[
        config.command_channel
    ]  # the tap handles no message after the run: not the last zero command
    results = {
        "lcm_url": bus.get_lcm_url(),
        "final_error_norm": measured["final_error_norm"],
        "settling_time_1e-3": measured["settling_time_1e-3"],
        "messages_received": {config.status_channel: controller.status_received()},
        "messages_published": {config.command_channel: len(commands)},
        "decode_errors": {channel: len(errors) for channel, errors in tap.errors.items()},
        "watchdog_trips": int(report["tripped"]),
        "watchdog": report,
        "faults": [fault.as_dict() for fault in controller.faults(context)],
        "rate_limited_samples": controller.rate_limited_samples(context),
        "max_abs_torque": measured["max_abs_torque"],
        "timing": timing(
            simulator.get_actual_realtime_rate(), wall, *hardware.command_timing(commands), controller.period
        ),
    }
    (out / "logs").mkdir(exist_ok=True)
    np.savez_compressed(out / "logs" / "controller.npz", **logs)
    if arguments.meshcat:
        write_replay(config.model, logs["t"], logs["q"], out / "replay_measured.html")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    trips = (
        "no watchdog trip"
        if not report["tripped"]
        else f"WATCHDOG TRIPPED at t = {report['trip_time']:.6g} s (zero torque since)"
    )
    print(
        f"{PROGRAM}: received {results['messages_received'][config.status_channel]} statuses, published "
        f"{results['messages_published'][config.command_channel]} commands, {trips}; measured final |q - q_d| = "
        f"{results['final_error_norm']:.3g} rad; real-time rate {results['timing']['achieved_realtime_rate']:.3f}; wrote {out}"
    )
    faults = controller.faults(context)
    if faults:
        raise RuntimeError(f"FAULT latched, zero torque since: {faults[0].describe()}")


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
