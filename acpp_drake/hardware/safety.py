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
- :class:`~acpp_drake.hardware.command_guard.CommandGuard`, between the law and the command sender: it forms the command (the law's torque
  clipped at the effort limits, minus the driver's gravity compensation); a non-finite torque (the law's
  own output, or the gravity term) is a fault too; an optional commanded-torque rate limit (per joint,
  N m/s: libfranka enforces 1000 N m/s on every joint of a Panda, its ``kMaxTorqueRate``) is applied after
  the clip, and keeps the torque the command asks for within the effort limits.

A fault latches: from the instant the faulty status (or torque) is present the command is zero (the driver's
gravity compensation holds the arm), and stays zero until the controller is restarted. The fault is
recorded in the guard's discrete state at its next periodic update (the law's period, simultaneous with
the law's update: the latch time), with its kind, the status stamp, the field, the joint and the value
(:meth:`StatusGuard.fault`, :meth:`~acpp_drake.hardware.command_guard.CommandGuard.fault`), and logged as a warning (logger
``acpp_drake.hardware.safety``). From the instant of the fault the law is *parked*: its ``estimated_state`` is the
desired state (:func:`~acpp_drake.hardware.command_guard.parking_switch`), so that its tracking errors are zero and its estimates stop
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
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from drake import lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import (
    Context,
    DiscreteValues,
    InputPortIndex,
    LeafSystem,
    ValueProducer,
)
from pydrake.systems.lcm import SerializerInterface

from acpp_drake import validation

__all__ = [
    "CHECKS",
    "FAULT_KINDS",
    "FIELDS",
    "STATUS_KINDS",
    "TORQUE_KIND",
    "Fault",
    "RawBytesSerializer",
    "StatusChecks",
    "StatusGuard",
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
"""The kind of fault :class:`~acpp_drake.hardware.command_guard.CommandGuard` latches."""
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
    ``parked`` while ``fault`` is 1 and before any status, ``measured`` otherwise (:func:`~acpp_drake.hardware.command_guard.parking_switch`).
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
