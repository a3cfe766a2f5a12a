"""Controller and station closed over one LCM bus in one process, and the run that records and summarises it."""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    System,
)
from pydrake.systems.primitives import (
    LogVectorOutput,
    VectorLogSink,
)

from acpp_drake import arms, validation
from acpp_drake.analysis.metrics import settling_time
from acpp_drake.hardware.bus import COMMAND_CHANNEL, STATUS_CHANNEL, LcmTap, check_lcm, command_timing, frozen_garbage
from acpp_drake.hardware.controller import STOP_SPEED, LcmController, build_lcm_controller
from acpp_drake.hardware.lossy_link import FATES, LinkFaults
from acpp_drake.hardware.safety import (
    FAULT_KINDS,
    Fault,
)
from acpp_drake.hardware.station import LcmStation, build_lcm_station
from acpp_drake.recording import log_outputs, read_logs

__all__ = ["LOG_NAMES", "LcmLoop", "LcmLoopRun", "LcmRun", "build_lcm_loop", "simulate_lcm_loop"]


LOG_NAMES = {"estimated_state": "measured_state", "actuator_inertia_estimate": "estimate"}
"""Logs of a controller's outputs are named as :func:`acpp_drake.diagrams.simulate` names its logs where
they mean the same (its own ``estimated_state`` is what it measured): ``names`` of
:func:`acpp_drake.recording.log_outputs`."""


@dataclass
class LcmLoop:
    """The station and a controller over one LCM in one diagram (:func:`build_lcm_loop`). Keep it alive
    while the diagram is used.

    Args:
        diagram: the built Diagram.
        station: the :class:`LcmStation` in it.
        controller: the :class:`LcmController` in it.
        tap: the :class:`LcmTap` on its bus.
        loggers: the loggers by name (:func:`build_lcm_loop`).
    """

    diagram: Diagram
    station: LcmStation
    controller: LcmController
    tap: LcmTap
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)


def build_lcm_loop(
    controller: System,
    desired,
    *,
    model: arms.ModelSource = "lbr4p",
    lcm: DrakeLcmInterface | None = None,
    log_period: float | None = None,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
    station_options: dict | None = None,
    **controller_options,
) -> LcmLoop:
    """The closed loop over LCM: :func:`build_lcm_station` (with ``station_options``) and
    :func:`build_lcm_controller` (with ``controller_options``) on ``lcm`` (default a new
    ``DrakeLcm("memq://")``: in-memory, no network) and the same two channels, with an :class:`LcmTap` and
    loggers at ``log_period`` (default the law's).

    Loggers, named as :func:`acpp_drake.diagrams.simulate` names them where they mean the same:
    ``state`` (the true ``[q; v]``), ``torque`` (the law's), ``desired_state``, ``estimate`` (the law's
    ``actuator_inertia_estimate``, if any), every other vector output of the law under its name, and
    ``command`` (sent), ``applied_torque``, ``measured_state`` (the ``[q; v]`` the law sees),
    ``watchdog_tripped``. Each logs at ``t_k`` before the updates at ``t_k``.

    Args:
        controller: the law (as :func:`build_lcm_controller`).
        desired: the set-point, ``Trajectory`` or source System (as :func:`build_lcm_controller`).
        model: the arm, for the station and the controller.
        lcm: the bus, or None (a new ``memq://`` one).
        log_period: the loggers' period [s], or None (the law's).
        status_channel: the status channel.
        command_channel: the command channel.
        station_options: keyword arguments of :func:`build_lcm_station`, or None.
        **controller_options: keyword arguments of :func:`build_lcm_controller`.

    Returns:
        the loop.

    Raises:
        TypeError: as :func:`build_lcm_station` and :func:`build_lcm_controller`.
        ValueError: as :func:`build_lcm_station` and :func:`build_lcm_controller`, or for a ``log_period``
            not > 0.
    """
    lcm = DrakeLcm("memq://") if lcm is None else check_lcm(lcm)
    channels = dict(status_channel=status_channel, command_channel=command_channel)
    station = build_lcm_station(model, lcm, **channels, **(station_options or {}))
    lcm_controller = build_lcm_controller(controller, lcm, desired, model=model, **channels, **controller_options)
    log_period = validation.positive_scalar(lcm_controller.period if log_period is None else log_period, "log_period")
    builder = DiagramBuilder()
    builder.AddSystem(station)
    builder.AddSystem(lcm_controller)
    loggers = {
        name: LogVectorOutput(station.GetOutputPort(name), builder, log_period) for name in ("state", "applied_torque")
    }
    loggers.update(log_outputs(builder, lcm_controller, log_period, names=LOG_NAMES))
    tap = LcmTap(lcm, station.plant.num_velocities(), station.status_channel, station.command_channel)
    return LcmLoop(builder.Build(), station, lcm_controller, tap, loggers)


@dataclass
class LcmRun:
    """What :func:`simulate_lcm_loop` returns: the logs (as :func:`acpp_drake.diagrams.simulate` returns
    them), the message counts, the watchdog's report, the latched faults (:meth:`LcmController.faults`),
    the periods the torque rate limit changed, what the lossy link did to the statuses (its ``fates``, or
    None), and the wall-clock figures.

    Args:
        logs: the logs, as :func:`acpp_drake.diagrams.simulate` returns them.
        messages_published: the messages on the bus per channel.
        messages_received: the status messages the controller received and the command messages the station
            received, per channel.
        decode_errors: per channel, the messages the tap could not decode.
        watchdog: :meth:`StatusWatchdog.report`.
        faults: the latched faults (:meth:`LcmController.faults`).
        rate_limited_samples: how many periods' commands the torque rate limit changed.
        link_fates: what the lossy link did to the statuses (its ``fates``, keyed by
            :data:`~acpp_drake.hardware.lossy_link.FATES`), or None (no lossy link).
        wall_time: the wall time [s] of the simulation.
        realtime_rate: the Simulator's achieved rate (simulated over wall seconds).
        command_lateness: [s] see :func:`simulate_lcm_loop`.
        command_intervals: [s] see :func:`simulate_lcm_loop`.
    """

    logs: dict[str, np.ndarray]
    messages_published: dict[str, int]
    messages_received: dict[str, int]
    decode_errors: dict[str, int]
    watchdog: dict
    faults: list[Fault]
    rate_limited_samples: int
    link_fates: dict | None
    wall_time: float
    realtime_rate: float
    command_lateness: np.ndarray
    command_intervals: np.ndarray


def simulate_lcm_loop(
    loop: LcmLoop,
    q0,
    duration: float,
    *,
    v0=None,
    accuracy: float = 1e-8,
    target_realtime_rate: float | None = None,
) -> LcmRun:
    """Simulates ``loop`` from ``[q0; v0]`` for ``duration`` s: the station publishes the initial status,
    the controller receives it at initialization, then the Simulator advances (at
    ``target_realtime_rate`` x wall time if given: ``Simulator.set_target_realtime_rate``; otherwise as fast
    as it can; paced, inside :func:`frozen_garbage`). The station's plant is integrated at ``accuracy``; over
    ``memq://`` the result does not depend on the wall clock.

    ``messages_published`` counts the messages on the bus per channel (the tap's), ``messages_received``
    those received by the controller (status) and by the station (command); ``command_lateness`` is each
    command's wall-clock time on the bus minus its stamp, relative to the earliest (0 for a command exactly
    on the best-aligned real-time schedule), ``command_intervals`` the wall time between consecutive
    commands [s]. ``realtime_rate`` is the Simulator's achieved rate (simulated over wall seconds).

    Args:
        loop: the loop to run (:func:`build_lcm_loop`).
        q0: the initial positions, ``(n,)``.
        duration: the simulated time [s] (> 0).
        v0: the initial velocities, ``(n,)``, or None (at rest).
        accuracy: the integrator's target accuracy (> 0).
        target_realtime_rate: the pace (> 0), or None (as fast as it can).

    Returns:
        the logs, counts, reports and timings.

    Raises:
        TypeError: if an argument is not numeric.
        ValueError: for a bad ``q0`` or ``v0``, or a ``duration``, ``accuracy`` or ``target_realtime_rate`` not
            > 0.
        RuntimeError: if no first status reaches the controller within its ``status_wait`` (Drake's).
    """
    duration = validation.positive_scalar(duration, "duration")
    simulator = Simulator(loop.diagram)
    simulator.get_mutable_integrator().set_target_accuracy(validation.positive_scalar(accuracy, "accuracy"))
    if target_realtime_rate is not None:
        simulator.set_target_realtime_rate(validation.positive_scalar(target_realtime_rate, "target_realtime_rate"))
    context = simulator.get_mutable_context()
    loop.station.prepare(context, q0, v0)
    loop.station.publish_status(context)
    with frozen_garbage() if target_realtime_rate is not None else contextlib.nullcontext():
        start = time.perf_counter()
        simulator.Initialize()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - start
    rate = simulator.get_actual_realtime_rate()

    logs = read_logs(loop.loggers, context, loop.station.plant.num_positions())
    lateness, intervals = command_timing(loop.tap.messages[loop.station.command_channel], target_realtime_rate or 1.0)
    return LcmRun(
        logs=logs,
        messages_published=loop.tap.counts(),
        messages_received={
            loop.station.status_channel: loop.controller.status_received(),
            loop.station.command_channel: loop.station.commands_received(),
        },
        decode_errors={channel: len(errors) for channel, errors in loop.tap.errors.items()},
        watchdog=loop.controller.watchdog_report(context),
        faults=loop.controller.faults(context),
        rate_limited_samples=loop.controller.rate_limited_samples(context),
        link_fates=None if loop.station.link is None else dict(loop.station.link.fates),
        wall_time=wall,
        realtime_rate=rate,
        command_lateness=lateness,
        command_intervals=intervals,
    )


@dataclass(frozen=True)
class LcmLoopRun:
    """One run of the LCM loop as a spec :func:`acpp_drake.studies.executor.execute_all` runs on processes or Dask.

    ``law`` (a :class:`~acpp_drake.studies.specs.JointSpaceRun`) gives the law (its ``make_controller``) and the task:
    ``q0``, ``q_d``, ``duration``, ``model``, the true plant's ``actuator_set`` and ``true_reflected_inertia_scale``,
    the integration ``accuracy``. ``link_faults``: the station's lossy link; ``controller_options``: the
    other keyword arguments of :func:`build_lcm_controller` (``checks``, ``torque_rate_limit``,
    ``watchdog_timeout``, ...), as ``(name, value)`` pairs. :meth:`execute` returns the loop's logs
    (:func:`build_lcm_loop`'s loggers) and, as arrays, the run's outcome: ``faults`` (one row per latched
    fault: kind index in :data:`acpp_drake.hardware.safety.FAULT_KINDS`, time, stamp or NaN, joint or 0, value),
    ``watchdog`` (``[tripped, trip time or NaN]``), ``rate_limited_samples``, ``messages`` (statuses
    published, statuses received, commands published), ``link_fates`` (the lossy link's ``fates`` in
    :data:`acpp_drake.hardware.lossy_link.FATES` order; zeros without faults), ``stop_damping`` (the controller's ``D``
    of the damped stop, per joint).

    Args:
        name: the run's name (its key in :func:`acpp_drake.studies.executor.execute_all`).
        law: a :class:`~acpp_drake.studies.specs.JointSpaceRun`: the law (its ``make_controller``) and the task.
        link_faults: the station's lossy link (:class:`~acpp_drake.hardware.lossy_link.LinkFaults`), or None (a
            perfect link).
        controller_options: the other keyword arguments of :func:`build_lcm_controller` (``checks``,
            ``torque_rate_limit``, ``watchdog_timeout``, ...), as ``(name, value)`` pairs.
    """

    name: str
    law: object
    link_faults: LinkFaults | None = None
    controller_options: tuple = ()

    def execute(self) -> dict[str, np.ndarray]:
        law = self.law
        loop = build_lcm_loop(
            law.make_controller(),
            np.array(law.q_d),
            station_options=dict(
                actuator_set=law.actuator_set,
                true_reflected_inertia_scale=law.true_reflected_inertia_scale,
                link_faults=self.link_faults,
            ),
            **{"model": law.model, **dict(self.controller_options)},
        )
        run = simulate_lcm_loop(loop, np.array(law.q0), law.duration, accuracy=law.accuracy)
        logs = dict(run.logs)
        logs["faults"] = np.array(
            [
                [FAULT_KINDS.index(f.kind), f.time, np.nan if f.stamp is None else f.stamp, f.joint or 0, f.value]
                for f in run.faults
            ]
        ).reshape(-1, 5)
        logs["watchdog"] = np.array(
            [float(run.watchdog["tripped"]), np.nan if run.watchdog["trip_time"] is None else run.watchdog["trip_time"]]
        )
        logs["rate_limited_samples"] = np.array(run.rate_limited_samples)
        logs["messages"] = np.array(
            [
                run.messages_published[loop.station.status_channel],
                run.messages_received[loop.station.status_channel],
                run.messages_published[loop.station.command_channel],
            ]
        )
        logs["link_fates"] = np.array([0 if run.link_fates is None else run.link_fates[key] for key in FATES])
        logs["stop_damping"] = loop.controller.stop_damping
        return logs

    def summary(self, logs: dict[str, np.ndarray]) -> dict:
        """What a study reports of one run, from :meth:`execute`'s logs (``t``, ``q``, ``v``, ``command``,
        ``sampled_gravity`` and the outcome arrays suffice): settling time to 1e-3 rad and final error; the
        latched faults (kind, time, value: a non-finite one as its string); the watchdog's trip time or None;
        how many logged commands were not finite, and how many asked for more than the effort limits
        (``command + sampled_gravity``); the statuses published and received; the link's fates; and, after the
        first latch or trip, the largest command, joint motion and speed; after a latched fault, the damped
        stop's ``stop_time`` (until every speed is below :data:`STOP_SPEED`; None if it had not stopped by the
        end), ``stop_distance``, ``speed_at_latch`` and ``stop_distance_bound`` (``max_j |v_j| H_j / D_j`` at the
        latch: each joint's linear-damping stop alone, ``H_j`` the true plant's inertia).

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the summary, as plain data.
        """
        q_d, limits = np.array(self.law.q_d), arms.rated_effort_limits(self.law.model)
        error = np.linalg.norm(logs["q"] - q_d, axis=1)
        asked = logs["command"] + logs["sampled_gravity"]
        entry = {
            "settling_time_1e-3": settling_time(logs["t"], error, 1e-3),
            "final_error_norm": float(error[-1]),
            "faults": [
                {
                    "kind": FAULT_KINDS[int(row[0])],
                    "time": float(row[1]),
                    "value": float(row[4]) if np.isfinite(row[4]) else str(row[4]),
                }
                for row in logs["faults"]
            ],
            "watchdog_trip_time": float(logs["watchdog"][1]) if logs["watchdog"][0] else None,
            "non_finite_commands": int(np.count_nonzero(~np.isfinite(logs["command"]).all(axis=1))),
            "commands_over_limits": int(np.count_nonzero((np.abs(asked) > limits * (1 + 1e-12)).any(axis=1))),
            "statuses": {"published": int(logs["messages"][0]), "received": int(logs["messages"][1])},
            "link": dict(zip(FATES, (int(x) for x in logs["link_fates"]))),
        }
        latches = [fault["time"] for fault in entry["faults"]] + (
            [entry["watchdog_trip_time"]] if entry["watchdog_trip_time"] is not None else []
        )
        latch = min(latches) if latches else None  # the first of every fault and the watchdog's trip
        after = logs["t"] >= (np.inf if latch is None else latch + 1e-9)
        if after.any():
            entry["max_abs_command_after"] = float(np.abs(logs["command"][after]).max())
            entry["max_motion_after"] = float(np.abs(logs["q"][after] - logs["q"][after][0]).max())
            entry["max_speed_after"] = float(np.abs(logs["v"][after]).max())
        if entry["faults"] and after.any():  # the damped stop of a latched fault (the watchdog's trip commands zero)
            entry.update(self._stop(logs, np.flatnonzero(after)[0], latch))
        return entry

    def _stop(self, logs, first: int, latch: float) -> dict:
        """The damped stop after the latch at ``latch`` (log index ``first``): its time and distance, and the bound
        ``max_j |v_j| H_j / D_j`` from the speed at the latch, each joint alone (``H_j`` the true plant's inertia
        there, ``D_j = e_j / v_max,j`` the controller's, logged by :meth:`execute`)."""
        speed = np.abs(logs["v"][first:]).max(axis=1)
        still = np.flatnonzero(speed < STOP_SPEED)
        end = first + (still[0] if still.size else speed.size - 1)
        law = self.law
        plant = arms.make_true_plant(
            law.model, actuator_set=law.actuator_set, reflected_inertia_scale=law.true_reflected_inertia_scale
        )
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, logs["q"][first])
        inertia = np.diag(plant.CalcMassMatrix(context))
        damping = logs["stop_damping"]  # the controller's own D (its effort limits may be lowered)
        return {
            "stop_time": float(logs["t"][end] - latch) if still.size else None,
            "stop_distance": float(np.abs(logs["q"][end] - logs["q"][first]).max()),
            "stop_distance_bound": float((np.abs(logs["v"][first]) * inertia / damping).max()),
            "speed_at_latch": float(np.abs(logs["v"][first]).max()),
        }

    def describe(self, logs: dict[str, np.ndarray]) -> str:
        """The run's line of :func:`acpp_drake.studies.executor.execute_all`'s progress report: the final error, the latched
        faults and the watchdog's trip.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        faults = ", ".join(f"{FAULT_KINDS[int(row[0])]} at {row[1]:.4g} s" for row in logs["faults"]) or "no fault"
        trip = f"watchdog tripped at {logs['watchdog'][1]:.4g} s" if logs["watchdog"][0] else "no trip"
        return f"final |q - q_d| {np.linalg.norm(logs['q'][-1] - np.array(self.law.q_d)):.3g} rad, {faults}, {trip}"
