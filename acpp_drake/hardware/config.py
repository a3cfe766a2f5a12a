"""The config of the LCM programs (``experiments/lcm_loop.py``, ``lcm_station.py``, ``lcm_controller.py``,
``lcm_faults.py``) and what they build from it: the law, the controller's safety options, the station's
lossy link, the LCM itself.

A real arm's programs import only the library: this module is what they share.
"""

import contextlib
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
from drake import lcmt_iiwa_command
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.analysis import Simulator

from acpp_drake import cli, studies
from acpp_drake.arms.effects import PlantEffects
from acpp_drake.config import AcppSetPointGains, fill_set_point
from acpp_drake.controllers.compiled import COMPILABLE, compile_controller
from acpp_drake.hardware.bus import (
    COMMAND_CHANNEL,
    STATUS_CHANNEL,
    STATUS_PERIOD,
    LcmTap,
    command_timing,
    frozen_garbage,
    status_message,
)
from acpp_drake.hardware.command_guard import CommandGuard
from acpp_drake.hardware.controller import build_lcm_controller
from acpp_drake.hardware.loop import LcmRun, build_lcm_loop, simulate_lcm_loop
from acpp_drake.hardware.lossy_link import LinkFaults
from acpp_drake.hardware.safety import StatusChecks
from acpp_drake.validation import positive_scalar

__all__ = [
    "LcmLoopConfig",
    "busy_cpu_seconds",
    "check_config",
    "controller_options",
    "law_spec",
    "lcm_url_option",
    "make_law",
    "make_lcm",
    "publish_zero_torque",
    "quietest",
    "run_controller_alone",
    "run_lcm_loop",
    "run_timing",
    "station_options",
    "status_checks",
    "timing",
]


@dataclass
class LcmLoopConfig(AcppSetPointGains):
    """The ACPP paper's section 4 set-up at T = 5 ms (angles in rad, inertias in kg m^2, times in s); read
    by every LCM program alike. ``q0``, ``q_d``, ``initial_estimate`` null: derived from ``model``
    (:mod:`acpp_drake.arms.setups`); ``actuator_set`` null: the model's own. ``position_margin``,
    ``velocity_margin``, ``max_stamp_step``: the controller's status checks
    (:class:`~acpp_drake.hardware.safety.StatusChecks`); ``torque_rate_limit``: its commanded-torque rate limit per
    joint [N m/s] (null: none); ``link_faults``: the station's lossy status link
    (:class:`~acpp_drake.hardware.lossy_link.LinkFaults`, null: a perfect link).

    Args:
        model: the arm: a shipped name, a URDF/SDFormat file or a YAML arm spec (as
            :class:`~acpp_drake.config.AcppSetPointGains`).
        q_d: the set-point [rad], one entry per joint (null: derived from ``model``).
        kp: the position gain ``K_p`` [N m / rad].
        kv: the velocity gain ``K_v`` [N m s / rad].
        alpha: the sliding-variable gain [1/s].
        adaptation_gain: the rotor-inertia adaptation gain ``L``.
        beta: the lower bound of the rotor-inertia estimates [kg m^2].
        initial_estimate: the rotor-inertia estimates at the start [kg m^2], one per joint (null: derived from
            ``model``).
        q0: the start posture [rad] (null: derived from ``model``).
        controller: the law, a name of :data:`acpp_drake.studies.specs.CONTROLLERS` or
            :data:`acpp_drake.studies.specs.FULL_PARAMETER_CONTROLLERS`.
        parameter_gain: the full-parameter laws' ``gamma``.
        max_rate: the natural rule's trust region [nepers/s] (null: 0.2 per sample).
        rotor_bounds: ``[low, high]`` of the full-parameter laws' rotor estimates [kg m^2] (null: none).
        period: the law's sampling period [s].
        duration: the simulated time [s].
        actuator_set: the true plant's named actuator set (null: the model's own).
        true_reflected_inertia_scale: the factor on the true reflected inertia.
        watchdog_timeout: the controller's watchdog timeout [s] (> ``period``).
        status_wait: how long [s] the controller waits for a first status.
        status_channel: the status channel.
        command_channel: the command channel.
        position_margin: the status checks' margin [rad] outside the position limits
            (:class:`~acpp_drake.hardware.safety.StatusChecks`).
        velocity_margin: the status checks' fraction by which a speed may exceed the velocity limit.
        max_stamp_step: the status checks' largest step [s] of a status stamp.
        torque_rate_limit: the controller's commanded-torque rate limit per joint [N m/s] (null: none).
        link_faults: the station's lossy status link (:class:`~acpp_drake.hardware.lossy_link.LinkFaults`; null:
            a perfect link).
        compiled: run the law compiled to Drake's C++ systems (:mod:`acpp_drake.controllers.compiled`).
        station_lead: how much longer [s] than ``duration`` the station program runs (>= 0).
        realtime_periods: the law periods [s] of ``lcm_loop.py``'s real-time runs (``--realtime``).
        realtime_duration: the length [s] of each real-time run.
        realtime_attempts: how many times a real-time run may be repeated for a quiet machine (>= 1).
        quiet_cores: the CPU [cores] the machine's other processes may use during a kept real-time run.
        accuracy: the integrator's target accuracy.
        workers: the processes of the direct and fault-study runs (>= 1).
        smoke_duration: the cap on ``duration`` with ``--smoke`` [s].
    """

    MODEL_KEYS: ClassVar[tuple[str, ...]] = (
        "q0",
        "q_d",
        "initial_estimate",
        "actuator_set",
    )  # another model: derived unless given
    q0: list[float] | None = None
    controller: str = "acpp"
    parameter_gain: float = 1.0  # the full-parameter laws (slotine_li_*): gamma, as JointSpaceRun's
    max_rate: float | None = None  # ... the natural rule's trust region [nepers/s] (null: 0.2 per sample)
    rotor_bounds: list[float] | None = None  # ... [low, high] of the rotor estimates [kg m^2]
    period: float = 0.005
    duration: float = 20.0
    actuator_set: str | None = None
    true_reflected_inertia_scale: float = 1.0
    watchdog_timeout: float = 0.05
    status_wait: float = 10.0
    status_channel: str = STATUS_CHANNEL
    command_channel: str = COMMAND_CHANNEL
    position_margin: float = 0.05
    velocity_margin: float = 0.0
    max_stamp_step: float = 1.0
    torque_rate_limit: list[float] | None = None
    link_faults: LinkFaults | None = None
    compiled: bool = False
    station_lead: float = 10.0
    realtime_periods: list[float] = field(default_factory=lambda: [0.005, 0.001])
    realtime_duration: float = 20.0
    realtime_attempts: int = 3
    quiet_cores: float = 0.25
    accuracy: float = 1e-8
    workers: int = 2
    smoke_duration: float = 2.0


def lcm_url_option(parser) -> None:
    """The ``--lcm-url`` option of the programs of a real arm (lcm_station.py, lcm_controller.py).

    Args:
        parser: the program's ``argparse.ArgumentParser`` (the ``extra`` of
            :func:`acpp_drake.cli.parse_arguments`).
    """
    parser.add_argument(
        "--lcm-url",
        default=None,
        help="LCM URL (default Drake's: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0, this host only); "
        "the arm's network's URL for a real driver, memq:// for a bus inside this process",
    )


def make_lcm(url: str | None) -> DrakeLcm:
    """Drake's LCM on ``url`` (None: Drake's default URL).

    Args:
        url: the LCM URL, or None.

    Returns:
        the LCM.
    """
    return DrakeLcm() if url is None else DrakeLcm(url)


def law_spec(
    config: LcmLoopConfig, period: float | None = None, effects: PlantEffects | None = None, name: str = "direct"
) -> studies.JointSpaceRun:
    """The run spec of ``config``'s law and task: its ``make_controller`` gives the law the LCM programs
    run, its ``execute`` the direct diagram.

    Args:
        config: the checked config (``q0``, ``q_d`` and ``initial_estimate`` filled).
        period: the law's period [s] (None: the config's).
        effects: the direct diagram's plant effects, or None.
        name: the run's name.

    Returns:
        the run spec.
    """
    return studies.JointSpaceRun(
        name=name,
        controller=config.controller,
        q0=tuple(config.q0),
        q_d=tuple(config.q_d),
        duration=config.duration,
        period=config.period if period is None else period,
        kp=config.kp,
        kv=config.kv,
        alpha=config.alpha,
        adaptation_gain=config.adaptation_gain,
        beta=config.beta,
        initial_estimate=tuple(config.initial_estimate),
        actuator_set=config.actuator_set,
        true_reflected_inertia_scale=config.true_reflected_inertia_scale,
        accuracy=config.accuracy,
        effects=effects,
        model=config.model,
        parameter_gain=config.parameter_gain,
        max_rate=config.max_rate,
        rotor_bounds=None if config.rotor_bounds is None else tuple(config.rotor_bounds),
    )


def make_law(config: LcmLoopConfig, compiled: bool, period: float | None = None):
    """The law of ``config`` (compiled to Drake's C++ systems if ``compiled``).

    Args:
        config: the checked config (as :func:`law_spec`).
        compiled: compile the law (:func:`acpp_drake.controllers.compiled.compile_controller`).
        period: the law's period [s] (None: the config's).

    Returns:
        the law, a Drake System.

    Raises:
        ValueError: if ``compiled`` and the law cannot be compiled, or for a bad gain or period (the law's
            checks).
        TypeError: for a gain or estimate that is not numeric (the law's checks).
    """
    law = law_spec(config, period).make_controller()
    if compiled:
        if not isinstance(law, COMPILABLE):
            raise ValueError(
                f"compiled: controller {config.controller!r} cannot be compiled (only {', '.join(k.__name__ for k in COMPILABLE)})"
            )
        law = compile_controller(law)
    return law


def status_checks(config: LcmLoopConfig) -> StatusChecks:
    """The controller's status checks of ``config``.

    Args:
        config: the config.

    Returns:
        the checks.

    Raises:
        ValueError: for a negative margin or a ``max_stamp_step`` not > 0.
        TypeError: for a bound that is not a real number.
    """
    return StatusChecks(
        position_margin=config.position_margin,
        velocity_margin=config.velocity_margin,
        max_stamp_step=config.max_stamp_step,
    )


def controller_options(config: LcmLoopConfig) -> dict:
    """The keyword arguments of :func:`acpp_drake.hardware.controller.build_lcm_controller` that ``config`` sets, but the law,
    the LCM and the target.

    Args:
        config: the config.

    Returns:
        the keyword arguments, by name.
    """
    return dict(
        watchdog_timeout=config.watchdog_timeout,
        status_wait=config.status_wait,
        status_channel=config.status_channel,
        command_channel=config.command_channel,
        model=config.model,
        checks=status_checks(config),
        torque_rate_limit=None if config.torque_rate_limit is None else tuple(config.torque_rate_limit),
    )


def station_options(config: LcmLoopConfig, link_faults: LinkFaults | None = None) -> dict:
    """The keyword arguments of :func:`acpp_drake.hardware.station.build_lcm_station` that ``config`` sets (``link_faults``
    given: it replaces the config's), but the model, the LCM and the channels.

    Args:
        config: the config.
        link_faults: the station's lossy link, or None (the config's ``link_faults``).

    Returns:
        the keyword arguments, by name.
    """
    return dict(
        actuator_set=config.actuator_set,
        true_reflected_inertia_scale=config.true_reflected_inertia_scale,
        link_faults=config.link_faults if link_faults is None else link_faults,
    )


def check_config(config: LcmLoopConfig) -> None:
    """Raises ValueError/TypeError naming the config key of a bad value (every LCM program shares it).

    Fills the null ``q0``, ``q_d`` and ``initial_estimate`` from the model (:func:`acpp_drake.config.fill_set_point`).

    Args:
        config: the config, changed in place.

    Raises:
        ValueError: for a bad value of a key (named in the message).
        TypeError: for a value of the wrong kind (named in the message).
    """
    fill_set_point(config)
    for name in ("period", "watchdog_timeout", "status_wait"):
        positive_scalar(getattr(config, name), name)
    if config.watchdog_timeout <= config.period:
        raise ValueError(
            f"watchdog_timeout: must exceed period = {config.period:g} s, got {config.watchdog_timeout:g} s"
        )
    if isinstance(config.station_lead, bool) or not config.station_lead >= 0:
        raise ValueError(f"station_lead: must be >= 0, got {config.station_lead!r}")
    for name in ("status_channel", "command_channel"):
        if not getattr(config, name):
            raise ValueError(f"{name}: must be a non-empty channel name")
    status_checks(config)
    if config.link_faults is not None:
        with cli.config_keys({name: f"link_faults.{name}" for name in LinkFaults.__dataclass_fields__}):
            config.link_faults.check()
    with cli.config_keys({"period": "period"}):
        make_law(config, config.compiled)
    if config.torque_rate_limit is not None:
        CommandGuard(np.ones(len(config.q_d)), config.period, tuple(config.torque_rate_limit))


def publish_zero_torque(bus: DrakeLcmInterface, channel: str, num_joints: int, now: float) -> None:
    """One torque-only command of zero torque, stamped ``now`` [s]: the driver's gravity compensation holds
    the arm.

    Args:
        bus: the LCM to publish on.
        channel: the command channel.
        num_joints: the number of joints.
        now: the stamp [s].
    """
    message = lcmt_iiwa_command()
    message.utime = int(now * 1e6)
    message.num_joints, message.joint_position = 0, []
    message.num_torques, message.joint_torque = num_joints, [0.0] * num_joints
    bus.Publish(channel, message.encode())


def _ms(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"p50": None, "p99": None, "max": None}
    return {key: float(1e3 * np.percentile(values, q)) for key, q in (("p50", 50), ("p99", 99), ("max", 100))}


def timing(realtime_rate: float, wall_time: float, lateness: np.ndarray, intervals: np.ndarray, period: float) -> dict:
    """The wall-clock figures of a run: rate, and the commands' lateness and interval error
    (:func:`acpp_drake.hardware.bus.command_timing`), in ms.

    Args:
        realtime_rate: the achieved real-time rate.
        wall_time: the run's wall time [s].
        lateness: each command's lateness [s] (:func:`acpp_drake.hardware.bus.command_timing`).
        intervals: the wall time between consecutive commands [s].
        period: the law's period [s].

    Returns:
        the figures, as plain data (times in ms; None for no command).
    """
    return {
        "achieved_realtime_rate": float(realtime_rate),
        "wall_time_s": float(wall_time),
        "commands": int(lateness.size),
        "command_lateness_ms": _ms(lateness),
        "command_interval_error_ms": _ms(np.abs(intervals - period)),
        "commands_later_than_one_period": int(np.count_nonzero(lateness > period)),
    }


def run_lcm_loop(config: LcmLoopConfig, compiled: bool, period: float, duration: float, realtime: bool) -> LcmRun:
    """One run of the LCM loop of ``config``'s law and station in one Simulator, on a fresh ``memq://`` bus.

    Args:
        config: the LCM programs' config.
        compiled: the law as Drake C++ systems (:mod:`acpp_drake.controllers.compiled`).
        period: the law's sampling period [s].
        duration: the simulated time [s].
        realtime: pace the Simulator at real time.

    Returns:
        The run (:func:`acpp_drake.hardware.loop.simulate_lcm_loop`).
    """
    loop = build_lcm_loop(
        make_law(config, compiled, period),
        np.array(config.q_d),
        station_options=station_options(config),
        **controller_options(config),
    )
    return simulate_lcm_loop(
        loop, np.array(config.q0), duration, accuracy=config.accuracy, target_realtime_rate=1.0 if realtime else None
    )


def run_controller_alone(config: LcmLoopConfig, compiled: bool, period: float, duration: float, realtime: bool) -> dict:
    """The LCM controller with no station: what the controller's process costs by itself.

    On its ``memq://`` bus a scripted driver answers the commands with the status of the arm held at the target
    ``q_d`` (at rest there the law computes everything it does in the loop, while its estimates stay put: held
    at ``q0``, a full-parameter law's estimates would be driven open loop until its divergence guard stops it),
    one every status period (as a driver reports every cycle).

    Args:
        config: the LCM programs' config.
        compiled: the law as Drake C++ systems.
        period: the law's sampling period [s].
        duration: the simulated time [s].
        realtime: pace the Simulator at real time.

    Returns:
        The commands' timing (:func:`timing`) and ``watchdog_trips``.
    """
    bus = DrakeLcm("memq://")
    controller = build_lcm_controller(
        make_law(config, compiled, period), bus, np.array(config.q_d), **controller_options(config)
    )
    tap = LcmTap(bus, len(config.q0), config.status_channel, config.command_channel)
    held, every, answered = (
        np.concatenate([config.q_d, np.zeros(len(config.q_d))]),
        max(1, round(STATUS_PERIOD / period)),
        [],
    )

    def driver(data: bytes) -> None:
        answered.append(data)
        if len(answered) % every == 0:
            bus.Publish(
                config.status_channel,
                status_message(held[: len(config.q0)], held[len(config.q0) :], len(answered) * period * 1e6),
            )

    bus.Subscribe(config.command_channel, driver)
    bus.Publish(config.status_channel, status_message(held[: len(config.q0)], held[len(config.q0) :], 0))
    simulator = Simulator(controller)
    if realtime:
        simulator.set_target_realtime_rate(1.0)
    with frozen_garbage() if realtime else contextlib.nullcontext():
        start = time.perf_counter()
        simulator.Initialize()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - start
    entry = timing(
        simulator.get_actual_realtime_rate(), wall, *command_timing(tap.messages[config.command_channel]), period
    )
    return entry | {"watchdog_trips": int(controller.watchdog_report(simulator.get_context())["tripped"])}


def busy_cpu_seconds() -> float | None:
    """CPU seconds every process of this machine has used since boot (Linux's ``/proc/stat``).

    Returns:
        The seconds, or None where ``/proc/stat`` cannot be read.
    """
    try:
        fields = [float(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None
    return (sum(fields[:8]) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")  # less idle and iowait


def quietest(measure, config: LcmLoopConfig, label: str, program: str = "lcm_loop.py"):
    """A paced measurement made on the machine's quietest moment among a few attempts.

    ``measure()`` is made up to ``realtime_attempts`` times, until the machine's other processes used at most
    ``quiet_cores`` meanwhile; the quietest attempt is kept (a loaded machine's pacing is not the loop's).

    Args:
        measure: the measurement (a paced run), called without arguments.
        config: the LCM programs' config (``realtime_attempts``, ``quiet_cores``, ``realtime_duration``).
        label: what is measured, for the line printed per attempt.
        program: the program's name, the start of that line.

    Returns:
        ``(result, other processes' CPU [cores] or None, attempts)``.
    """
    attempts = []
    while len(attempts) < config.realtime_attempts:
        busy, own, wall = busy_cpu_seconds(), time.process_time(), time.perf_counter()
        result = measure()
        wall, own = time.perf_counter() - wall, time.process_time() - own
        others = None if busy is None else max(0.0, (busy_cpu_seconds() - busy - own) / wall)
        attempts.append((others, result))
        print(
            f"{program}: real time, {label}, {config.realtime_duration:g} s: other processes "
            f"{'?' if others is None else format(others, '.2f')} cores"
        )
        if others is None or others <= config.quiet_cores:
            break
    others, result = min(attempts, key=lambda attempt: attempt[0] or 0.0)
    return result, others, len(attempts)


def run_timing(run: LcmRun, period: float) -> dict:
    """:func:`timing` of an LCM loop's run.

    Args:
        run: the run.
        period: the law's sampling period [s].

    Returns:
        The timing entry.
    """
    return timing(run.realtime_rate, run.wall_time, run.command_lateness, run.command_intervals, period)
