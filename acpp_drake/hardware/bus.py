"""The LCM bus of the hardware path: Drake's iiwa channels and status period, checks of an LCM interface and
a channel name, and a tap that records what crosses the bus (:class:`LcmTap`).
"""

from __future__ import annotations

import contextlib
import gc
import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import (
    kIiwaLcmStatusPeriod,
)
from pydrake.systems.lcm import LcmSubscriberSystem

from acpp_drake.hardware.lossy_link import encode_status

__all__ = [
    "COMMAND_CHANNEL",
    "PHASE",
    "STATUS_CHANNEL",
    "STATUS_PERIOD",
    "LcmTap",
    "Message",
    "check_channel",
    "check_lcm",
    "command_timing",
    "frozen_garbage",
    "message_count",
    "status_message",
]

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


def message_count(subscriber: LcmSubscriberSystem) -> int:
    """How many messages ``subscriber`` has received. pydrake binds no accessor of the count but
    ``WaitForMessage``, which returns it at once when asked to wait for more than -1 messages.

    Args:
        subscriber: Drake's LCM subscriber system.

    Returns:
        the count.
    """
    return subscriber.WaitForMessage(-1)


def check_lcm(lcm) -> DrakeLcmInterface:
    """``lcm`` if it is one of Drake's LCM interfaces.

    Args:
        lcm: the interface (``DrakeLcm``).

    Returns:
        ``lcm``.

    Raises:
        TypeError: naming ``lcm`` otherwise.
    """
    if not isinstance(lcm, DrakeLcmInterface):
        raise TypeError(f"lcm: expected a DrakeLcm, got {type(lcm).__name__}")
    return lcm


def check_channel(value, name: str) -> str:
    """``value`` if it is a non-empty channel name.

    Args:
        value: the channel name.
        name: the argument's name, for the message.

    Returns:
        ``value``.

    Raises:
        ValueError: naming ``name`` otherwise.
    """
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name}: expected a non-empty channel name, got {value!r}")
    return value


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

    def __init__(
        self,
        lcm: DrakeLcmInterface,
        num_joints: int,
        status_channel: str = STATUS_CHANNEL,
        command_channel: str = COMMAND_CHANNEL,
    ):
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
            ok = (
                message.num_joints == n
                and len(message.joint_position_measured) == n
                and len(message.joint_velocity_estimated) == n
            )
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
        return {
            channel: len(self._messages[channel]) + len(self._errors[channel]) + len(raw)
            for channel, raw in self._raw.items()
        }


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
