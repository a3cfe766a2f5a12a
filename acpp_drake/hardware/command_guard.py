"""The command side of the hardware path's safety: :class:`CommandGuard` (the law's torque clipped at the effort
limits and rate-limited; on a latched fault, a damped stop and then a hold) and :func:`parking_switch`.
"""

from __future__ import annotations

import logging
import numbers

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    DiscreteValues,
    InputPort,
    LeafSystem,
    OutputPort,
    ValueProducer,
)
from pydrake.systems.primitives import PortSwitch

from acpp_drake import validation
from acpp_drake.hardware.safety import TORQUE_KIND, Fault, StatusGuard

_log = logging.getLogger(__name__)
__all__ = ["CommandGuard", "parking_switch"]


class CommandGuard(LeafSystem):
    """The command sent from the law's torque: clipped, minus the driver's gravity, rate limited, zero on a
    fault (module docstring).

    .. pydrake_system::

        name: CommandGuard
        input_ports:
        - torque
        - gravity
        - status_fault
        - measured_state (optional)
        output_ports:
        - command
        - fault

    ``torque`` is the law's ``actuation``, ``gravity`` the driver's gravity compensation ``g(q_s)`` at the
    status the law was sampled on, ``status_fault`` the :class:`StatusGuard`'s ``fault``. ``command`` is
    ``clip(tau) - g`` (``clip`` at the effort limits ``e``: the torque-only convention of
    :mod:`acpp_drake.hardware`); with a rate limit ``r`` (``torque_rate_limit``, N m/s per joint) it moves from
    the previous period's command ``c_prev`` by at most ``r T`` and is then kept in ``[-e - g, e - g]``, so
    that the torque it asks for at ``q_s``, ``command + g``, is always within the effort limits. While
    ``status_fault`` is 1, and from the instant ``torque`` or ``gravity`` is not finite (then latched), the law's
    torque is ignored: without ``stop_damping`` the command is zero (the arm coasts on the driver's gravity
    compensation); with it the command is a **damped stop** from ``measured_state`` ``[q; v]`` (the newest
    status that passed the checks): ``-D v`` until every speed is below ``stop_speed``, then ``-K (q - q_stop)
    - D v`` to hold the arm where it stopped (``K = 2 D`` per second), kept in ``[-e - g, e - g]`` and under the
    rate limit like any command. ``D = e / v_max`` per joint asks the full effort only at the velocity limit,
    so from a speed ``v0`` a joint of inertia ``H`` stops within ``v0 H / D`` (unsaturated linear damping; the
    sampled loop is stable while ``D T / H < 2``). ``fault`` is 1 while the law's torque is ignored. The
    periodic update at ``period`` (the law's) notes the command of the period that ends, counts it if the rate
    limit changed it, latches a non-finite input and notes when the stop ends (``stop_time``). Discrete state:
    ``[latched, latch time, joint, value, rate-limited samples, stopped, stop time, c_prev, q_stop]``.

    Args:
        effort_limits: ``e`` [N m], one per joint (> 0).
        period: the periodic update's period ``T`` [s] (the law's).
        torque_rate_limit: ``r`` [N m/s], a rate or one per joint (> 0), or None (no rate limit).
        stop_damping: ``D`` [N m s/rad], a number or one per joint (> 0), or None (zero torque on a fault).
        stop_speed: the speed [rad/s] below which the stop holds the arm (> 0).

    Raises:
        TypeError: if a limit is not numeric, or ``torque_rate_limit`` is neither None, a number nor a sequence.
        ValueError: if a limit or the period is not > 0 or not finite, or ``torque_rate_limit`` has the wrong
            length.
    """

    _META = 7

    def __init__(
        self, effort_limits, period: float, torque_rate_limit=None, stop_damping=None, stop_speed: float = 0.01
    ):
        super().__init__()
        self.set_name("command_guard")
        self.effort_limits = validation.positive_vector(effort_limits, np.size(effort_limits), "effort_limits")
        n = self.effort_limits.size
        self.period = validation.positive_scalar(period, "period")
        if torque_rate_limit is None:
            self.torque_rate_limit = None
        else:
            if isinstance(torque_rate_limit, bool) or not isinstance(
                torque_rate_limit, (numbers.Real, list, tuple, np.ndarray)
            ):
                raise TypeError(
                    f"torque_rate_limit: expected None, a rate or one rate per joint [N m/s], got {type(torque_rate_limit).__name__}"
                )
            self.torque_rate_limit = validation.positive_vector(torque_rate_limit, n, "torque_rate_limit")
        self.stop_damping = (
            None if stop_damping is None else validation.positive_vector(stop_damping, n, "stop_damping")
        )
        self.stop_speed = validation.positive_scalar(stop_speed, "stop_speed")
        self._torque = self.DeclareVectorInputPort("torque", n)
        self._gravity = self.DeclareVectorInputPort("gravity", n)
        self._status_fault = self.DeclareVectorInputPort("status_fault", 1)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._state = self.DeclareDiscreteState(self._META + 2 * n)
        ports = (self._torque, self._gravity, self._status_fault, self._measured)
        depends = {self.input_port_ticket(port.get_index()) for port in ports}
        depends.add(self.discrete_state_ticket(self._state))
        self._command_entry = self.DeclareCacheEntry(
            "command",
            ValueProducer(allocate=lambda: AbstractValue.Make((True, np.zeros(n))), calc=self._calc_command),
            depends,
        )
        depends = {self.cache_entry_ticket(self._command_entry.cache_index())}
        self.DeclareVectorOutputPort("command", n, self._command_output, depends)
        self.DeclareVectorOutputPort("fault", 1, self._fault_output, depends)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)

    def _inputs(self, context: Context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return context.get_discrete_state(self._state).value(), self._torque.Eval(context), self._gravity.Eval(context)

    def _wanted(self, torque: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """``clip(tau) - g``, the command without a rate limit."""
        return np.clip(torque, -self.effort_limits, self.effort_limits) - gravity

    def _limited(self, wanted: np.ndarray, gravity: np.ndarray, previous: np.ndarray) -> np.ndarray:
        if self.torque_rate_limit is None:
            return wanted
        step = self.torque_rate_limit * self.period
        return np.clip(
            previous + np.clip(wanted - previous, -step, step),
            -self.effort_limits - gravity,
            self.effort_limits - gravity,
        )

    def _stop(self, state: np.ndarray, gravity: np.ndarray, context: Context) -> np.ndarray:
        """The damped stop's command (class docstring); zero without ``stop_damping`` or a measured state."""
        n = self.effort_limits.size
        if self.stop_damping is None or not self._measured.HasValue(context):
            return np.zeros(n)
        q, v = np.split(self._measured.Eval(context), 2)
        torque = -self.stop_damping * v
        if state[5]:
            torque -= 2.0 * self.stop_damping * (q - state[self._META + n :])
        if not np.all(np.isfinite(gravity)):
            gravity = np.zeros(n)
        return self._limited(
            np.clip(torque, -self.effort_limits - gravity, self.effort_limits - gravity),
            gravity,
            state[self._META : self._META + n],
        )

    def _calc_command(self, context: Context, value: AbstractValue) -> None:
        """``(forced, command)`` from the inputs and the state."""
        state, torque, gravity = self._inputs(context)
        finite = np.isfinite(torque).all() and np.isfinite(gravity).all()
        if state[0] or self._status_fault.Eval(context)[0] or not finite:
            value.set_value((True, self._stop(state, gravity, context)))
        else:
            value.set_value(
                (
                    False,
                    self._limited(
                        self._wanted(torque, gravity), gravity, state[self._META : self._META + self.effort_limits.size]
                    ),
                )
            )

    def _command_output(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._command_entry.Eval(context)[1])

    def _fault_output(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self._command_entry.Eval(context)[0]))

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        state, torque, gravity = self._inputs(context)
        forced, command = self._command_entry.Eval(context)
        state = state.copy()
        if not state[0]:
            inputs = np.concatenate([torque, gravity])
            bad = np.flatnonzero(~np.isfinite(inputs))
            if bad.size:
                state[:4] = [1.0, context.get_time(), bad[0] % torque.size + 1, inputs[bad[0]]]
                _log.warning(
                    "%s; commanding zero torque until the controller is restarted", self._fault(state).describe()
                )
            elif self.torque_rate_limit is not None and not forced:
                state[4] += float(not np.array_equal(command, self._wanted(torque, gravity)))
        n = self.effort_limits.size
        if forced and not state[5] and self.stop_damping is not None and self._measured.HasValue(context):
            q, v = np.split(self._measured.Eval(context), 2)
            if np.abs(v).max() < self.stop_speed:  # stopped: hold here from now on
                state[5], state[6] = 1.0, context.get_time()
                state[self._META + n :] = q
        state[self._META : self._META + n] = command
        discrete_state.set_value(self._state, state)

    def _fault(self, state: np.ndarray) -> Fault:
        return Fault(TORQUE_KIND, float(state[1]), None, "torque", int(state[2]), float(state[3]))

    def fault(self, context: Context) -> Fault | None:
        """The latched non-finite-command fault in this system's ``context``, or None.

        Args:
            context: this system's context.

        Returns:
            the fault, or None when none latched.
        """
        state = context.get_discrete_state(self._state).value()
        return self._fault(state) if state[0] else None

    def stop_time(self, context: Context) -> float | None:
        """The time [s] the damped stop ended (every speed below ``stop_speed``), or None (no stop, or not yet).

        Args:
            context: this system's context.

        Returns:
            the time, or None.
        """
        state = context.get_discrete_state(self._state).value()
        return float(state[6]) if state[5] else None

    def rate_limited_samples(self, context: Context) -> int:
        """How many periods' commands the rate limit changed, in this system's ``context``.

        Args:
            context: this system's context.

        Returns:
            the count.
        """
        return int(context.get_discrete_state(self._state).value()[4])


def parking_switch(builder: DiagramBuilder, guard: StatusGuard, parked: OutputPort) -> tuple[OutputPort, InputPort]:
    """Adds the ``PortSwitch`` that feeds a law ``guard``'s ``measured_state``, or ``parked`` (the desired
    ``[q_d; v_d]``) while ``guard`` selects it; returns ``(the switch's output, its measured input)``.

    Args:
        builder: the builder that holds ``guard``.
        guard: the :class:`StatusGuard` whose ``state_selector`` drives the switch.
        parked: the output port of the desired ``[q_d; v_d]``.

    Returns:
        ``(output, measured)``, the switch's output port (the law's ``estimated_state``) and its ``measured``
        input port (already connected to ``guard``'s ``measured_state``).
    """
    switch = builder.AddNamedSystem("parking_switch", PortSwitch(2 * guard.num_joints))
    measured, parked_input = switch.DeclareInputPort("measured"), switch.DeclareInputPort("parked")
    assert (measured.get_index(), parked_input.get_index()) == (guard.MEASURED, guard.PARKED)
    builder.Connect(guard.GetOutputPort("state_selector"), switch.get_port_selector_input_port())
    builder.Connect(guard.GetOutputPort("measured_state"), measured)
    builder.Connect(parked, parked_input)
    return switch.get_output_port(), measured
