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

Safety (:mod:`acpp_drake.hardware.safety`): every status is decoded and checked by a
:class:`~acpp_drake.hardware.safety.StatusGuard` before the law sees it (it decodes, the joint count, finite values,
stamps that neither go back nor jump, positions and speeds within the model file's limits), and the command
is formed by a :class:`~acpp_drake.hardware.command_guard.CommandGuard` (the law's torque clipped at the file's effort
limits, minus gravity, an optional torque rate limit, zero on a non-finite torque). A fault commands zero
torque, latched until the controller is restarted, and parks the law; so does the watchdog
(:class:`StatusWatchdog`) once no new status has arrived for ``watchdog_timeout``. Zero torque leaves the
arm to the driver's gravity compensation, and the station's driver clips the applied torque again, as the
arm does. The station's status link can be made lossy (:mod:`acpp_drake.hardware.lossy_link`) to test all of it.
"""

from __future__ import annotations

import logging

import numpy as np
from drake import lcmt_iiwa_command
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import (
    IiwaCommandSender,
    IiwaControlMode,
)
from pydrake.systems.controllers import InverseDynamics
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
    ZeroOrderHold,
)

from acpp_drake import arms, validation
from acpp_drake.arms.effects import PlantEffects, applied_effort_limits
from acpp_drake.hardware.bus import (
    COMMAND_CHANNEL,
    PHASE,
    STATUS_CHANNEL,
    STATUS_PERIOD,
    check_channel,
    check_lcm,
    message_count,
)
from acpp_drake.hardware.command_guard import CommandGuard, parking_switch
from acpp_drake.hardware.safety import Fault, RawBytesSerializer, StatusChecks, StatusGuard
from acpp_drake.trajectories import JointTrajectorySource

__all__ = ["STOP_SPEED", "LcmController", "StatusWatchdog", "build_lcm_controller"]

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

    ``status_time`` is the time stamp of the newest status [s] (the :class:`~acpp_drake.hardware.safety.StatusGuard`'s
    ``status_time``: the ``utime`` of the newest status that passed its checks): a status is new when its stamp differs from the last one seen, so a driver
    that repeats a stale message counts as stopped. The stamp is the driver's clock and is only compared with
    itself; ages are measured on the controller's clock. The periodic update at ``t_k = k T`` (the law's
    period, simultaneous with the law's update) notes the time a new status was first seen and trips when
    ``t_k`` minus that time exceeds ``watchdog_timeout`` (counted in whole periods, so that a timeout that is
    a multiple of ``T`` is not decided by rounding): at the first update more than the timeout after the
    update that first saw the newest status. A trip is logged as a warning (logger ``acpp_drake.hardware``) and
    is latched: ``actuation`` is zero from then on and ``tripped`` is 1, until the controller is restarted
    (its estimates went on integrating stale measurements). Before the trip ``actuation`` is ``torque``
    (direct feedthrough). The initialization event takes the status present at start as seen at the
    initial time.

    Discrete state: ``[newest status stamp, time it was seen, tripped, trip time]``.

    Args:
        num_actuators: the size of ``torque`` and ``actuation``.
        period: the periodic update's period ``T`` [s] (the law's).
        watchdog_timeout: the longest time [s] without a new status before the watchdog trips (> ``period``).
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
            raise ValueError(
                f"watchdog_timeout: must exceed the law's period {self.period:g} s, got {self.timeout:g} s"
            )
        self._channel = channel
        # ages are whole periods: a timeout that is a multiple of T is not decided by rounding
        self._timeout_periods = self.timeout / self.period + 1e-9
        self._status_time = self.DeclareVectorInputPort("status_time", 1)
        self._torque = self.DeclareVectorInputPort("torque", num_actuators)
        self._state = self.DeclareDiscreteState(4)
        self.DeclareVectorOutputPort(
            "actuation",
            num_actuators,
            self._actuation,
            {self.input_port_ticket(self._torque.get_index()), self.discrete_state_ticket(self._state)},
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
                "until the controller is restarted",
                self._channel,
                now - seen,
                self.timeout,
                now,
            )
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
        _stamp, seen, tripped, tripped_at = context.get_discrete_state(self._state).value()
        return {
            "tripped": bool(tripped),
            "trip_time": float(tripped_at) if tripped else None,
            "last_status_seen_at": float(seen),
        }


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
    forces the command to zero (:class:`~acpp_drake.hardware.command_guard.CommandGuard`), ``sampled_gravity`` the driver's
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
        status_channel: the channel of the ``lcmt_iiwa_status`` messages.
        command_channel: the channel the commands are published on.
        checks: the :class:`~acpp_drake.hardware.safety.StatusChecks` of the status guard, or None (its defaults).
        torque_rate_limit: the :class:`~acpp_drake.hardware.command_guard.CommandGuard`'s rate limit [N m/s], or None.

    Raises:
        TypeError: as :class:`~acpp_drake.hardware.safety.StatusGuard` and :class:`~acpp_drake.hardware.command_guard.CommandGuard`.
        ValueError: if the law has no period, the model's actuators are not in joint order or its state does not
            fit the law, a limit, period or wait is not > 0, or the timeout does not exceed the law's period.
    """

    def __init__(
        self,
        controller,
        lcm,
        desired,
        model,
        watchdog_timeout,
        effort_limits_option,
        status_wait,
        status_channel,
        command_channel,
        checks,
        torque_rate_limit,
    ):
        super().__init__()
        self.law = controller
        self.period = _law_period(controller)
        self.lcm = lcm
        self.status_channel, self.command_channel = status_channel, command_channel
        self.model = str(model)
        gravity_plant = arms.make_control_plant(model)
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
        self.effort_limits = applied_effort_limits(
            arms.rated_effort_limits(model), PlantEffects(effort_limits=effort_limits_option)
        )
        status_wait = validation.positive_scalar(status_wait, "status_wait")

        builder = DiagramBuilder()
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
        subscriber = builder.AddNamedSystem(
            "status_subscriber",
            LcmSubscriberSystem(
                status_channel, RawBytesSerializer(), lcm, wait_for_message_on_initialization_timeout=status_wait
            ),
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
            builder.Connect(
                source.GetOutputPort("desired_acceleration"), controller.GetInputPort("desired_acceleration")
            )

        # tau_command = clip(tau_law) - g(q_s), g sampled at t_k from the same status as the law.
        gravity = builder.AddNamedSystem(
            "driver_gravity", InverseDynamics(gravity_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
        )
        builder.Connect(state, gravity.get_input_port_estimated_state())
        held_gravity = builder.AddNamedSystem("sampled_gravity", ZeroOrderHold(self.period, n))
        builder.Connect(gravity.get_output_port_generalized_force(), held_gravity.get_input_port())
        # The damped stop after a fault: D = e / v_max per joint (the full effort only at the velocity limit).
        speed_limits = gravity_plant.GetVelocityUpperLimits()
        self.stop_damping = self.effort_limits / np.where(
            np.isfinite(speed_limits) & (speed_limits > 0), speed_limits, np.pi
        )
        self.command_guard = builder.AddSystem(
            CommandGuard(
                self.effort_limits,
                self.period,
                torque_rate_limit,
                stop_damping=self.stop_damping,
                stop_speed=STOP_SPEED,
            )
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
                command_channel,
                lcmt_iiwa_command,
                lcm,
                publish_period=self.period,
                use_cpp_serializer=True,
                publish_offset=PHASE,
            ),
        )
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
        return message_count(self.status_subscriber)

    def watchdog_report(self, root_context: Context) -> dict:
        """The watchdog's :meth:`StatusWatchdog.report` in the Context of the diagram holding this controller.

        Args:
            root_context: the root Context of the simulated diagram.

        Returns:
            the report.
        """
        return self.watchdog.report(self.watchdog.GetMyContextFromRoot(root_context))

    def faults(self, root_context: Context) -> list[Fault]:
        """The latched faults (:mod:`acpp_drake.hardware.safety`), in the Context of the diagram holding this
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
    model: arms.ModelSource = "lbr4p",
    watchdog_timeout: float = 0.05,
    effort_limits: bool | tuple[float, ...] = True,
    status_wait: float = 10.0,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
    checks: StatusChecks | None = None,
    torque_rate_limit: float | tuple[float, ...] | None = None,
) -> LcmController:
    """The joint-space ``controller`` on Drake's iiwa LCM interface, as one Diagram (:class:`LcmController`).

    ``lcmt_iiwa_status`` on ``status_channel`` -> the :class:`~acpp_drake.hardware.safety.StatusGuard` (``checks``, a
    :class:`~acpp_drake.hardware.safety.StatusChecks`; default its defaults) -> ``[q; v]`` (measured position,
    estimated velocity) into ``controller``'s ``estimated_state``; ``desired`` (a set-point vector, a Drake
    ``Trajectory`` of ``q_d(t)``, or a System with outputs ``desired_state`` and ``desired_acceleration``)
    into its ``desired_state`` (and ``desired_acceleration``, if it has one); its ``actuation``, clipped at
    ``effort_limits`` (True: the model file's; or one limit per joint [N m]), minus the driver's gravity
    compensation ``g(q)`` (links of ``model``, sampled with the law at its period), through the
    :class:`~acpp_drake.hardware.command_guard.CommandGuard` (a damped stop on a fault, ``D = e / v_max`` per joint from the
    file's effort and velocity limits, then a hold where the arm stopped; ``torque_rate_limit`` [N m/s] per
    joint or None, the message clipped at the effort limits), the :class:`StatusWatchdog` (``watchdog_timeout`` [s],
    > the law's period and the 5 ms status period), ``IiwaCommandSender`` in ``kTorqueOnly`` mode and an
    ``LcmPublisherSystem`` on ``command_channel`` at the law's period, :data:`PHASE` after each sample: the
    command leaves as soon as it is computed. :meth:`LcmController.faults` lists the latched faults.

    ``controller`` is any sampled joint-space law of the library (``estimated_state``, ``desired_state``,
    optionally ``desired_acceleration`` in, ``actuation`` out, a ``period``), Python or compiled
    (:func:`acpp_drake.controllers.compiled.compile_controller`). At initialization the controller waits up to
    ``status_wait`` seconds of wall time for a first status (Drake raises ``RuntimeError`` if none comes),
    so its first update already uses a measurement. Sampling semantics and the torque-only convention: the
    module docstring.

    Args:
        controller: any sampled joint-space law of the library, Python or compiled (a System with a ``period``).
        lcm: the bus (a ``DrakeLcm``).
        desired: a set-point vector, a Drake ``Trajectory`` of ``q_d(t)``, or a System with outputs
            ``desired_state`` and ``desired_acceleration``.
        model: the arm (the gravity model ``g(q)``, the checks' limits and the effort limits are its file's).
        watchdog_timeout: the :class:`StatusWatchdog`'s timeout [s] (> the law's period and the 5 ms status
            period; default 0.05).
        effort_limits: where the law's ``actuation`` is clipped: True (the model file's limits; default) or one
            limit per joint [N m].
        status_wait: how long [s] of wall time to wait for a first status at initialization (> 0; default 10).
        status_channel: the status channel (non-empty).
        command_channel: the command channel (non-empty).
        checks: the :class:`~acpp_drake.hardware.safety.StatusChecks` of the status guard, or None (its defaults).
        torque_rate_limit: the :class:`~acpp_drake.hardware.command_guard.CommandGuard`'s rate limit [N m/s], a rate or
            one per joint (> 0), or None (no rate limit).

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
        controller,
        check_lcm(lcm),
        desired,
        model,
        watchdog_timeout,
        effort_limits,
        status_wait,
        check_channel(status_channel, "status_channel"),
        check_channel(command_channel, "command_channel"),
        StatusChecks() if checks is None else checks,
        torque_rate_limit,
    )
