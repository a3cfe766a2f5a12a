"""A lossy status link for the simulated station: what real links and drivers deliver, seeded.

:func:`acpp_drake.hardware.station.build_lcm_station` with ``link_faults`` (a :class:`LinkFaults`) publishes its statuses
through a :class:`LossyStatusPublisher` instead of Drake's ``IiwaStatusSender`` and ``LcmPublisherSystem``:
the same message (the same bytes when no fault applies), at the same instants, through a link that drops,
duplicates, reorders, delays and corrupts statuses, and goes silent for an outage. It is what the
controller's checks (:mod:`acpp_drake.hardware.safety`) and watchdog are tested and studied against
(``experiments/lcm_faults.py``).

Every decision about status ``j`` (the ``j``-th periodic status, at ``t_j = j T_s + d``) is drawn from
``numpy.random.default_rng([seed, j])``: a run is deterministic per seed, and a status's fate does not depend
on what happened to the others. The initial status (the station's ``publish_status``, which the controller
waits for) is always delivered as it is. In order of application:

- *outage*: no status of ``[outage_start, outage_start + outage_duration)`` is sent;
- *drop*: a status is lost with probability ``drop``;
- *corruption*: the first status at or after ``corrupt_at``, and each status with probability
  ``corrupt_fraction``, is changed as ``corruption`` says (:data:`CORRUPTIONS`);
- *delay*: a status is held back a uniform random ``0 ... max_delay`` status periods, in order (a status is
  never released before the one published ahead of it: a queue, like a congested link);
- *reorder*: with probability ``reorder`` a status overtakes nothing but is overtaken: it is released one
  period after the next status, so the controller receives a stamp older than the one before;
- *duplicate*: with probability ``duplicate`` a copy is released one period after the original.

The link's in-flight messages are the network's, not the driver's: they live in the publisher (like LCM's
own queue), and are cleared when the initial status is published.
"""

import numbers
from dataclasses import dataclass

import numpy as np
from drake import lcmt_iiwa_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Context, LeafSystem

from acpp_drake import validation

__all__ = [
    "CORRUPTIONS",
    "FATES",
    "YEARS",
    "LinkFaults",
    "LossyStatusPublisher",
    "corrupt",
    "encode_status",
    "first_status_at_or_after",
]

CORRUPTIONS = {
    "nan_position": "non_finite",
    "inf_velocity": "non_finite",
    "nan_external_torque": "non_finite",
    "wrong_length": "joint_count",
    "stamp_years_ahead": "stamp_jump",
    "stamp_backwards": "stamp_backwards",
    "position_out_of_range": "position_limit",
    "velocity_over_limit": "velocity_limit",
    "garbage": "malformed",
}
"""Each corruption of :class:`LinkFaults` and the kind of fault (:data:`acpp_drake.hardware.safety.STATUS_KINDS`) the
controller must latch on it: joint 1's position NaN; joint 1's velocity +inf; joint 1's external torque NaN
(a field the laws never read); one joint fewer; the stamp 3 years ahead; the stamp 1 s behind; joint 1 at
its upper limit + 1 rad; joint 1 at twice its velocity limit; random bytes of the message's length."""

YEARS = 3 * 365.25 * 86400.0
FATES = ("kept", "dropped", "outage", "corrupted", "delayed", "reordered", "duplicated")
"""What :class:`LossyStatusPublisher` tallies about the periodic statuses (its ``fates``)."""


@dataclass
class LinkFaults:
    """The seeded fault model of the station's status link (module docstring). Fractions in [0, 1], times
    in s, ``max_delay`` in status periods; the defaults are a perfect link.

    Args:
        seed: the seed of every draw (an integer >= 0).
        drop: the probability that a status is lost.
        duplicate: the probability that a status is sent twice.
        reorder: the probability that a status is overtaken by the next one.
        max_delay: the largest delay [status periods] (an integer >= 0).
        corruption: a key of :data:`CORRUPTIONS`, or None (no corruption).
        corrupt_at: the time [s] at or after which the first status is corrupted, or None.
        corrupt_fraction: the probability that a status is corrupted.
        outage_start: the start [s] of the outage, or None (no outage).
        outage_duration: the outage's length [s].

    The values are checked by :meth:`check` (which :class:`LossyStatusPublisher` calls), not here.
    """

    seed: int = 0
    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    max_delay: int = 0
    corruption: str | None = None
    corrupt_at: float | None = None
    corrupt_fraction: float = 0.0
    outage_start: float | None = None
    outage_duration: float = 0.0

    def check(self) -> "LinkFaults":
        """Raises ValueError/TypeError naming the field of a bad value; returns self.

        Returns:
            ``self``.

        Raises:
            ValueError: for a seed or ``max_delay`` that is not an integer >= 0, a fraction outside [0, 1], an
                unknown corruption, ``corrupt_at`` or ``corrupt_fraction`` without a corruption, or a negative
                time.
            TypeError: for a fraction or time that is not a real number.
        """
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise ValueError(f"seed: expected an integer >= 0, got {self.seed!r}")
        for name in ("drop", "duplicate", "reorder", "corrupt_fraction"):
            value = validation.nonnegative_scalar(getattr(self, name), name)
            if value > 1.0:
                raise ValueError(f"{name}: a fraction must be in [0, 1], got {value:g}")
        if isinstance(self.max_delay, bool) or not isinstance(self.max_delay, numbers.Integral) or self.max_delay < 0:
            raise ValueError(f"max_delay: expected a whole number of status periods >= 0, got {self.max_delay!r}")
        if self.corruption is not None and self.corruption not in CORRUPTIONS:
            raise ValueError(f"corruption: expected one of {', '.join(CORRUPTIONS)}, got {self.corruption!r}")
        if (self.corrupt_at is not None or self.corrupt_fraction) and self.corruption is None:
            raise ValueError("corruption: corrupt_at and corrupt_fraction need a corruption kind")
        if self.corrupt_at is not None:
            validation.nonnegative_scalar(self.corrupt_at, "corrupt_at")
        validation.nonnegative_scalar(self.outage_duration, "outage_duration")
        if self.outage_start is not None:
            validation.nonnegative_scalar(self.outage_start, "outage_start")
        return self


def first_status_at_or_after(time: float, status_period: float, phase: float) -> int:
    """The index ``j >= 1`` of the first periodic status (published at ``j status_period + phase``) at or after
    ``time`` [s]: the one ``corrupt_at`` corrupts.

    Args:
        time: the time [s].
        status_period: the status period ``T_s`` [s].
        phase: the statuses' offset ``d`` [s].

    Returns:
        the index ``j`` (at least 1: the initial status is never corrupted).
    """
    return max(1, int(np.ceil((time - phase) / status_period - 1e-9)))


def encode_status(
    utime: int,
    position_measured,
    velocity_estimated,
    position_commanded,
    torque_measured,
    torque_commanded,
    torque_external,
) -> bytes:
    """An encoded ``lcmt_iiwa_status`` with the fields of Drake's ``IiwaStatusSender`` (``joint_position_ipo``
    zero, as it sends).

    Args:
        utime: the stamp [us].
        position_measured: the measured positions [rad], one per joint (their number sets ``num_joints``).
        velocity_estimated: the estimated velocities [rad/s].
        position_commanded: the commanded positions [rad].
        torque_measured: the measured torques [N m].
        torque_commanded: the commanded torques [N m].
        torque_external: the external torques [N m].

    Returns:
        the encoded message.
    """
    message = lcmt_iiwa_status()
    message.utime, message.num_joints = int(utime), len(position_measured)
    message.joint_position_measured = [float(x) for x in position_measured]
    message.joint_velocity_estimated = [float(x) for x in velocity_estimated]
    message.joint_position_commanded = [float(x) for x in position_commanded]
    message.joint_position_ipo = [0.0] * len(position_measured)
    message.joint_torque_measured = [float(x) for x in torque_measured]
    message.joint_torque_commanded = [float(x) for x in torque_commanded]
    message.joint_torque_external = [float(x) for x in torque_external]
    return message.encode()


def corrupt(
    data: bytes, kind: str, rng: np.random.Generator, position_upper: np.ndarray, velocity_limit: np.ndarray
) -> bytes:
    """``data`` (an encoded status) changed as :data:`CORRUPTIONS` says for ``kind``.

    Args:
        data: an encoded ``lcmt_iiwa_status``.
        kind: a key of :data:`CORRUPTIONS`.
        rng: the generator of the ``"garbage"`` bytes.
        position_upper: the joints' upper position limits [rad] (joint 1's is read).
        velocity_limit: the joints' velocity limits [rad/s] (joint 1's is read).

    Returns:
        the corrupted message's bytes.

    Raises:
        ValueError: for an unknown ``kind``.
    """
    if kind == "garbage":
        return rng.bytes(len(data))
    message = lcmt_iiwa_status.decode(data)
    n = message.num_joints
    fields = {name: list(getattr(message, name)) for name in message.__slots__ if name.startswith("joint_")}
    if kind == "nan_position":
        fields["joint_position_measured"][0] = float("nan")
    elif kind == "inf_velocity":
        fields["joint_velocity_estimated"][0] = float("inf")
    elif kind == "nan_external_torque":
        fields["joint_torque_external"][0] = float("nan")
    elif kind == "wrong_length":
        n -= 1
        fields = {name: values[:n] for name, values in fields.items()}
    elif kind == "stamp_years_ahead":
        message.utime += int(YEARS * 1e6)
    elif kind == "stamp_backwards":
        message.utime -= 1_000_000
    elif kind == "position_out_of_range":
        fields["joint_position_measured"][0] = float(position_upper[0]) + 1.0 if np.isfinite(position_upper[0]) else 1e3
    elif kind == "velocity_over_limit":
        fields["joint_velocity_estimated"][0] = (
            2.0 * float(velocity_limit[0]) if np.isfinite(velocity_limit[0]) else 1e3
        )
    else:
        raise ValueError(f"kind: unknown corruption {kind!r}")
    message.num_joints = n
    for name, values in fields.items():
        setattr(message, name, values)
    return message.encode()


class LossyStatusPublisher(LeafSystem):
    """Publishes the station's ``lcmt_iiwa_status`` every ``status_period`` (from ``status_period + phase``)
    through the lossy link of ``faults`` (module docstring).

    .. pydrake_system::

        name: LossyStatusPublisher
        input_ports:
        - position_commanded
        - position_measured
        - velocity_estimated
        - torque_commanded
        - torque_measured
        - torque_external

    The inputs are those of Drake's ``IiwaStatusSender``, the message its (same fields, stamp
    ``int(t * 1e6)`` us). A forced publish (:meth:`acpp_drake.hardware.station.LcmStation.publish_status`) sends the
    status of the present time as it is and clears the link. ``sent`` counts the messages put on the bus,
    ``fates`` tallies what happened to each periodic status (``kept``: not dropped nor lost in the outage;
    ``delayed``, ``reordered``, ``duplicated``, ``corrupted``: among those kept).

    Args:
        num_joints: the number of joints (the size of each input).
        lcm: the bus to publish on.
        channel: the status channel.
        status_period: ``T_s`` [s] (> 0).
        phase: the statuses' offset ``d`` [s] (the first periodic status at ``status_period + phase``).
        faults: the link's fault model (checked here).
        position_upper: the joints' upper position limits [rad] (for the ``"position_out_of_range"``
            corruption).
        velocity_limit: the joints' velocity limits [rad/s] (for ``"velocity_over_limit"``).

    Raises:
        ValueError: as :meth:`LinkFaults.check`, or for a ``status_period`` not > 0.
        TypeError: as :meth:`LinkFaults.check`, or for a ``status_period`` that is not a real number.
    """

    def __init__(
        self,
        num_joints: int,
        lcm: DrakeLcmInterface,
        channel: str,
        status_period: float,
        phase: float,
        faults: LinkFaults,
        position_upper,
        velocity_limit,
    ):
        super().__init__()
        self.set_name("lossy_status_publisher")
        self.lcm, self.channel, self.faults = lcm, channel, faults.check()
        self.status_period = validation.positive_scalar(status_period, "status_period")
        self.phase = float(phase)
        self.position_upper, self.velocity_limit = np.asarray(position_upper, float), np.asarray(velocity_limit, float)
        self._inputs = [
            self.DeclareVectorInputPort(name, num_joints)
            for name in (
                "position_commanded",
                "position_measured",
                "velocity_estimated",
                "torque_commanded",
                "torque_measured",
                "torque_external",
            )
        ]
        self.DeclarePeriodicPublishEvent(self.status_period, self.status_period + self.phase, self._periodic)
        self.DeclareForcedPublishEvent(self._forced)
        self._clear()

    def _clear(self) -> None:
        self._in_flight: list[tuple[int, int, bytes]] = []  # (release index, order, bytes)
        self._last_release = 0
        self._order = 0
        self.sent = 0
        self.fates = dict.fromkeys(FATES, 0)

    def _message(self, context: Context) -> bytes:
        position_commanded, q, v, torque_commanded, torque_measured, torque_external = (
            port.Eval(context) for port in self._inputs
        )
        return encode_status(
            int(context.get_time() * 1e6), q, v, position_commanded, torque_measured, torque_commanded, torque_external
        )

    def _send(self, data: bytes) -> None:
        self.lcm.Publish(self.channel, data)
        self.sent += 1

    def _forced(self, context: Context) -> None:
        self._clear()
        self._send(self._message(context))

    def _queue(self, release: int, data: bytes) -> None:
        self._in_flight.append((release, self._order, data))
        self._order += 1

    def _corrupted_index(self) -> int | None:
        return (
            None
            if self.faults.corrupt_at is None
            else first_status_at_or_after(self.faults.corrupt_at, self.status_period, self.phase)
        )

    def _periodic(self, context: Context) -> None:
        faults, now = self.faults, context.get_time()
        j = round((now - self.phase) / self.status_period)
        rng = np.random.default_rng([faults.seed, j])
        u_drop, u_corrupt, u_reorder, u_duplicate = rng.random(4)
        delay = int(rng.integers(0, faults.max_delay + 1))
        in_outage = (
            faults.outage_start is not None
            and faults.outage_start <= now < faults.outage_start + faults.outage_duration
        )
        if in_outage:
            self.fates["outage"] += 1
        elif u_drop < faults.drop:
            self.fates["dropped"] += 1
        else:
            data = self._message(context)
            if j == self._corrupted_index() or u_corrupt < faults.corrupt_fraction:
                data = corrupt(data, faults.corruption, rng, self.position_upper, self.velocity_limit)
                self.fates["corrupted"] += 1
            if u_reorder < faults.reorder:
                release = j + 2
                self.fates["reordered"] += 1
            else:
                release = max(j + delay, self._last_release)
                self._last_release = release
                self.fates["delayed"] += int(release > j)
            self._queue(release, data)
            if u_duplicate < faults.duplicate:
                self._queue(release + 1, data)
                self.fates["duplicated"] += 1
            self.fates["kept"] += 1
        due = sorted(entry for entry in self._in_flight if entry[0] <= j)
        self._in_flight = [entry for entry in self._in_flight if entry[0] > j]
        for _, _, data in due:
            self._send(data)
