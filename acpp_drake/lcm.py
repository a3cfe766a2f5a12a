"""The hardware path: any joint-space law of the library behind Drake's iiwa LCM interface, and a simulated
station that stands in for the arm's driver.

A Drake-based lab runs a 7-DoF KUKA arm through LCM: the driver (drake-iiwa-driver) publishes
``lcmt_iiwa_status`` on :data:`STATUS_CHANNEL` every ``kIiwaLcmStatusPeriod`` (5 ms) and applies the newest
``lcmt_iiwa_command`` received on :data:`COMMAND_CHANNEL`. :func:`build_lcm_controller` puts a law of the
library on that interface (torque-only commands, a watchdog); :func:`build_lcm_station` is the simulated
driver: the library's true plant (links + reflected rotor inertia) behind Drake's ``SimIiwaDriver``.
:func:`build_lcm_loop` wires both over one in-memory LCM (``memq://``) in one Simulator, and
:func:`simulate_lcm_loop` runs it, optionally in real time, with every message on the bus decoded and
counted by an :class:`LcmTap`.

Torque-only semantics of the interface. In torque-only mode a KUKA arm under FRI, and Drake's
``SimIiwaDriver``, add their own gravity compensation to the commanded torque and clip the sum at the
actuators' effort limits: ``tau_applied = clip(g_driver(q) + tau_command)``. The library's laws compute the
whole joint torque, ``g(q)`` included, so the controller sends ``tau_command = clip(tau_law) - g(q_s)``
with ``g`` of the model file's links (the driver's model) at the status ``q_s`` the law was sampled on. The
arm then receives ``tau_law + g(q(t)) - g(q_s)``: the law's torque, with the gravity term evaluated by the
driver at the current configuration instead of the sampled one.

Sampling semantics over LCM (law period ``T``, status period ``T_s`` = 5 ms, ``t_k = k T``, ``d`` =
:data:`PHASE` = 1 us):

- *Which status a torque is computed from.* The station publishes the status of ``t_0`` before the
  controller starts (the controller waits for it), then the state at ``j T_s + d`` at that time. The law's
  update at ``t_k`` reads the newest status received before ``t_k``: with ``T = T_s``, the torque ``u_k`` is
  computed from the state at ``t_k-1 + d`` (``u_0`` and ``u_1`` from that of ``t_0``); with ``T = 1 ms``,
  five successive torques use the same status, the newest one published before ``t_k``. The phase ``d``
  keeps every message off the instants of the updates (for a law period that divides 5 ms, each status
  comes just after one): a message published at the very instant of an update would be handled after it
  (Drake drains the LCM queue after the updates of a time), and whether two event times built from
  different periods are equal is decided by rounding.
- *The delay a command sees.* ``u_k`` is published at ``t_k + d``, as soon as it is computed; the station
  applies the newest command it has received, so ``u_k`` acts over ``[t_k + d, t_k+1 + d)``.
- *Against the direct diagram* (:func:`acpp_drake.diagrams.build_joint_space_loop`), where ``u_k`` is
  computed from the exact state at ``t_k`` and acts over ``[t_k, t_k+1)``: at ``T = T_s`` the LCM loop is the
  direct loop with a one-sample measurement delay (``PlantEffects(delay=True)``: ``u_k`` from the state of
  ``t_k-1``, ``u_0`` and ``u_1`` from that of ``t_0``), up to ``d``, and with the gravity term evaluated by the
  driver at the current ``q`` (above). That is the timing of a real loop: at its cycle ``t_k`` the driver
  reports the state and applies the newest command, which was computed from the status of ``t_k-1``.
- *In a real-time process against a real driver* the two clocks are not aligned. Drake's Simulator drains
  the LCM queue once per step, and not while it waits for the wall clock, so a status that arrives while
  the controller waits for ``t_k`` is handled just after the update at ``t_k``: the law then uses a status
  between one and two law periods old.

Safety (:mod:`acpp_drake.safety`): every status is decoded and checked by a
:class:`~acpp_drake.safety.StatusGuard` before the law sees it (it decodes, the joint count, finite values,
stamps that neither go back nor jump, positions and speeds within the model file's limits), and the command
is formed by a :class:`~acpp_drake.safety.CommandGuard` (the law's torque clipped at the file's effort
limits, minus gravity, an optional torque rate limit, zero on a non-finite torque). A fault commands zero
torque, latched until the controller is restarted, and parks the law; so does the watchdog
(:class:`StatusWatchdog`) once no new status has arrived for ``watchdog_timeout``. Zero torque leaves the
arm to the driver's gravity compensation, and the station's driver clips the applied torque again, as the
arm does. The station's status link can be made lossy (:mod:`acpp_drake.lossy_link`) to test all of it.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import struct
import time
from dataclasses import dataclass, field
from typing import Iterator

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.manipulation import (
    IiwaCommandSender,
    IiwaControlMode,
    IiwaDriver,
    IiwaStatusSender,
    SimIiwaDriver,
    kIiwaLcmStatusPeriod,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamics
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    DiscreteValues,
    LeafSystem,
    PortDataType,
    System,
)
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import (
    Demultiplexer,
    LogVectorOutput,
    Saturation,
    VectorLogSink,
    ZeroOrderHold,
)

from acpp_drake import models, validation
from acpp_drake.diagrams import log_outputs, read_logs
from acpp_drake.metrics import settling_time
from acpp_drake.lossy_link import FATES, LinkFaults, LossyStatusPublisher, encode_status
from acpp_drake.plant_effects import MeasuredState, PlantEffects, apply_damping, effort_limits
from acpp_drake.safety import FAULT_KINDS, CommandGuard, Fault, RawBytesSerializer, StatusChecks, StatusGuard, parking_switch
from acpp_drake.trajectories import JointTrajectorySource

STATUS_CHANNEL = "IIWA_STATUS"
"""The channel of ``lcmt_iiwa_status`` (drake-iiwa-driver's and Drake's default)."""
COMMAND_CHANNEL = "IIWA_COMMAND"
"""The channel of ``lcmt_iiwa_command``."""
STATUS_PERIOD = kIiwaLcmStatusPeriod
"""The driver's status period, 5 ms (pydrake's ``kIiwaLcmStatusPeriod``)."""
PHASE = 1e-6
"""[s] The station publishes its periodic statuses, and the controller its commands, this long after the
multiples of their periods (module docstring), so that no message is published at the instant of an update
and which message an update sees never hangs on rounding."""

_log = logging.getLogger(__name__)

STOP_SPEED = 0.01
"""[rad/s] The damped stop after a fault ends, and holds the arm, once every joint is slower than this."""


class StatusWatchdog(LeafSystem):
    """Passes the torque command while status messages keep arriving, and commands zero torque, latched,
    once none has for longer than ``watchdog_timeout``.

    .. pydrake_system::

        name: StatusWatchdog
        input_ports:
        - status_time
        - torque
        output_ports:
        - actuation
        - tripped

    ``status_time`` is the time stamp of the newest status [s] (the :class:`~acpp_drake.safety.StatusGuard`'s
    ``status_time``: the ``utime`` of the newest status that passed its checks): a status is new when its stamp differs from the last one seen, so a driver
    that repeats a stale message counts as stopped. The stamp is the driver's clock and is only compared with
    itself; ages are measured on the controller's clock. The periodic update at ``t_k = k T`` (the law's
    period, simultaneous with the law's update) notes the time a new status was first seen and trips when
    ``t_k`` minus that time exceeds ``watchdog_timeout`` (counted in whole periods, so that a timeout that is
    a multiple of ``T`` is not decided by rounding): at the first update more than the timeout after the
    update that first saw the newest status. A trip is logged as a warning (logger ``acpp_drake.lcm``) and
    is latched: ``actuation`` is zero from then on and ``tripped`` is 1, until the controller is restarted
    (its estimates went on integrating stale measurements). Before the trip ``actuation`` is ``torque``
    (direct feedthrough). The initialization event takes the status present at start as seen at the
    initial time.

    Discrete state: ``[newest status stamp, time it was seen, tripped, trip time]``.

    Args:
        num_actuators: the size of ``torque`` and ``actuation``.
        period: the periodic update's period ``T`` [s] (the law's).
        watchdog_timeout: [s] see above (> ``period``).
        channel: the status channel's name, for the trip's log message.

    Raises:
        TypeError: if ``period`` or ``watchdog_timeout`` is not a real number.
        ValueError: if either is not > 0, or ``watchdog_timeout`` does not exceed ``period``.
    """

    def __init__(self, num_actuators: int, period: float, watchdog_timeout: float, channel: str = STATUS_CHANNEL):
        super().__init__()
        self.set_name("status_watchdog")
        self.period = validation.positive_scalar(period, "period")
        self.timeout = validation.positive_scalar(watchdog_timeout, "watchdog_timeout")
        if self.timeout <= self.period:
            raise ValueError(f"watchdog_timeout: must exceed the law's period {self.period:g} s, got {self.timeout:g} s")
        self._channel = channel
        # ages are whole periods: a timeout that is a multiple of T is not decided by rounding
        self._timeout_periods = self.timeout / self.period + 1e-9
        self._status_time = self.DeclareVectorInputPort("status_time", 1)
        self._torque = self.DeclareVectorInputPort("torque", num_actuators)
        self._state = self.DeclareDiscreteState(4)
        self.DeclareVectorOutputPort(
            "actuation", num_actuators, self._actuation, {self.input_port_ticket(self._torque.get_index()), self.discrete_state_ticket(self._state)}
        )
        self.DeclareVectorOutputPort("tripped", 1, self._tripped, {self.discrete_state_ticket(self._state)})
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    def _initialize(self, context: Context, discrete_state: DiscreteValues) -> None:
        discrete_state.set_value(self._state, [self._status_time.Eval(context)[0], context.get_time(), 0.0, 0.0])

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        stamp, seen, tripped, tripped_at = context.get_discrete_state(self._state).value()
        now = context.get_time()
        newest = self._status_time.Eval(context)[0]
        if newest != stamp:
            stamp, seen = newest, now
        if not tripped and round((now - seen) / self.period) > self._timeout_periods:
            tripped, tripped_at = 1.0, now
            _log.warning(
                "watchdog: no new status on %s for %.4g s (timeout %.4g s) at t = %.6g s: commanding zero torque "
                "until the controller is restarted", self._channel, now - seen, self.timeout, now,
            )  # fmt: skip
        discrete_state.set_value(self._state, [stamp, seen, tripped, tripped_at])

    def _actuation(self, context: Context, output: BasicVector) -> None:
        if context.get_discrete_state(self._state).value()[2]:
            output.SetZero()
        else:
            output.SetFromVector(self._torque.Eval(context))

    def _tripped(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._state).value()[2])

    def report(self, context: Context) -> dict:
        """``{"tripped": bool, "trip_time": s or None, "last_status_seen_at": s}`` from this system's context.

        Args:
            context: this system's context.

        Returns:
            the report (times [s] on the controller's clock).
        """
        stamp, seen, tripped, tripped_at = context.get_discrete_state(self._state).value()
        return {"tripped": bool(tripped), "trip_time": float(tripped_at) if tripped else None, "last_status_seen_at": float(seen)}


def _message_count(subscriber: LcmSubscriberSystem) -> int:
    """How many messages ``subscriber`` has received. pydrake binds no accessor of the count but
    ``WaitForMessage``, which returns it at once when asked to wait for more than -1 messages."""
    return subscriber.WaitForMessage(-1)


def _check_lcm(lcm) -> DrakeLcmInterface:
    if not isinstance(lcm, DrakeLcmInterface):
        raise TypeError(f"lcm: expected a DrakeLcm, got {type(lcm).__name__}")
    return lcm


def _check_channel(value, name: str) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name}: expected a non-empty channel name, got {value!r}")
    return value


class LcmController(Diagram):
    """A joint-space law on Drake's iiwa LCM interface (see :func:`build_lcm_controller`).

    .. pydrake_system::

        name: LcmController
        output_ports:
        - command
        - torque
        - estimated_state
        - desired_state
        - watchdog_tripped
        - fault
        - sampled_gravity
        - (every other vector output of the law, under its name, e.g. actuator_inertia_estimate)

    ``command`` is the torque sent (``clip(torque) - g(q_s)``, rate limited if asked, zero on a fault or
    once the watchdog trips), ``torque`` the law's ``actuation``, ``estimated_state`` the ``[q; v]`` of the
    newest status that passed the checks (measured position, estimated velocity), ``fault`` 1 while a fault
    forces the command to zero (:class:`~acpp_drake.safety.CommandGuard`), ``sampled_gravity`` the driver's
    ``g(q_s)`` the command was formed with (``command + sampled_gravity`` is the torque asked of the arm,
    within the effort limits). Holds an ``LcmInterfaceSystem`` on its ``lcm``, so that it receives messages
    while it is simulated, alone or in a larger diagram. Keeps the law, its control plant and the gravity
    model referenced.

    Args:
        controller: the law (checked by :func:`build_lcm_controller`, which builds this).
        lcm: the bus.
        desired: the System with outputs ``desired_state`` and ``desired_acceleration``.
        model: the arm (the gravity model, the checks' limits and the effort limits are its file's).
        watchdog_timeout: the :class:`StatusWatchdog`'s timeout [s].
        effort_limits_option: True (the model file's limits) or one limit per joint [N m].
        status_wait: how long [s] of wall time the status subscriber waits for a first status at initialization.
        status_channel, command_channel: the two channels.
        checks: the :class:`~acpp_drake.safety.StatusChecks` of the status guard, or None (its defaults).
        torque_rate_limit: the :class:`~acpp_drake.safety.CommandGuard`'s rate limit [N m/s], or None.

    Raises:
        TypeError: as :class:`~acpp_drake.safety.StatusGuard` and :class:`~acpp_drake.safety.CommandGuard`.
        ValueError: if the law has no period, the model's actuators are not in joint order or its state does not
            fit the law, a limit, period or wait is not > 0, or the timeout does not exceed the law's period.
    """

    def __init__(self, controller, lcm, desired, model, watchdog_timeout, effort_limits_option, status_wait,
                 status_channel, command_channel, checks, torque_rate_limit):  # fmt: skip
        super().__init__()
        self.law = controller
        self.period = _law_period(controller)
        self.lcm = lcm
        self.status_channel, self.command_channel = status_channel, command_channel
        self.model = str(model)
        gravity_plant = models.make_control_plant(model)
        self._plants = [gravity_plant]
        n = gravity_plant.num_velocities()
        if not np.array_equal(validation.fully_actuated_plant(gravity_plant, "model"), np.eye(n)):
            raise ValueError(
                f"model: {str(model)!r} declares its actuators in another order than its joints; "
                "the iiwa messages carry joint torques in joint order"
            )
        if controller.GetInputPort("estimated_state").size() != 2 * n:
            raise ValueError(
                f"controller: its estimated_state input has {controller.GetInputPort('estimated_state').size()} entries "
                f"but model {str(model)!r} has {2 * n} states"
            )
        self.effort_limits = effort_limits(models.effort_limits(model), PlantEffects(effort_limits=effort_limits_option))
        status_wait = validation.positive_scalar(status_wait, "status_wait")

        builder = DiagramBuilder()
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
        subscriber = builder.AddNamedSystem(
            "status_subscriber",
            LcmSubscriberSystem(status_channel, RawBytesSerializer(), lcm, wait_for_message_on_initialization_timeout=status_wait),
        )
        self.status_subscriber = subscriber
        self.status_guard = builder.AddSystem(StatusGuard(gravity_plant, self.period, checks, status_channel))
        builder.Connect(subscriber.get_output_port(), self.status_guard.GetInputPort("status"))
        source = builder.AddNamedSystem("desired", desired)
        law_state, _ = parking_switch(builder, self.status_guard, source.GetOutputPort("desired_state"))
        state = self.status_guard.GetOutputPort("measured_state")

        builder.AddSystem(controller)
        builder.Connect(law_state, controller.GetInputPort("estimated_state"))
        builder.Connect(source.GetOutputPort("desired_state"), controller.GetInputPort("desired_state"))
        if controller.HasInputPort("desired_acceleration"):
            builder.Connect(source.GetOutputPort("desired_acceleration"), controller.GetInputPort("desired_acceleration"))

        # tau_command = clip(tau_law) - g(q_s), g sampled at t_k from the same status as the law.
        gravity = builder.AddNamedSystem(
            "driver_gravity", InverseDynamics(gravity_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
        )
        builder.Connect(state, gravity.get_input_port_estimated_state())
        held_gravity = builder.AddNamedSystem("sampled_gravity", ZeroOrderHold(self.period, n))
        builder.Connect(gravity.get_output_port_generalized_force(), held_gravity.get_input_port())
        # The damped stop after a fault: D = e / v_max per joint (the full effort only at the velocity limit).
        speed_limits = gravity_plant.GetVelocityUpperLimits()
        self.stop_damping = self.effort_limits / np.where(np.isfinite(speed_limits) & (speed_limits > 0), speed_limits, np.pi)
        self.command_guard = builder.AddSystem(
            CommandGuard(self.effort_limits, self.period, torque_rate_limit, stop_damping=self.stop_damping, stop_speed=STOP_SPEED)
        )
        builder.Connect(state, self.command_guard.GetInputPort("measured_state"))
        builder.Connect(controller.GetOutputPort("actuation"), self.command_guard.GetInputPort("torque"))
        builder.Connect(held_gravity.get_output_port(), self.command_guard.GetInputPort("gravity"))
        builder.Connect(self.status_guard.GetOutputPort("fault"), self.command_guard.GetInputPort("status_fault"))
        self.watchdog = builder.AddSystem(StatusWatchdog(n, self.period, watchdog_timeout, status_channel))
        builder.Connect(self.status_guard.GetOutputPort("status_time"), self.watchdog.GetInputPort("status_time"))
        builder.Connect(self.command_guard.GetOutputPort("command"), self.watchdog.GetInputPort("torque"))
        sender = builder.AddNamedSystem("command_sender", IiwaCommandSender(n, IiwaControlMode.kTorqueOnly))
        builder.Connect(self.watchdog.GetOutputPort("actuation"), sender.GetInputPort("torque"))
        publisher = builder.AddNamedSystem(
            "command_publisher",
            LcmPublisherSystem.Make(
                command_channel, lcmt_iiwa_command, lcm, publish_period=self.period, use_cpp_serializer=True,
                publish_offset=PHASE,
            ),
        )  # fmt: skip
        builder.Connect(sender.get_output_port(), publisher.get_input_port())

        builder.ExportOutput(self.watchdog.GetOutputPort("actuation"), "command")
        builder.ExportOutput(controller.GetOutputPort("actuation"), "torque")
        builder.ExportOutput(state, "estimated_state")
        builder.ExportOutput(source.GetOutputPort("desired_state"), "desired_state")
        builder.ExportOutput(self.watchdog.GetOutputPort("tripped"), "watchdog_tripped")
        builder.ExportOutput(self.command_guard.GetOutputPort("fault"), "fault")
        builder.ExportOutput(held_gravity.get_output_port(), "sampled_gravity")
        for index in range(controller.num_output_ports()):
            port = controller.get_output_port(index)
            if port.get_name() != "actuation" and port.get_data_type() == PortDataType.kVectorValued:
                builder.ExportOutput(port, port.get_name())
        builder.BuildInto(self)
        self.set_name("lcm_controller")

    def status_received(self) -> int:
        """The number of status messages this controller has received."""
        return _message_count(self.status_subscriber)

    def watchdog_report(self, root_context: Context) -> dict:
        """The watchdog's :meth:`StatusWatchdog.report` in the Context of the diagram holding this controller.

        Args:
            root_context: the root Context of the simulated diagram.

        Returns:
            the report.
        """
        return self.watchdog.report(self.watchdog.GetMyContextFromRoot(root_context))

    def faults(self, root_context: Context) -> list[Fault]:
        """The latched faults (:mod:`acpp_drake.safety`), in the Context of the diagram holding this
        controller: the status guard's, then the command guard's; empty if none.

        Args:
            root_context: the root Context of the simulated diagram.

        Returns:
            the faults (at most one per guard).
        """
        faults = [
            self.status_guard.fault(self.status_guard.GetMyContextFromRoot(root_context)),
            self.command_guard.fault(self.command_guard.GetMyContextFromRoot(root_context)),
        ]
        return [fault for fault in faults if fault is not None]

    def rate_limited_samples(self, root_context: Context) -> int:
        """How many periods' commands the torque rate limit changed (0 without a limit).

        Args:
            root_context: the root Context of the simulated diagram.

        Returns:
            the count.
        """
        return self.command_guard.rate_limited_samples(self.command_guard.GetMyContextFromRoot(root_context))


def _law_period(controller) -> float:
    period = getattr(controller, "period", None)
    if period is None:
        raise ValueError("controller: has no 'period' (a sampled law of the library, or its compiled form, has one)")
    return validation.positive_scalar(period, "period")


def build_lcm_controller(
    controller: System,
    lcm: DrakeLcmInterface,
    desired,
    *,
    model: models.ModelSource = "lbr4p",
    watchdog_timeout: float = 0.05,
    effort_limits: bool | tuple[float, ...] = True,
    status_wait: float = 10.0,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
    checks: StatusChecks | None = None,
    torque_rate_limit: float | tuple[float, ...] | None = None,
) -> LcmController:
    """The joint-space ``controller`` on Drake's iiwa LCM interface, as one Diagram (:class:`LcmController`).

    ``lcmt_iiwa_status`` on ``status_channel`` -> the :class:`~acpp_drake.safety.StatusGuard` (``checks``, a
    :class:`~acpp_drake.safety.StatusChecks`; default its defaults) -> ``[q; v]`` (measured position,
    estimated velocity) into ``controller``'s ``estimated_state``; ``desired`` (a set-point vector, a Drake
    ``Trajectory`` of ``q_d(t)``, or a System with outputs ``desired_state`` and ``desired_acceleration``)
    into its ``desired_state`` (and ``desired_acceleration``, if it has one); its ``actuation``, clipped at
    ``effort_limits`` (True: the model file's; or one limit per joint [N m]), minus the driver's gravity
    compensation ``g(q)`` (links of ``model``, sampled with the law at its period), through the
    :class:`~acpp_drake.safety.CommandGuard` (a damped stop on a fault, ``D = e / v_max`` per joint from the
    file's effort and velocity limits, then a hold where the arm stopped; ``torque_rate_limit`` [N m/s] per
    joint or None, the message clipped at the effort limits), the :class:`StatusWatchdog` (``watchdog_timeout`` [s],
    > the law's period and the 5 ms status period), ``IiwaCommandSender`` in ``kTorqueOnly`` mode and an
    ``LcmPublisherSystem`` on ``command_channel`` at the law's period, :data:`PHASE` after each sample: the
    command leaves as soon as it is computed. :meth:`LcmController.faults` lists the latched faults.

    ``controller`` is any sampled joint-space law of the library (``estimated_state``, ``desired_state``,
    optionally ``desired_acceleration`` in, ``actuation`` out, a ``period``), Python or compiled
    (:func:`acpp_drake.compiled.compile_controller`). At initialization the controller waits up to
    ``status_wait`` seconds of wall time for a first status (Drake raises ``RuntimeError`` if none comes),
    so its first update already uses a measurement. Sampling semantics and the torque-only convention: the
    module docstring.

    Args:
        controller: the law (see above).
        lcm: the bus (a ``DrakeLcm``).
        desired: the set-point, ``Trajectory`` or source System (see above).
        model: the arm (see above).
        watchdog_timeout: [s] see above.
        effort_limits: see above.
        status_wait: [s] see above (> 0).
        status_channel: the status channel (non-empty).
        command_channel: the command channel (non-empty).
        checks: see above, or None.
        torque_rate_limit: see above, or None.

    Returns:
        the controller Diagram.

    Raises:
        TypeError: if ``controller`` is not a System or ``lcm`` not a ``DrakeLcmInterface``, or as
            :class:`LcmController`.
        ValueError: if the law lacks a port or a period, ``watchdog_timeout`` does not exceed the 5 ms status
            period, ``desired`` lacks an output, a channel is empty, or as :class:`LcmController`.
    """
    if not isinstance(controller, System):
        raise TypeError(f"controller: expected a Drake System, got {type(controller).__name__}")
    for name in ("estimated_state", "desired_state"):
        if not controller.HasInputPort(name):
            raise ValueError(f"controller: has no input port named '{name}'")
    if not controller.HasOutputPort("actuation"):
        raise ValueError("controller: has no output port named 'actuation'")
    _law_period(controller)
    timeout = validation.positive_scalar(watchdog_timeout, "watchdog_timeout")
    if timeout <= STATUS_PERIOD:
        raise ValueError(
            f"watchdog_timeout: must exceed the driver's status period {STATUS_PERIOD:g} s (else it trips in normal "
            f"operation), got {timeout:g} s"
        )
    n = controller.GetInputPort("estimated_state").size() // 2
    if isinstance(desired, System):
        for name in ("desired_state", "desired_acceleration"):
            if not desired.HasOutputPort(name):
                raise ValueError(f"desired: a source System needs an output named '{name}'")
    else:
        desired = JointTrajectorySource(desired, n)
    return LcmController(
        controller, _check_lcm(lcm), desired, model, watchdog_timeout, effort_limits, status_wait,
        _check_channel(status_channel, "status_channel"), _check_channel(command_channel, "command_channel"),
        StatusChecks() if checks is None else checks, torque_rate_limit,
    )  # fmt: skip


class CommandDecoder(LeafSystem):
    """The station's side of the command channel: decodes each ``lcmt_iiwa_command`` in Python and applies its
    torque, or rejects it and keeps the last command that decoded.

    .. pydrake_system::

        name: CommandDecoder
        input_ports:
        - lcmt_iiwa_command
        output_ports:
        - torque
        - rejected

    The input is the newest message's bytes (an ``LcmSubscriberSystem`` with
    :class:`~acpp_drake.safety.RawBytesSerializer`). A message is rejected when it does not decode (random or
    truncated bytes: Drake's C++ decoder would abort the station's process), has another torque count than the
    arm (or positions of another count: torque-only mode sends none), or holds a torque that is not finite; the station keeps publishing statuses, so the controller's
    checks see the link alive. ``torque`` is the newest message's torque when it is good, the last good one
    otherwise (zero before any), as Drake's ``IiwaCommandReceiver`` in torque-only mode reads it: no sample
    of delay. ``rejected`` counts the rejected messages (a per-step update compares the bytes with the last
    ones seen); each is logged as a warning (logger ``acpp_drake.lcm``).

    Args:
        num_joints: the arm's joint count.
        channel: the command channel's name, for the log message.
    """

    def __init__(self, num_joints: int, channel: str = COMMAND_CHANNEL):
        super().__init__()
        self._n, self._channel = int(num_joints), channel
        self._input = self.DeclareAbstractInputPort("lcmt_iiwa_command", AbstractValue.Make(b""))
        # [last bytes seen, last good torque, rejected count]
        self._state = self.DeclareAbstractState(AbstractValue.Make((b"", np.zeros(self._n), 0)))
        self.DeclareVectorOutputPort("torque", self._n, self._torque, {self.all_sources_ticket()})
        self.DeclareVectorOutputPort("rejected", 1, lambda c, out: out.SetAtIndex(0, self.rejected(c)), {self.all_sources_ticket()})
        self.DeclarePerStepUnrestrictedUpdateEvent(self._update)

    def decode(self, data: bytes):
        """The torque of ``data``, or None for bytes the station rejects (see above).

        Args:
            data: one message's bytes.

        Returns:
            the torque (``num_joints``,) [N m], or None.
        """
        try:
            message = lcmt_iiwa_command.decode(bytes(data))
        except (ValueError, IndexError, OSError, struct.error):
            return None
        torque = np.asarray(message.joint_torque, dtype=float)
        if message.num_torques != self._n or message.num_joints not in (0, self._n) or torque.shape != (self._n,) or not np.all(np.isfinite(torque)):
            return None  # torque-only mode sends no positions (num_joints 0)
        return torque

    def rejected(self, context: Context) -> int:
        """The messages rejected so far (see above).

        Args:
            context: this system's context.

        Returns:
            the count.
        """
        return int(context.get_abstract_state(0).get_value()[2])

    def _torque(self, context: Context, output: BasicVector) -> None:
        data = self._input.Eval(context)
        torque = self.decode(data) if data else None
        output.SetFromVector(context.get_abstract_state(0).get_value()[1] if torque is None else torque)

    def _update(self, context: Context, state) -> None:
        data = self._input.Eval(context)
        seen, good, rejected = context.get_abstract_state(0).get_value()
        if data == seen:
            return
        torque = self.decode(data) if data else None
        if torque is None and data:
            rejected += 1
            _log.warning("station: rejected command %d on %s at t = %.6g s (%d bytes that are not an %d-joint lcmt_iiwa_command with finite torques)",
                         rejected, self._channel, context.get_time(), len(data), self._n)  # fmt: skip
        state.get_mutable_abstract_state(0).set_value((bytes(data), good if torque is None else torque, rejected))


class LcmStation(Diagram):
    """The simulated station: the library's true plant behind Drake's ``SimIiwaDriver`` on LCM (see
    :func:`build_lcm_station`).

    .. pydrake_system::

        name: LcmStation
        output_ports:
        - state
        - applied_torque
        - command

    ``state`` is the true ``[q; v]``, ``applied_torque`` the torque on the joints (the driver's gravity
    compensation plus the command, clipped), ``command`` the newest torque command received. Holds an
    ``LcmInterfaceSystem`` on its ``lcm``. ``plant`` is the true plant, ``effort_limits`` the limits the
    driver applies, ``damping`` the joint damping its Context needs (:func:`apply_damping`), or None.

    Args:
        model: the arm.
        lcm: the bus.
        status_period: the status period [s] (> 0).
        effects: the plant's imperfections (see :func:`build_lcm_station`), or None.
        status_channel, command_channel: the two channels.
        plant_options: the keyword arguments of :func:`acpp_drake.models.add_true_plant`.
        link_faults: the lossy link's :class:`~acpp_drake.lossy_link.LinkFaults`, or None (Drake's sender).

    Raises:
        TypeError: if ``effects`` or ``link_faults`` is of the wrong type, or as
            :func:`acpp_drake.models.add_true_plant`.
        ValueError: for a ``status_period`` not > 0, ``effects`` that do not fit the plant or ask for a
            delay, a bad link fault model, or as :func:`acpp_drake.models.add_true_plant`.
    """

    def __init__(self, model, lcm, status_period, effects, status_channel, command_channel, plant_options, link_faults):
        super().__init__()
        self.model = str(model)
        self.lcm = lcm
        self.status_period = validation.positive_scalar(status_period, "status_period")
        self.status_channel, self.command_channel = status_channel, command_channel
        builder = DiagramBuilder()
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
        plant, _ = models.add_true_plant(builder, model, **plant_options)
        self.plant = plant
        n = plant.num_velocities()
        if effects is not None:
            if not isinstance(effects, PlantEffects):
                raise TypeError(f"effects: expected a PlantEffects, got {type(effects).__name__}")
            effects.check(n, plant.num_actuators())
            if effects.delay:
                raise ValueError(
                    "effects: delay is not offered by the station: over LCM the status a torque is computed from is already one sample old"
                )
        driver_model = models.make_control_plant(model)  # the driver's own model: the file's links
        self._plants = [driver_model]
        driver_config = IiwaDriver(control_mode="torque_only", lcm_status_period=self.status_period)
        driver = builder.AddNamedSystem("driver", SimIiwaDriver(driver_config, driver_model))
        instance = plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).model_instance()
        builder.Connect(plant.get_state_output_port(instance), driver.GetInputPort("state"))
        builder.Connect(plant.get_generalized_contact_forces_output_port(instance), driver.GetInputPort("generalized_contact_forces"))
        applied = driver.GetOutputPort("actuation")
        rated = models.effort_limits(model)
        self.effort_limits = effort_limits(rated, PlantEffects(effort_limits=True))
        if effects is not None and not isinstance(effects.effort_limits, bool):
            self.effort_limits = np.minimum(self.effort_limits, effort_limits(rated, effects))
        # The driver's clip (the true plant applies whatever it receives: models.add_true_plant).
        saturation = builder.AddNamedSystem("effort_limits", Saturation(-self.effort_limits, self.effort_limits))
        builder.Connect(applied, saturation.get_input_port())
        applied = saturation.get_output_port()
        builder.Connect(applied, plant.get_actuation_input_port())
        self.damping = None if effects is None or effects.damping is None else np.array(effects.damping, dtype=float)

        # The command is decoded in Python: Drake's C++ decoder aborts the process on bytes that do not decode.
        subscriber = builder.AddNamedSystem("command_subscriber", LcmSubscriberSystem(command_channel, RawBytesSerializer(), lcm))
        self.command_subscriber = subscriber
        receiver = self.command_receiver = builder.AddNamedSystem("command_receiver", CommandDecoder(n, command_channel))
        builder.Connect(subscriber.get_output_port(), receiver.get_input_port())
        builder.Connect(receiver.GetOutputPort("torque"), driver.GetInputPort("torque"))

        if link_faults is None:
            sender = builder.AddNamedSystem("status_sender", IiwaStatusSender(n))
        else:
            if not isinstance(link_faults, LinkFaults):
                raise TypeError(f"link_faults: expected a LinkFaults, got {type(link_faults).__name__}")
            sender = builder.AddSystem(LossyStatusPublisher(
                n, lcm, status_channel, self.status_period, PHASE, link_faults, driver_model.GetPositionUpperLimits(),
                driver_model.GetVelocityUpperLimits(),
            ))  # fmt: skip
        position, velocity = driver.GetOutputPort("position_measured"), driver.GetOutputPort("velocity_estimated")
        if effects is not None and effects.measures:  # noise and quantisation drawn per status message
            sensor = builder.AddSystem(MeasuredState(plant.num_positions(), n, self.status_period, effects))
            builder.Connect(plant.get_state_output_port(), sensor.get_input_port())
            split = builder.AddNamedSystem("measured_split", Demultiplexer([plant.num_positions(), n]))
            builder.Connect(sensor.get_output_port(), split.get_input_port())
            position, velocity = split.get_output_port(0), split.get_output_port(1)
        builder.Connect(driver.GetOutputPort("position_commanded"), sender.GetInputPort("position_commanded"))
        builder.Connect(position, sender.GetInputPort("position_measured"))
        builder.Connect(velocity, sender.GetInputPort("velocity_estimated"))
        builder.Connect(applied, sender.GetInputPort("torque_commanded"))
        builder.Connect(applied, sender.GetInputPort("torque_measured"))
        builder.Connect(driver.GetOutputPort("torque_external"), sender.GetInputPort("torque_external"))
        if link_faults is None:
            self.status_publisher = builder.AddNamedSystem(
                "status_publisher",
                LcmPublisherSystem.Make(
                    status_channel, lcmt_iiwa_status, lcm, publish_period=self.status_period, use_cpp_serializer=True,
                    publish_offset=self.status_period + PHASE,
                ),
            )  # fmt: skip
            builder.Connect(sender.get_output_port(), self.status_publisher.get_input_port())
        else:
            self.status_publisher = sender
        self.link = None if link_faults is None else sender

        builder.ExportOutput(plant.get_state_output_port(), "state")
        builder.ExportOutput(applied, "applied_torque")
        builder.ExportOutput(receiver.GetOutputPort("torque"), "command")
        builder.BuildInto(self)
        self.set_name("lcm_station")

    def publish_status(self, root_context: Context) -> None:
        """Publishes the status of the current time now. The periodic status starts one period after the
        initial time; the status of the initial time is this call's, made before the first step (a
        controller waits for it at its initialization): :func:`simulate_lcm_loop` and the programs do.

        Args:
            root_context: the root Context of the simulated diagram.
        """
        self.status_publisher.ForcedPublish(self.status_publisher.GetMyContextFromRoot(root_context))

    def commands_received(self) -> int:
        """The number of command messages this station has received (the rejected ones included)."""
        return _message_count(self.command_subscriber)

    def commands_rejected(self, root_context: Context) -> int:
        """The number of command messages the station rejected (:class:`CommandDecoder`), in the Context of the
        diagram holding it.

        Args:
            root_context: that diagram's root context.

        Returns:
            the count.
        """
        return self.command_receiver.rejected(self.command_receiver.GetMyContextFromRoot(root_context))

    def prepare(self, root_context: Context, q0, v0=None) -> None:
        """Sets the true plant's initial state ``[q0; v0]`` (``v0`` None: at rest) and its joint damping.

        Args:
            root_context: the root Context of the simulated diagram.
            q0: the initial positions, ``(n,)``.
            v0: the initial velocities, ``(n,)``, or None.

        Raises:
            ValueError: for a ``q0`` or ``v0`` of the wrong length or with a non-finite entry.
            TypeError: for a ``q0`` or ``v0`` that is not numeric.
        """
        n = self.plant.num_positions()
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        if self.damping is not None:
            apply_damping(self.plant, plant_context, self.damping)
        v0 = np.zeros(self.plant.num_velocities()) if v0 is None else validation.vector(v0, self.plant.num_velocities(), "v0")
        self.plant.SetPositionsAndVelocities(plant_context, np.concatenate([validation.vector(q0, n, "q0"), v0]))


def build_lcm_station(
    model: models.ModelSource,
    lcm: DrakeLcmInterface,
    *,
    status_period: float = STATUS_PERIOD,
    actuator_set: str | None = None,
    reflected_inertia_scale: float = 1.0,
    payload: models.Payload | None = None,
    true_mass_scale: float = 1.0,
    true_inertia_scale: float = 1.0,
    effects: PlantEffects | None = None,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
    link_faults: LinkFaults | None = None,
) -> LcmStation:
    """The stand-in for the arm's driver, as one Diagram (:class:`LcmStation`).

    The library's true plant of ``model`` (:func:`acpp_drake.models.add_true_plant` with ``actuator_set``,
    ``reflected_inertia_scale``, ``payload``, ``true_mass_scale``, ``true_inertia_scale``: links plus the
    reflected rotor inertia of the URDF) behind Drake's ``SimIiwaDriver`` in torque-only mode, whose model is
    the file's links: the newest ``lcmt_iiwa_command`` received on ``command_channel`` plus the driver's
    gravity compensation, clipped at the file's effort limits, drives the plant; ``lcmt_iiwa_status`` is
    published on ``status_channel`` every ``status_period`` (the driver's 5 ms), from one period after the
    initial time (:meth:`LcmStation.publish_status` sends the first). Until a command arrives the
    driver applies its gravity compensation alone.

    ``effects`` (:class:`~acpp_drake.plant_effects.PlantEffects`): ``effort_limits`` given as values lower
    the driver's limits (True or False keep the file's: the driver always limits); ``damping`` is set in the
    plant's Context by :meth:`LcmStation.prepare`; noise and quantisation of the status's measured
    position and velocity are drawn per status message; ``delay`` is refused (the LCM loop has one already).

    ``link_faults`` (a :class:`~acpp_drake.lossy_link.LinkFaults`, seeded): the statuses go through a lossy
    link (:class:`~acpp_drake.lossy_link.LossyStatusPublisher`: dropped, duplicated, reordered, delayed,
    corrupted, an outage); ``LcmStation.link`` is that publisher (None without faults). With a perfect link
    the bytes on the bus are those of Drake's ``IiwaStatusSender``.

    Args:
        model: the arm (see above).
        lcm: the bus (a ``DrakeLcm``).
        status_period: [s] see above.
        actuator_set, reflected_inertia_scale, payload, true_mass_scale, true_inertia_scale: the true plant's
            (see above).
        effects: see above, or None.
        status_channel: the status channel (non-empty).
        command_channel: the command channel (non-empty).
        link_faults: see above, or None.

    Returns:
        the station Diagram.

    Raises:
        TypeError: if ``lcm`` is not a ``DrakeLcmInterface``, or as :class:`LcmStation`.
        ValueError: if a channel is empty, or as :class:`LcmStation`.
    """
    return LcmStation(
        model, _check_lcm(lcm), status_period, effects, _check_channel(status_channel, "status_channel"),
        _check_channel(command_channel, "command_channel"),
        dict(actuator_set=actuator_set, reflected_inertia_scale=reflected_inertia_scale, payload=payload,
             mass_scale=true_mass_scale, inertia_scale=true_inertia_scale), link_faults,
    )  # fmt: skip


@dataclass
class Message:
    """One message seen on the bus: its stamp [s], the wall time it was handled, and its vector.

    Args:
        utime: the message's stamp [s] (its ``utime`` in seconds).
        wall: the wall time [s] (``time.perf_counter``) its handler ran.
        values: status: ``[q; v]`` measured; command: the torques.
    """

    utime: float
    wall: float
    values: np.ndarray


class LcmTap:
    """Decodes and records every message on the ``lcmt_iiwa_status`` and ``lcmt_iiwa_command`` channels of an
    LCM, like ``lcm-spy``: the bus's own count of what was published, independent of the systems that
    receive it. ``messages[channel]`` lists each decoded :class:`Message` (status: ``[q; v]`` measured;
    command: the torques), ``errors[channel]`` the messages that failed to decode or had the wrong size.
    The handlers run when the LCM is handled (in a Simulator: by its ``LcmInterfaceSystem``, once per step)
    and only note the bytes and the wall time: a message is decoded when ``messages`` or ``errors`` is read,
    so that the tap costs a loop almost nothing.

    Args:
        lcm: the bus to subscribe to.
        num_joints: the joint count a well-formed message has.
        status_channel: the status channel.
        command_channel: the command channel.
    """

    def __init__(self, lcm: DrakeLcmInterface, num_joints: int, status_channel: str = STATUS_CHANNEL, command_channel: str = COMMAND_CHANNEL):
        self.num_joints = num_joints
        self.status_channel, self.command_channel = status_channel, command_channel
        self._kinds = {status_channel: lcmt_iiwa_status, command_channel: lcmt_iiwa_command}
        self._raw: dict[str, list[tuple[float, bytes]]] = {status_channel: [], command_channel: []}
        self._messages: dict[str, list[Message]] = {status_channel: [], command_channel: []}
        self._errors: dict[str, list[str]] = {status_channel: [], command_channel: []}
        for channel in self._kinds:
            lcm.Subscribe(channel, lambda data, channel=channel: self._raw[channel].append((time.perf_counter(), data)))

    def _decode(self) -> None:
        for channel, raw in self._raw.items():
            for wall, data in raw:
                self._decode_one(channel, self._kinds[channel], wall, data)
            raw.clear()

    @property
    def messages(self) -> dict[str, list[Message]]:
        self._decode()
        return self._messages

    @property
    def errors(self) -> dict[str, list[str]]:
        self._decode()
        return self._errors

    def _decode_one(self, channel: str, kind, wall: float, data: bytes) -> None:
        try:
            message = kind.decode(data)
        except (ValueError, IndexError, OSError, struct.error) as error:  # lcm-gen's decoders raise these on bad bytes
            self._errors[channel].append(f"{type(error).__name__}: {error}")
            return
        n = self.num_joints
        if kind is lcmt_iiwa_status:
            ok = message.num_joints == n and len(message.joint_position_measured) == n and len(message.joint_velocity_estimated) == n
            values = np.concatenate([message.joint_position_measured, message.joint_velocity_estimated]) if ok else None
        else:
            ok = message.num_torques == n and message.num_joints == 0 and len(message.joint_torque) == n
            values = np.array(message.joint_torque) if ok else None
        if not ok or not np.all(np.isfinite(values)):
            self._errors[channel].append(f"malformed message at utime {message.utime}")
            return
        self._messages[channel].append(Message(message.utime * 1e-6, wall, values))

    def counts(self) -> dict[str, int]:
        """The number of messages seen per channel (decoded or not)."""
        return {channel: len(self._messages[channel]) + len(self._errors[channel]) + len(raw) for channel, raw in self._raw.items()}


def status_message(q, v, utime: int) -> bytes:
    """An encoded ``lcmt_iiwa_status`` with measured position ``q``, estimated velocity ``v`` and stamp
    ``utime`` [us] (the other fields zero): what a scripted driver publishes.

    Args:
        q: the measured positions [rad].
        v: the estimated velocities [rad/s].
        utime: the stamp [us].

    Returns:
        the encoded message.
    """
    zeros = np.zeros(len(q))
    return encode_status(utime, q, v, zeros, zeros, zeros, zeros)


def command_timing(messages: list[Message], realtime_rate: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``(lateness, intervals)`` of messages recorded by an :class:`LcmTap` [s]: each one's wall-clock time
    minus its stamp (over ``realtime_rate``), relative to the earliest, so 0 is on the best-aligned real-time
    schedule; and the wall time between consecutive ones.

    Args:
        messages: the tap's messages of one channel, in order.
        realtime_rate: the simulated seconds per wall second the loop ran at.

    Returns:
        ``(lateness, intervals)`` [s], arrays of one entry per message and one fewer.
    """
    stamps = np.array([m.utime for m in messages])
    walls = np.array([m.wall for m in messages])
    offsets = walls - stamps / realtime_rate
    return (offsets - offsets.min() if offsets.size else offsets), np.diff(walls)


@contextlib.contextmanager
def frozen_garbage() -> Iterator[None]:
    """Inside the block Python's cyclic garbage collector leaves the objects alive at its start alone
    (``gc.collect(); gc.freeze()``, ``gc.unfreeze()`` after): a full collection otherwise scans every object
    the process holds, which paused a real-time loop for 40-70 ms on this project's machine (about 1e5
    objects), against a few ms with them frozen. The real-time programs and paced loops run inside it."""
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


LOG_NAMES = {"estimated_state": "measured_state", "actuator_inertia_estimate": "estimate"}
"""Logs of a controller's outputs are named as :func:`acpp_drake.diagrams.simulate` names its logs where
they mean the same (its own ``estimated_state`` is what it measured): ``names`` of
:func:`acpp_drake.diagrams.log_outputs`."""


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
    model: models.ModelSource = "lbr4p",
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
    lcm = DrakeLcm("memq://") if lcm is None else _check_lcm(lcm)
    channels = dict(status_channel=status_channel, command_channel=command_channel)
    station = build_lcm_station(model, lcm, **channels, **(station_options or {}))
    lcm_controller = build_lcm_controller(controller, lcm, desired, model=model, **channels, **controller_options)
    log_period = validation.positive_scalar(lcm_controller.period if log_period is None else log_period, "log_period")
    builder = DiagramBuilder()
    builder.AddSystem(station)
    builder.AddSystem(lcm_controller)
    loggers = {name: LogVectorOutput(station.GetOutputPort(name), builder, log_period) for name in ("state", "applied_torque")}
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
        logs: see above.
        messages_published: the messages on the bus per channel.
        messages_received: the status messages the controller received and the command messages the station
            received, per channel.
        decode_errors: per channel, the messages the tap could not decode.
        watchdog: :meth:`StatusWatchdog.report`.
        faults: see above.
        rate_limited_samples: see above.
        link_fates: see above.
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
    """One run of the LCM loop as a spec :func:`acpp_drake.runs.execute_all` runs on processes or Dask.

    ``law`` (a :class:`~acpp_drake.runs.JointSpaceRun`) gives the law (its ``make_controller``) and the task:
    ``q0``, ``q_d``, ``duration``, ``model``, the true plant's ``actuator_set`` and ``reflected_inertia_scale``,
    the integration ``accuracy``. ``link_faults``: the station's lossy link; ``controller_options``: the
    other keyword arguments of :func:`build_lcm_controller` (``checks``, ``torque_rate_limit``,
    ``watchdog_timeout``, ...), as ``(name, value)`` pairs. :meth:`execute` returns the loop's logs
    (:func:`build_lcm_loop`'s loggers) and, as arrays, the run's outcome: ``faults`` (one row per latched
    fault: kind index in :data:`acpp_drake.safety.FAULT_KINDS`, time, stamp or NaN, joint or 0, value),
    ``watchdog`` (``[tripped, trip time or NaN]``), ``rate_limited_samples``, ``messages`` (statuses
    published, statuses received, commands published), ``link_fates`` (the lossy link's ``fates`` in
    :data:`acpp_drake.lossy_link.FATES` order; zeros without faults), ``stop_damping`` (the controller's ``D``
    of the damped stop, per joint).

    Args:
        name: the run's name (its key in :func:`acpp_drake.runs.execute_all`).
        law: see above.
        link_faults: see above, or None (a perfect link).
        controller_options: see above.
    """

    name: str
    law: object
    link_faults: LinkFaults | None = None
    controller_options: tuple = ()

    def execute(self) -> dict[str, np.ndarray]:
        law = self.law
        loop = build_lcm_loop(
            law.make_controller(), np.array(law.q_d),
            station_options=dict(actuator_set=law.actuator_set, reflected_inertia_scale=law.reflected_inertia_scale,
                                 link_faults=self.link_faults),
            **{"model": law.model, **dict(self.controller_options)},
        )  # fmt: skip
        run = simulate_lcm_loop(loop, np.array(law.q0), law.duration, accuracy=law.accuracy)
        logs = dict(run.logs)
        logs["faults"] = np.array(
            [[FAULT_KINDS.index(f.kind), f.time, np.nan if f.stamp is None else f.stamp, f.joint or 0, f.value] for f in run.faults]
        ).reshape(-1, 5)  # fmt: skip
        logs["watchdog"] = np.array([float(run.watchdog["tripped"]), np.nan if run.watchdog["trip_time"] is None else run.watchdog["trip_time"]])
        logs["rate_limited_samples"] = np.array(run.rate_limited_samples)
        logs["messages"] = np.array([
            run.messages_published[loop.station.status_channel], run.messages_received[loop.station.status_channel],
            run.messages_published[loop.station.command_channel],
        ])  # fmt: skip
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
        q_d, limits = np.array(self.law.q_d), models.effort_limits(self.law.model)
        error = np.linalg.norm(logs["q"] - q_d, axis=1)
        asked = logs["command"] + logs["sampled_gravity"]
        entry = {
            "settling_time_1e-3": settling_time(logs["t"], error, 1e-3),
            "final_error_norm": float(error[-1]),
            "faults": [{"kind": FAULT_KINDS[int(row[0])], "time": float(row[1]), "value": float(row[4]) if np.isfinite(row[4]) else str(row[4])}
                       for row in logs["faults"]],  # fmt: skip
            "watchdog_trip_time": float(logs["watchdog"][1]) if logs["watchdog"][0] else None,
            "non_finite_commands": int(np.count_nonzero(~np.isfinite(logs["command"]).all(axis=1))),
            "commands_over_limits": int(np.count_nonzero((np.abs(asked) > limits * (1 + 1e-12)).any(axis=1))),
            "statuses": {"published": int(logs["messages"][0]), "received": int(logs["messages"][1])},
            "link": dict(zip(FATES, (int(x) for x in logs["link_fates"]))),
        }
        latches = [fault["time"] for fault in entry["faults"]] + ([entry["watchdog_trip_time"]] if entry["watchdog_trip_time"] is not None else [])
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
        plant = models.make_true_plant(law.model, actuator_set=law.actuator_set, reflected_inertia_scale=law.reflected_inertia_scale)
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
        """The run's line of :func:`acpp_drake.runs.execute_all`'s progress report: the final error, the latched
        faults and the watchdog's trip.

        Args:
            logs: :meth:`execute`'s logs.

        Returns:
            the line.
        """
        faults = ", ".join(f"{FAULT_KINDS[int(row[0])]} at {row[1]:.4g} s" for row in logs["faults"]) or "no fault"
        trip = f"watchdog tripped at {logs['watchdog'][1]:.4g} s" if logs["watchdog"][0] else "no trip"
        return f"final |q - q_d| {np.linalg.norm(logs['q'][-1] - np.array(self.law.q_d)):.3g} rad, {faults}, {trip}"
