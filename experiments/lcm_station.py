"""The simulated station as one real-time process: the LBR4+ true plant (links + reflected rotor inertia)
behind Drake's SimIiwaDriver in torque-only mode (acpp_drake.hardware.station.build_lcm_station), publishing
lcmt_iiwa_status every 5 ms and applying the lcmt_iiwa_command torques it receives: the stand-in for
drake-iiwa-driver and the arm, for experiments/lcm_controller.py.

With link_faults in the config, its statuses go through a seeded lossy link (acpp_drake.hardware.lossy_link: dropped,
duplicated, reordered, delayed, corrupted, an outage). Start it first: it runs in real time for duration +
station_lead seconds from q0 (the controller waits up to status_wait seconds for a first status, and its
watchdog trips once the station has stopped). Until a command arrives the driver applies its gravity
compensation alone. Writes to --out: results.json, config.yaml,
logs/station.npz and, with --meshcat, replay_station.html (the station's motion).

    python experiments/lcm_station.py [--config FILE] [--out DIR] [--smoke] [--meshcat] [--lcm-url URL]
"""

import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from acpp_drake import arms, cli, hardware
from acpp_drake.arms.effects import saturated_samples
from acpp_drake.config import dump_config
from acpp_drake.hardware.config import LcmLoopConfig, check_config, lcm_url_option, make_lcm, station_options
from acpp_drake.recording import log_outputs, read_logs, write_replay

PROGRAM = "lcm_station.py"
DEFAULT_CONFIG = Path(__file__).resolve().parent / "configs" / "lcm_loop.yaml"


def prepare(argv=None):
    arguments, config = cli.load_experiment(
        LcmLoopConfig, DEFAULT_CONFIG, "out/lcm_station", __doc__.splitlines()[0], argv, lcm_url_option
    )
    check_config(config)
    arms.true_reflected_inertia(config.model, config.actuator_set, config.true_reflected_inertia_scale)
    return config, arguments


def execute(prepared) -> None:
    config, arguments = prepared
    out = cli.prepare_output_folder(arguments.out)
    bus = make_lcm(arguments.lcm_url)
    station = hardware.build_lcm_station(
        config.model,
        bus,
        status_channel=config.status_channel,
        command_channel=config.command_channel,
        **station_options(config),
    )
    builder = DiagramBuilder()
    builder.AddSystem(station)
    loggers = log_outputs(builder, station, station.status_period, names=hardware.LOG_NAMES)
    diagram = builder.Build()
    tap = hardware.LcmTap(bus, station.plant.num_velocities(), config.status_channel, config.command_channel)
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(config.accuracy)
    simulator.set_target_realtime_rate(1.0)
    context = simulator.get_mutable_context()
    station.prepare(context, np.array(config.q0))
    horizon = config.duration + config.station_lead
    print(
        f"{PROGRAM}: station on {bus.get_lcm_url()}: status on {config.status_channel} every {station.status_period * 1e3:g} ms, "
        f"commands on {config.command_channel}, for {horizon:g} s in real time",
        flush=True,
    )
    station.publish_status(context)
    with hardware.frozen_garbage():
        start = time.perf_counter()
        simulator.Initialize()
        simulator.AdvanceTo(horizon)
        wall = time.perf_counter() - start

    logs = read_logs(loggers, context, station.plant.num_positions())
    limits = station.effort_limits
    results = {
        "lcm_url": bus.get_lcm_url(),
        "messages_published": {config.status_channel: tap.counts()[config.status_channel]},
        "messages_received": {config.command_channel: station.commands_received()},
        "decode_errors": {channel: len(errors) for channel, errors in tap.errors.items()},
        "duration": horizon,
        "achieved_realtime_rate": float(simulator.get_actual_realtime_rate()),
        "wall_time_s": wall,
        "final_q": [float(x) for x in logs["q"][-1]],
        "final_error_norm": float(np.linalg.norm(logs["q"][-1] - np.array(config.q_d))),
        "samples_at_effort_limit": [int(c) for c in saturated_samples(logs["applied_torque"], limits)],
        "link_faults": None if station.link is None else {"statuses_sent": station.link.sent, **station.link.fates},
    }
    (out / "logs").mkdir(exist_ok=True)
    np.savez_compressed(out / "logs" / "station.npz", **logs)
    if arguments.meshcat:
        write_replay(config.model, logs["t"], logs["q"], out / "replay_station.html")
    cli.write_json(results, out / "results.json")
    dump_config(config, out / "config.yaml")
    print(
        f"{PROGRAM}: published {results['messages_published'][config.status_channel]} statuses, received "
        f"{results['messages_received'][config.command_channel]} commands, real-time rate {results['achieved_realtime_rate']:.3f}; "
        f"final |q - q_d| = {results['final_error_norm']:.3g} rad; wrote {out}"
    )


def main(argv=None) -> None:
    cli.run_program(PROGRAM, lambda: prepare(argv), execute)


if __name__ == "__main__":
    main(sys.argv[1:])
