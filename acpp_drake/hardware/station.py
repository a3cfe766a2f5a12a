"""The simulated station of the hardware path: the true plant behind Drake's iiwa LCM driver, decoding
commands in Python so that a malformed message is rejected, counted and logged instead of crashing it.
"""

from __future__ import annotations

import logging
import struct

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.manipulation import (
    IiwaDriver,
    IiwaStatusSender,
    SimIiwaDriver,
)
from pydrake.systems.framework import (
    BasicVector,
    Context,
    Diagram,
    DiagramBuilder,
    LeafSystem,
)
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import (
    Demultiplexer,
    Saturation,
)

from acpp_drake import arms, validation
from acpp_drake.arms.effects import MeasuredState, PlantEffects, applied_effort_limits, apply_damping
from acpp_drake.hardware.bus import (
    COMMAND_CHANNEL,
    PHASE,
    STATUS_CHANNEL,
    STATUS_PERIOD,
    check_channel,
    check_lcm,
    message_count,
)
from acpp_drake.hardware.lossy_link import LinkFaults, LossyStatusPublisher
from acpp_drake.hardware.safety import (
    RawBytesSerializer,
)

_log = logging.getLogger(__name__)
__all__ = ["CommandDecoder", "LcmStation", "build_lcm_station"]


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
    :class:`~acpp_drake.hardware.safety.RawBytesSerializer`). A message is rejected when it does not decode (random or
    truncated bytes: Drake's C++ decoder would abort the station's process), has another torque count than the
    arm (or positions of another count: torque-only mode sends none), or holds a torque that is not finite; the station keeps publishing statuses, so the controller's
    checks see the link alive. ``torque`` is the newest message's torque when it is good, the last good one
    otherwise (zero before any), as Drake's ``IiwaCommandReceiver`` in torque-only mode reads it: no sample
    of delay. ``rejected`` counts the rejected messages (a per-step update compares the bytes with the last
    ones seen); each is logged as a warning (logger ``acpp_drake.hardware``).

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
        self.DeclareVectorOutputPort(
            "rejected", 1, lambda c, out: out.SetAtIndex(0, self.rejected(c)), {self.all_sources_ticket()}
        )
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
        if (
            message.num_torques != self._n
            or message.num_joints not in (0, self._n)
            or torque.shape != (self._n,)
            or not np.all(np.isfinite(torque))
        ):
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
            _log.warning(
                "station: rejected command %d on %s at t = %.6g s (%d bytes that are not an %d-joint lcmt_iiwa_command with finite torques)",
                rejected,
                self._channel,
                context.get_time(),
                len(data),
                self._n,
            )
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
        status_channel: the channel the ``lcmt_iiwa_status`` messages are published on.
        command_channel: the channel the ``lcmt_iiwa_command`` messages are received on.
        plant_options: the keyword arguments of :func:`acpp_drake.arms.plants.add_true_plant`.
        link_faults: the lossy link's :class:`~acpp_drake.hardware.lossy_link.LinkFaults`, or None (Drake's sender).

    Raises:
        TypeError: if ``effects`` or ``link_faults`` is of the wrong type, or as
            :func:`acpp_drake.arms.plants.add_true_plant`.
        ValueError: for a ``status_period`` not > 0, ``effects`` that do not fit the plant or ask for a
            delay, a bad link fault model, or as :func:`acpp_drake.arms.plants.add_true_plant`.
    """

    def __init__(self, model, lcm, status_period, effects, status_channel, command_channel, plant_options, link_faults):
        super().__init__()
        self.model = str(model)
        self.lcm = lcm
        self.status_period = validation.positive_scalar(status_period, "status_period")
        self.status_channel, self.command_channel = status_channel, command_channel
        builder = DiagramBuilder()
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
        plant, _ = arms.add_true_plant(builder, model, **plant_options)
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
        driver_model = arms.make_control_plant(model)  # the driver's own model: the file's links
        self._plants = [driver_model]
        driver_config = IiwaDriver(control_mode="torque_only", lcm_status_period=self.status_period)
        driver = builder.AddNamedSystem("driver", SimIiwaDriver(driver_config, driver_model))
        instance = plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).model_instance()
        builder.Connect(plant.get_state_output_port(instance), driver.GetInputPort("state"))
        builder.Connect(
            plant.get_generalized_contact_forces_output_port(instance),
            driver.GetInputPort("generalized_contact_forces"),
        )
        applied = driver.GetOutputPort("actuation")
        rated = arms.rated_effort_limits(model)
        self.effort_limits = applied_effort_limits(rated, PlantEffects(effort_limits=True))
        if effects is not None and not isinstance(effects.effort_limits, bool):
            self.effort_limits = np.minimum(self.effort_limits, applied_effort_limits(rated, effects))
        # The driver's clip (the true plant applies whatever it receives: arms.add_true_plant).
        saturation = builder.AddNamedSystem("effort_limits", Saturation(-self.effort_limits, self.effort_limits))
        builder.Connect(applied, saturation.get_input_port())
        applied = saturation.get_output_port()
        builder.Connect(applied, plant.get_actuation_input_port())
        self.damping = None if effects is None or effects.damping is None else np.array(effects.damping, dtype=float)

        # The command is decoded in Python: Drake's C++ decoder aborts the process on bytes that do not decode.
        subscriber = builder.AddNamedSystem(
            "command_subscriber", LcmSubscriberSystem(command_channel, RawBytesSerializer(), lcm)
        )
        self.command_subscriber = subscriber
        receiver = self.command_receiver = builder.AddNamedSystem(
            "command_receiver", CommandDecoder(n, command_channel)
        )
        builder.Connect(subscriber.get_output_port(), receiver.get_input_port())
        builder.Connect(receiver.GetOutputPort("torque"), driver.GetInputPort("torque"))

        if link_faults is None:
            sender = builder.AddNamedSystem("status_sender", IiwaStatusSender(n))
        else:
            if not isinstance(link_faults, LinkFaults):
                raise TypeError(f"link_faults: expected a LinkFaults, got {type(link_faults).__name__}")
            sender = builder.AddSystem(
                LossyStatusPublisher(
                    n,
                    lcm,
                    status_channel,
                    self.status_period,
                    PHASE,
                    link_faults,
                    driver_model.GetPositionUpperLimits(),
                    driver_model.GetVelocityUpperLimits(),
                )
            )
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
                    status_channel,
                    lcmt_iiwa_status,
                    lcm,
                    publish_period=self.status_period,
                    use_cpp_serializer=True,
                    publish_offset=self.status_period + PHASE,
                ),
            )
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
        return message_count(self.command_subscriber)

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
        v0 = (
            np.zeros(self.plant.num_velocities())
            if v0 is None
            else validation.vector(v0, self.plant.num_velocities(), "v0")
        )
        self.plant.SetPositionsAndVelocities(plant_context, np.concatenate([validation.vector(q0, n, "q0"), v0]))


def build_lcm_station(
    model: arms.ModelSource,
    lcm: DrakeLcmInterface,
    *,
    status_period: float = STATUS_PERIOD,
    actuator_set: str | None = None,
    true_reflected_inertia_scale: float = 1.0,
    payload: arms.Payload | None = None,
    true_mass_scale: float = 1.0,
    true_inertia_scale: float = 1.0,
    effects: PlantEffects | None = None,
    status_channel: str = STATUS_CHANNEL,
    command_channel: str = COMMAND_CHANNEL,
    link_faults: LinkFaults | None = None,
    reflected_inertia_scale: float | None = None,
) -> LcmStation:
    """The stand-in for the arm's driver, as one Diagram (:class:`LcmStation`).

    The library's true plant of ``model`` (:func:`acpp_drake.arms.plants.add_true_plant` with ``actuator_set``,
    ``true_reflected_inertia_scale``, ``payload``, ``true_mass_scale``, ``true_inertia_scale``: links plus the
    reflected rotor inertia of the URDF) behind Drake's ``SimIiwaDriver`` in torque-only mode, whose model is
    the file's links: the newest ``lcmt_iiwa_command`` received on ``command_channel`` plus the driver's
    gravity compensation, clipped at the file's effort limits, drives the plant; ``lcmt_iiwa_status`` is
    published on ``status_channel`` every ``status_period`` (the driver's 5 ms), from one period after the
    initial time (:meth:`LcmStation.publish_status` sends the first). Until a command arrives the
    driver applies its gravity compensation alone.

    ``effects`` (:class:`~acpp_drake.arms.effects.PlantEffects`): ``effort_limits`` given as values lower
    the driver's limits (True or False keep the file's: the driver always limits); ``damping`` is set in the
    plant's Context by :meth:`LcmStation.prepare`; noise and quantisation of the status's measured
    position and velocity are drawn per status message; ``delay`` is refused (the LCM loop has one already).

    ``link_faults`` (a :class:`~acpp_drake.hardware.lossy_link.LinkFaults`, seeded): the statuses go through a lossy
    link (:class:`~acpp_drake.hardware.lossy_link.LossyStatusPublisher`: dropped, duplicated, reordered, delayed,
    corrupted, an outage); ``LcmStation.link`` is that publisher (None without faults). With a perfect link
    the bytes on the bus are those of Drake's ``IiwaStatusSender``.

    Args:
        model: the arm of the true plant; the driver's model is its file's links.
        lcm: the bus (a ``DrakeLcm``).
        status_period: the period [s] at which ``lcmt_iiwa_status`` is published (> 0; default the driver's 5 ms).
        actuator_set: the true plant's named actuator set (:func:`acpp_drake.arms.plants.add_true_plant`), or None.
        true_reflected_inertia_scale: the factor on the true plant's reflected rotor inertia.
        payload: a :class:`~acpp_drake.arms.plants.Payload` welded into the true plant, or None.
        true_mass_scale: the factor on the true plant's link masses.
        true_inertia_scale: the factor on the true plant's rotational inertias.
        effects: the plant's imperfections (:class:`~acpp_drake.arms.effects.PlantEffects`; ``delay`` is
            refused), or None.
        status_channel: the status channel (non-empty).
        command_channel: the command channel (non-empty).
        link_faults: a seeded :class:`~acpp_drake.hardware.lossy_link.LinkFaults`, whose lossy link the statuses
            go through, or None (a perfect link: the bytes of Drake's ``IiwaStatusSender``).
        reflected_inertia_scale: the former name of ``true_reflected_inertia_scale`` (deprecated: a
            FutureWarning).

    Returns:
        the station Diagram.

    Raises:
        TypeError: if ``lcm`` is not a ``DrakeLcmInterface``, or as :class:`LcmStation`.
        ValueError: if a channel is empty, or as :class:`LcmStation`.
    """
    true_reflected_inertia_scale = validation.renamed_argument(
        true_reflected_inertia_scale,
        1.0,
        reflected_inertia_scale,
        "reflected_inertia_scale",
        "true_reflected_inertia_scale",
    )
    return LcmStation(
        model,
        check_lcm(lcm),
        status_period,
        effects,
        check_channel(status_channel, "status_channel"),
        check_channel(command_channel, "command_channel"),
        dict(
            actuator_set=actuator_set,
            reflected_inertia_scale=true_reflected_inertia_scale,
            payload=payload,
            mass_scale=true_mass_scale,
            inertia_scale=true_inertia_scale,
        ),
        link_faults,
    )
