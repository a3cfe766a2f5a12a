"""What the LCM controller checks between the bus and the law, and between the law and the arm.

A controller that drives a real arm must survive what real links and drivers deliver, and refuse what
trusted arm interfaces refuse: KUKA's FRI stops the arm when commands come late, libfranka stops on a
commanded torque rate or a speed over its limit, every driver rejects a non-finite command. Two systems of
:class:`acpp_drake.hardware.controller.LcmController` do it, beside its :class:`~acpp_drake.hardware.controller.StatusWatchdog` (statuses
that stop):

- :class:`StatusGuard`, between the status subscriber and the law. It decodes every status itself (the
  subscriber hands it the raw bytes, :class:`RawBytesSerializer`, so that no message can raise inside the
  Simulator) and checks, before the law sees it (:class:`StatusChecks`): that it decodes; the expected joint
  count; every value finite (every numeric field, not only those the law reads: a driver that sends a NaN
  anywhere is broken); a stamp that does not go backwards nor jump ahead by more than ``max_stamp_step``
  (a repeated stamp is "no new status", as for the watchdog); positions inside the model file's limits
  plus ``position_margin``; speeds within the file's velocity limits times ``1 + velocity_margin``.
- :class:`CommandGuard`, between the law and the command sender: it forms the command (the law's torque
  clipped at the effort limits, minus the driver's gravity compensation); a non-finite torque (the law's
  own output, or the gravity term) is a fault too; an optional commanded-torque rate limit (per joint,
  N m/s: libfranka enforces 1000 N m/s on every joint of a Panda, its ``kMaxTorqueRate``) is applied after
  the clip, and keeps the torque the command asks for within the effort limits.

A fault latches: from the instant the faulty status (or torque) is present the command is zero (the driver's
gravity compensation holds the arm), and stays zero until the controller is restarted. The fault is
recorded in the guard's discrete state at its next periodic update (the law's period, simultaneous with
the law's update: the latch time), with its kind, the status stamp, the field, the joint and the value
(:meth:`StatusGuard.fault`, :meth:`CommandGuard.fault`), and logged as a warning (logger
``acpp_drake.hardware.safety``). From the instant of the fault the law is *parked*: its ``estimated_state`` is the
desired state (:func:`parking_switch`), so that its tracking errors are zero and its estimates stop
integrating what it can no longer trust (they would otherwise be driven open loop by a frozen measurement).

Which statuses are checked: each one the controller takes. Drake's ``LcmSubscriberSystem`` keeps the newest
message received at each Simulator step, so a status replaced by a newer one before the controller's next
step never reaches the law, and is not checked. With the law at the driver's period or faster, every
status the driver publishes on time is taken.
"""

from __future__ import annotations

import itertools
import logging
import math
import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from drake import lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiagramBuilder,
    DiscreteValues,
    InputPort,
    InputPortIndex,
    LeafSystem,
    OutputPort,
    ValueProducer,
)
from pydrake.systems.lcm import SerializerInterface
from pydrake.systems.primitives import PortSwitch

from acpp_drake import validation

__all__ = [
    "CHECKS",
    "FAULT_KINDS",
    "FIELDS",
    "STATUS_KINDS",
    "TORQUE_KIND",
    "CommandGuard",
    "Fault",
    "RawBytesSerializer",
    "StatusChecks",
    "StatusGuard",
    "parking_switch",
]

STATUS_KINDS = (
    "malformed",
    "joint_count",
    "non_finite",
    "stamp_backwards",
    "stamp_jump",
    "position_limit",
    "velocity_limit",
)
"""The kinds of status fault, in the order :class:`StatusGuard` checks them."""
TORQUE_KIND = "non_finite_torque"
"""The kind of fault :class:`CommandGuard` latches."""
FAULT_KINDS = (*STATUS_KINDS, TORQUE_KIND)
"""Every kind of fault."""
FIELDS = (
    "joint_position_measured",
    "joint_velocity_estimated",
    "joint_position_commanded",
    "joint_position_ipo",
    "joint_torque_measured",
    "joint_torque_commanded",
    "joint_torque_external",
)
"""The numeric array fields of ``lcmt_iiwa_status``, each checked finite."""
CHECKS = {
    "malformed": "the bytes do not decode as lcmt_iiwa_status",
    "joint_count": "the status has another number of joints than the model",
    "non_finite": "a value of the status is not finite",
    "stamp_backwards": "the status's stamp is older than the newest accepted one",
    "stamp_jump": "the status's stamp is further ahead of the newest accepted one than max_stamp_step",
    "position_limit": "a measured position is outside the model file's limits plus position_margin",
    "velocity_limit": "an estimated speed is over the model file's velocity limit times 1 + velocity_margin",
    TORQUE_KIND: "the law's torque, or the driver's gravity term, is not finite",
}
"""What each kind of fault means."""

_log = logging.getLogger(__name__)


class RawBytesSerializer(SerializerInterface):
    """An LCM serializer that leaves the message as its bytes: an ``LcmSubscriberSystem`` built with it
    outputs the newest message received, undecoded (``b""`` before the first), so that bytes which do not
    decode are a value to check (:class:`StatusGuard`) instead of an exception inside the Simulator."""

    def __init__(self):
        SerializerInterface.__init__(self)

    def CreateDefaultValue(self) -> AbstractValue:
        return AbstractValue.Make(b"")

    def Deserialize(self, message_bytes: bytes, abstract_value: AbstractValue) -> None:
        abstract_value.set_value(bytes(message_bytes))

    def Serialize(self, abstract_value: AbstractValue) -> bytes:
        return bytes(abstract_value.get_value())


@dataclass(frozen=True)
class StatusChecks:
    """The bounds of :class:`StatusGuard`'s checks (angles in rad, times in s).

    ``position_margin``: how far outside the model file's position limits a measured position may be (a
    joint at its limit, with encoder noise, is not a fault); ``velocity_margin``: the fraction by which an
    estimated speed may exceed the file's velocity limit (0: the limit itself); ``max_stamp_step``: how far
    ahead of the newest accepted status a stamp may be (statuses lost in an outage shorter than the
    watchdog's timeout put the next one that far ahead; a stamp off by years is a fault).

    Args:
        position_margin: how far [rad] outside the model file's position limits a measured position may be
            (>= 0; default 0.05).
        velocity_margin: the fraction by which an estimated speed may exceed the file's velocity limit (>= 0;
            0, the default: the limit itself).
        max_stamp_step: how far [s] ahead of the newest accepted status a stamp may be (> 0; default 1).

    Raises:
        TypeError: if a bound is not a real number.
        ValueError: if a margin is negative or not finite, or ``max_stamp_step`` is not > 0.
    """

    position_margin: float = 0.05
    velocity_margin: float = 0.0
    max_stamp_step: float = 1.0

    def __post_init__(self):
        validation.nonnegative_scalar(self.position_margin, "position_margin")
        validation.nonnegative_scalar(self.velocity_margin, "velocity_margin")
        validation.positive_scalar(self.max_stamp_step, "max_stamp_step")


@dataclass(frozen=True)
class Fault:
    """A latched fault: its ``kind`` (:data:`STATUS_KINDS` or :data:`TORQUE_KIND`), the controller's time it
    latched [s], the status ``stamp`` [s] (None for a torque fault), the ``field`` and ``joint`` (1-based)
    it concerns (None where it does not apply), and the offending ``value`` (a NaN for a NaN).

    Args:
        kind: the fault's kind (:data:`STATUS_KINDS` or :data:`TORQUE_KIND`).
        time: the controller's time [s] it latched.
        stamp: the status stamp [s], or None for a torque fault.
        field: the status field (:data:`FIELDS`), ``"torque"`` for a torque fault, or None.
        joint: the joint it concerns (1-based), or None where it does not apply.
        value: the offending value (a NaN for a NaN).
    """

    kind: str
    time: float
    stamp: float | None
    field: str | None
    joint: int | None
    value: float

    def as_dict(self) -> dict:
        """The fault as results.json writes it (a non-finite value as its string, ``"nan"`` or ``"inf"``)."""
        value = self.value if np.isfinite(self.value) else str(self.value)
        return {
            "kind": self.kind,
            "time": self.time,
            "stamp": self.stamp,
            "field": self.field,
            "joint": self.joint,
            "value": value,
            "check": CHECKS[self.kind],
        }

    def describe(self) -> str:
        where = ", ".join(
            part
            for part in (
                f"stamp {self.stamp:.6f} s" if self.stamp is not None else None,
                self.field,
                f"joint {self.joint}" if self.joint is not None else None,
            )
            if part
        )
        return f"{self.kind} at t = {self.time:.6g} s ({where}{', ' if where else ''}value {self.value:.6g}): {CHECKS[self.kind]}"


@dataclass(frozen=True)
class _Inspected:
    """What a status says on its own: ``[q; v]`` and the stamp, or the fault ``(kind, field, joint, value)``."""

    state: np.ndarray | None
    stamp: float | None
    fault: tuple | None


class _Present(NamedTuple):
    """The present status against the guard's state, and the outputs it gives (:class:`StatusGuard`'s cache)."""

    verdict: str
    inspected: _Inspected
    measured: np.ndarray
    stamp: float
    fault: float
    selector: InputPortIndex


def _fault(kind, field=None, joint=None, value=float("nan")) -> _Inspected:
    return _Inspected(None, None, (kind, field, joint, float(value)))


class StatusGuard(LeafSystem):
    """Checks every status before the law sees it, and latches a fault (module docstring).

    .. pydrake_system::

        name: StatusGuard
        input_ports:
        - status
        output_ports:
        - measured_state
        - status_time
        - fault
        - state_selector

    ``status`` is the newest raw ``lcmt_iiwa_status`` bytes (an ``LcmSubscriberSystem`` with
    :class:`RawBytesSerializer`). ``measured_state`` is the ``[q; v]`` (measured position, estimated
    velocity) of the newest status that passed every check (zero before any); ``status_time`` its stamp [s]
    (the watchdog's input: a status is new when its stamp changes); ``fault`` is 1 from the instant a faulty
    status is present, then latched, else 0. ``state_selector`` parks the law: for a Drake ``PortSwitch``
    whose inputs are declared ``measured`` then ``parked`` (the desired ``[q_d; v_d]``), it selects
    ``parked`` while ``fault`` is 1 and before any status, ``measured`` otherwise (:func:`parking_switch`).
    These outputs are direct feedthrough of the status, as for the status receiver they replace: the law's
    update at ``t_k`` uses the newest status received before ``t_k``.

    The periodic update at ``period`` (the law's), and the initialization event, accept the present status
    (a new stamp that passed) or latch its fault. After a latch, statuses that pass are still accepted (the
    watchdog still sees the link alive, ``measured_state`` still reports the arm) but the fault stays
    latched and the law parked; a later fault is not recorded. Discrete state: ``[accepted, stamp, latched, latch time,
    kind, field, joint, value, faulty stamp, q, v]``.

    Args:
        plant: the arm's model (finalized, one position per velocity): its joint count and the position and
            velocity limits of the checks.
        period: the periodic update's period [s] (the law's).
        checks: the checks' bounds (None: :class:`StatusChecks`' defaults).
        channel: the status channel's name, for the fault's log message.

    Raises:
        TypeError: if ``plant`` is not a MultibodyPlant, ``period`` not a real number, or ``checks`` not a
            :class:`StatusChecks`.
        ValueError: if the plant is not finalized or has more positions than velocities, or ``period`` is not
            > 0.
    """

    _META = 9
    MEASURED, PARKED = InputPortIndex(1), InputPortIndex(2)  # a PortSwitch's inputs: port_selector, measured, parked

    def __init__(
        self, plant: MultibodyPlant, period: float, checks: StatusChecks | None = None, channel: str = "IIWA_STATUS"
    ):
        super().__init__()
        self.set_name("status_guard")
        plant = validation.finalized_plant(plant)
        self.period = validation.positive_scalar(period, "period")
        if checks is None:
            checks = StatusChecks()
        if not isinstance(checks, StatusChecks):
            raise TypeError(f"checks: expected a StatusChecks, got {type(checks).__name__}")
        self.checks = checks
        self.channel = channel
        self.num_joints = n = plant.num_velocities()
        if plant.num_positions() != n:
            raise ValueError(
                f"plant: the iiwa messages carry one position per joint; this plant has {plant.num_positions()} positions for {n} velocities"
            )
        # plain floats: the checks run per status in Python, faster than numpy at this size
        self._lower = tuple(map(float, plant.GetPositionLowerLimits() - checks.position_margin))
        self._upper = tuple(map(float, plant.GetPositionUpperLimits() + checks.position_margin))
        self._speed = tuple(map(float, np.abs(plant.GetVelocityUpperLimits()) * (1.0 + checks.velocity_margin)))
        self._memo: tuple[bytes, _Inspected] | None = None
        self._status = self.DeclareAbstractInputPort("status", AbstractValue.Make(b""))
        self._state = self.DeclareDiscreteState(self._META + 2 * n)
        depends = {self.input_port_ticket(self._status.get_index()), self.discrete_state_ticket(self._state)}
        self._present_entry = self.DeclareCacheEntry(
            "present status's verdict",
            ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_present),
            depends,
        )
        depends = {self.cache_entry_ticket(self._present_entry.cache_index())}
        self.DeclareVectorOutputPort(
            "measured_state", 2 * n, lambda c, out: out.SetFromVector(self._present_entry.Eval(c).measured), depends
        )
        self.DeclareVectorOutputPort(
            "status_time", 1, lambda c, out: out.SetAtIndex(0, self._present_entry.Eval(c).stamp), depends
        )
        self.DeclareVectorOutputPort(
            "fault", 1, lambda c, out: out.SetAtIndex(0, self._present_entry.Eval(c).fault), depends
        )
        self.DeclareAbstractOutputPort(
            "state_selector",
            lambda: AbstractValue.Make(self.PARKED),
            lambda c, out: out.set_value(self._present_entry.Eval(c).selector),
            depends,
        )
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)

    def inspect(self, data: bytes) -> _Inspected:
        """The checks that need only the message: decoding, joint count, finiteness, position and speed.

        Args:
            data: the raw ``lcmt_iiwa_status`` bytes.

        Returns:
            ``[q; v]`` and the stamp [s] of a status that passed, or the fault ``(kind, field, joint, value)``
            (the last result is memoised for the same bytes object).
        """
        if self._memo is not None and self._memo[0] is data:
            return self._memo[1]
        result = self._inspect(data)
        self._memo = (data, result)
        return result

    def _inspect(self, data: bytes) -> _Inspected:
        try:
            message = lcmt_iiwa_status.decode(data)
        except Exception:
            return _fault("malformed", value=len(data))
        n = self.num_joints
        if message.num_joints != n:
            return _fault("joint_count", value=message.num_joints)
        rows = [getattr(message, field) for field in FIELDS]
        if not all(
            map(math.isfinite, itertools.chain.from_iterable(rows))
        ):  # plain Python: faster than numpy at this size
            row, joint = next(
                (r, j) for r, values in enumerate(rows) for j, x in enumerate(values) if not math.isfinite(x)
            )
            return _fault("non_finite", FIELDS[row], joint + 1, rows[row][joint])
        q, v = rows[0], rows[1]
        for joint, (x, low, high) in enumerate(zip(q, self._lower, self._upper)):
            if not low <= x <= high:
                return _fault("position_limit", FIELDS[0], joint + 1, x)
        for joint, (x, limit) in enumerate(zip(v, self._speed)):
            if abs(x) > limit:
                return _fault("velocity_limit", FIELDS[1], joint + 1, x)
        return _Inspected(np.array(q + v), message.utime * 1e-6, None)

    def _verdict(self, state: np.ndarray, data: bytes) -> tuple[str, _Inspected]:
        """``("none" | "old" | "new" | "fault", inspected)`` of the present status against the state."""
        if len(data) == 0:
            return "none", _Inspected(None, None, None)
        inspected = self.inspect(data)
        if inspected.fault is not None:
            return "fault", inspected
        if state[0]:
            step = inspected.stamp - state[1]
            if step == 0.0:
                return "old", inspected
            if step < 0.0:
                return "fault", _Inspected(None, inspected.stamp, ("stamp_backwards", None, None, step))
            if step > self.checks.max_stamp_step:
                return "fault", _Inspected(None, inspected.stamp, ("stamp_jump", None, None, step))
        return "new", inspected

    def _calc_present(self, context: Context, value: AbstractValue) -> None:
        state = context.get_discrete_state(self._state).value()
        verdict, inspected = self._verdict(state, self._status.Eval(context))
        new, latched = verdict == "new", bool(state[2])
        value.set_value(
            _Present(
                verdict,
                inspected,
                inspected.state if new else state[self._META :],
                inspected.stamp if new else float(state[1]),
                1.0 if latched or verdict == "fault" else 0.0,
                self.PARKED if latched or verdict == "fault" or (verdict == "none" and not state[0]) else self.MEASURED,
            )
        )

    def _present(self, context: Context):
        present = self._present_entry.Eval(context)
        return context.get_discrete_state(self._state).value(), present.verdict, present.inspected

    def _update(self, context: Context, discrete_state: DiscreteValues) -> None:
        state, verdict, inspected = self._present(context)
        state = state.copy()
        if verdict == "new":
            state[0], state[1] = 1.0, inspected.stamp
            state[self._META :] = inspected.state
        elif verdict == "fault" and not state[2]:  # the first fault is the one kept
            kind, field, joint, value = inspected.fault
            stamp = np.nan if inspected.stamp is None else inspected.stamp
            state[2:9] = [
                1.0,
                context.get_time(),
                STATUS_KINDS.index(kind),
                -1 if field is None else FIELDS.index(field),
                -1 if joint is None else joint,
                value,
                stamp,
            ]
            _log.warning(
                "status fault on %s: %s; commanding zero torque until the controller is restarted",
                self.channel,
                _status_fault(state).describe(),
            )
        else:
            return
        discrete_state.set_value(self._state, state)

    def fault(self, context: Context) -> Fault | None:
        """The latched fault in this system's ``context``, or None.

        Args:
            context: this system's context (e.g. ``GetMyContextFromRoot``).

        Returns:
            the fault, or None when none latched.
        """
        state = context.get_discrete_state(self._state).value()
        return _status_fault(state) if state[2] else None


def _status_fault(state: np.ndarray) -> Fault:
    kind, field, joint, value, stamp = int(state[4]), int(state[5]), int(state[6]), float(state[7]), float(state[8])
    return Fault(
        STATUS_KINDS[kind],
        float(state[3]),
        None if np.isnan(stamp) else stamp,
        None if field < 0 else FIELDS[field],
        None if joint < 0 else joint,
        value,
    )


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
